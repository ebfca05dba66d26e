//! Several `Store`s on one file: every job is claimed exactly once.

mod common;

use std::collections::BTreeSet;
use std::sync::{Arc, Barrier};
use std::time::{SystemTime, UNIX_EPOCH};

use common::{point, scalar, TempDir};
use granular_store::{CheckpointStatus, JobId, JobResult, JobState, NewCheckpoint, Store};

const JOBS: usize = 300;

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

/// Claims until nothing is left, doing a worker's whole round per job.
fn work(path: std::path::PathBuf, worker: String, barrier: Arc<Barrier>) -> Vec<JobId> {
    let mut store = Store::open(&path).unwrap();
    barrier.wait();
    let mut mine = Vec::new();
    while let Some(claim) = store.claim_job(&worker, now(), 3600.0, 3).unwrap() {
        assert_eq!(claim.checkpoint, CheckpointStatus::Absent);
        assert_eq!(claim.attempts, 1, "job {} was claimed before", claim.job);
        let job = claim.job;
        assert!(store.heartbeat(job, &worker, now(), 10.0, 0.1).unwrap());
        let bytes = job.0.to_le_bytes();
        let checkpoint = NewCheckpoint {
            blob: &bytes,
            format_version: 1,
            collisions_per_particle: 10.0,
            wall_s: 0.1,
        };
        let partial = [scalar("T", 1.0, 0.1, 10.0)];
        assert!(store
            .save_checkpoint(job, &worker, &checkpoint, &[point("T", 0, 1.0)], &partial)
            .unwrap());
        let result = JobResult {
            scalars: &[scalar("T", job.0 as f64, 0.01, 20.0)],
            series: &[point("T", 1, 1.0)],
            curves: &[],
            collisions_per_particle: 20.0,
            wall_s: 0.2,
            results_version: 1,
        };
        assert!(store.finish_job(job, &worker, &result).unwrap());
        mine.push(job);
    }
    mine
}

#[test]
fn two_threads_claim_every_job_exactly_once() {
    let dir = TempDir::new("threads");
    let path = dir.db();
    let mut store = Store::open(&path).unwrap();
    store
        .plan_sweep("s", "{}", (0..JOBS).map(common::job))
        .unwrap();
    let all: BTreeSet<JobId> = store.jobs(None).unwrap().iter().map(|j| j.id).collect();
    assert_eq!(all.len(), JOBS);

    let barrier = Arc::new(Barrier::new(2));
    let handles: Vec<_> = (0..2)
        .map(|i| {
            let (path, barrier) = (path.clone(), Arc::clone(&barrier));
            std::thread::spawn(move || work(path, format!("thread{i}"), barrier))
        })
        .collect();
    let claimed: Vec<Vec<JobId>> = handles.into_iter().map(|h| h.join().unwrap()).collect();

    let mut seen = BTreeSet::new();
    for job in claimed.iter().flatten() {
        assert!(seen.insert(*job), "job {job} claimed twice");
    }
    assert_eq!(seen, all, "every job claimed");
    eprintln!(
        "jobs per thread: {:?}",
        claimed.iter().map(Vec::len).collect::<Vec<_>>()
    );

    for row in store.jobs(None).unwrap() {
        assert_eq!(
            (row.state, row.attempts),
            (JobState::Done, 1),
            "job {}",
            row.id
        );
        let finisher = row.worker.unwrap();
        let owner = if claimed[0].contains(&row.id) {
            "thread0"
        } else {
            "thread1"
        };
        assert_eq!(finisher, owner);
    }
    let rows = store.scalars(Some("s")).unwrap();
    assert_eq!(rows.len(), JOBS);
    assert!(rows.iter().all(|r| r.scalar.mean == r.job.0 as f64));
    assert_eq!(store.status().unwrap().counts.done, JOBS as u64);
}

/// A store at the latest schema opens for reading while another connection writes: the open
/// takes no lock (WAL readers never wait for the writer), so `sweep status` and `query` work
/// during a large `sweep plan`. The writer's transaction is held open for the whole check.
#[test]
fn a_store_opens_and_reads_while_another_connection_writes() {
    let dir = TempDir::new("open-while-writing");
    let path = dir.db();
    {
        let mut store = Store::open(&path).unwrap();
        store
            .plan_sweep("s", r#"{"grid":{}}"#, (0..3).map(common::job))
            .unwrap();
    }
    let mut writer = rusqlite::Connection::open(&path).unwrap();
    let tx = writer
        .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
        .unwrap();
    tx.execute("UPDATE jobs SET wall_s = 1.0 WHERE id = 1", [])
        .unwrap();
    let started = std::time::Instant::now();
    let reader = Store::open(&path).unwrap();
    let jobs = reader.jobs(None).unwrap();
    assert_eq!(jobs.len(), 3);
    // Before the write commits, the reader sees the state before it.
    assert_eq!(jobs[0].wall_s, 0.0);
    assert!(reader.status().is_ok());
    // Well below the busy timeout that a lock would have made it wait for.
    assert!(
        started.elapsed().as_secs_f64() < 2.0,
        "{:?}",
        started.elapsed()
    );
    tx.commit().unwrap();
}
