//! Two processes on one store file never claim the same job.
//!
//! `harness = false`: without `STORE_TEST_CHILD_DB` this binary is the test, which plans a
//! store and runs two copies of itself as workers; with it, it is one such worker, which
//! claims and finishes jobs until none is left and prints its worker id and job ids.

use std::collections::BTreeSet;
use std::process::{Command, Stdio};
use std::time::{SystemTime, UNIX_EPOCH};

use granular_store::{worker_id, JobResult, JobState, Scalar, Store};

const CHILD_ENV: &str = "STORE_TEST_CHILD_DB";
const JOBS: usize = 200;
const TEST_NAME: &str = "two_processes_claim_every_job_exactly_once";

fn main() {
    if let Ok(db) = std::env::var(CHILD_ENV) {
        child(&db);
        return;
    }
    if std::env::args().any(|a| a == "--list") {
        println!("{TEST_NAME}: test");
        return;
    }
    print!("test {TEST_NAME} ... ");
    parent();
    println!("ok");
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

fn child(db: &str) {
    let mut store = Store::open(db).unwrap();
    let worker = worker_id(0);
    println!("worker {worker}");
    while let Some(claim) = store.claim_job(&worker, now(), 3600.0, 3).unwrap() {
        let scalar = Scalar {
            name: "T".into(),
            mean: claim.job.0 as f64,
            stderr: 0.0,
            blocks: 1,
            collisions_per_particle: 1.0,
            wall_s: 0.0,
        };
        let result = JobResult {
            scalars: &[scalar],
            series: &[],
            curves: &[],
            collisions_per_particle: 1.0,
            wall_s: 0.0,
            results_version: 1,
        };
        assert!(store.finish_job(claim.job, &worker, &result).unwrap());
        println!("job {}", claim.job);
    }
}

fn parent() {
    let dir = std::env::temp_dir().join(format!("granular-store-procs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join("sweep.db");

    let mut store = Store::open(&db).unwrap();
    let jobs = (0..JOBS).map(|i| (format!("hash-{i}"), format!(r#"{{"seed":{i}}}"#)));
    store.plan_sweep("s", "{}", jobs).unwrap();

    let exe = std::env::current_exe().unwrap();
    let children: Vec<_> = (0..2)
        .map(|_| {
            Command::new(&exe)
                .env(CHILD_ENV, &db)
                .stdout(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut workers = BTreeSet::new();
    let mut claimed = Vec::new();
    for child in children {
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "worker process failed: {}",
            out.status
        );
        for line in String::from_utf8(out.stdout).unwrap().lines() {
            if let Some(w) = line.strip_prefix("worker ") {
                workers.insert(w.to_string());
            } else if let Some(j) = line.strip_prefix("job ") {
                claimed.push(j.parse::<i64>().unwrap());
            }
        }
    }
    assert_eq!(workers.len(), 2, "worker ids differ between processes");

    let unique: BTreeSet<i64> = claimed.iter().copied().collect();
    assert_eq!(unique.len(), claimed.len(), "a job was claimed twice");
    assert_eq!(unique.len(), JOBS, "every job was claimed");
    for row in store.jobs(None).unwrap() {
        assert_eq!(
            (row.state, row.attempts),
            (JobState::Done, 1),
            "job {}",
            row.id
        );
        assert!(workers.contains(row.worker.as_deref().unwrap()));
    }
    drop(store);
    std::fs::remove_dir_all(&dir).unwrap();
}
