//! `sweep run` driven through the real binary on real (tiny) scenes, each test in a fresh
//! directory: end to end with `query`, `kill -9` mid-job and resume, Ctrl-C, two processes
//! on one store, corrupt checkpoints, and a job that fails.
//!
//! Resumed jobs must give bit-identical scalars and series to uninterrupted runs: the engine
//! checkpoints only at synchronisation points, from which a restored run repeats the
//! uninterrupted one exactly. The uninterrupted references run with `--workers 1`, the
//! interrupted runs with `--workers 2`, so the comparisons also show that the thread count
//! changes no number.

mod util;

use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

use granular_store::{CheckpointStatus, JobState, Store};
use util::{grid, Dir, Run};

const PATIENCE: Duration = Duration::from_secs(120);

/// Ids of the jobs a run reported done (`job 3 …: done, …`).
fn done_ids(run: &Run) -> Vec<i64> {
    run.stdout
        .lines()
        .filter(|l| l.contains(": done, "))
        .map(|l| l.split(' ').nth(1).unwrap().parse().unwrap())
        .collect()
}

/// Plans `text` in a fresh directory and runs it to the end without interruption.
fn reference(name: &str, text: &str) -> Dir {
    let dir = Dir::new(name);
    dir.write("g.json", text);
    dir.ok(&["plan", "g.json"]);
    dir.ok(&["run", "--workers", "1"]);
    dir
}

/// Waits until some running job of the store has a valid checkpoint.
fn wait_for_checkpoint(store: &Store) {
    util::wait_for("a checkpoint of a running job", PATIENCE, || {
        store.jobs(None).unwrap().iter().any(|j| {
            j.state == JobState::Running
                && matches!(store.checkpoint(j.id).unwrap(), CheckpointStatus::Valid(_))
        })
    });
}

/// Asserts that two stores hold the same results and series, bit for bit.
#[track_caller]
fn assert_same_numbers(a: &Store, b: &Store) {
    let (ra, rb) = (util::results(a), util::results(b));
    assert!(!ra.is_empty());
    assert_eq!(ra, rb, "scalars differ");
    assert_eq!(util::series(a), util::series(b), "series differ");
}

// Plan, run and query: the whole daily use.
mod end_to_end {
    use super::*;

    #[test]
    fn plan_run_query() {
        let dir = Dir::new("e2e");
        dir.write("g.json", &grid("e2e", 100, 400, "0.1, \"inf\"", 2));
        dir.ok(&["plan", "g.json"]);
        let run = dir.ok(&["run", "--workers", "2"]);
        let started = run
            .stdout
            .lines()
            .filter(|l| l.ends_with(": started (attempt 1)"))
            .count();
        assert_eq!(started, 4, "{run}");
        let mut done = done_ids(&run);
        done.sort();
        assert_eq!(done, [1, 2, 3, 4], "{run}");
        assert_eq!(
            run.stdout.lines().last().unwrap(),
            "finished: 4 done, 0 failed, 0 retried in this run; store: 0 pending, 0 running, 4 done, 0 failed"
        );
        assert_eq!(run.stderr, "");

        let store = dir.store();
        for job in store.jobs(None).unwrap() {
            assert_eq!(
                (job.state, job.attempts, job.progress),
                (JobState::Done, 1, 400.0)
            );
            // One series row per observable and conservation check per synchronisation point
            // (100, 200, 300) and one at the end.
            let series = store.series(job.id).unwrap();
            let points: BTreeSet<(String, u32)> =
                series.iter().map(|p| (p.name.clone(), p.idx)).collect();
            let want: BTreeSet<(String, u32)> = ["T", "lambda", "energy_drift", "momentum_drift"]
                .iter()
                .flat_map(|n| (0..4).map(move |i| (n.to_string(), i)))
                .collect();
            assert_eq!(points, want);
            assert!(series
                .iter()
                .all(|p| p.collisions_per_particle == 100.0 * f64::from(p.idx + 1)));
            let curves = store.curves(job.id).unwrap();
            assert!(curves.iter().any(|c| c.name == "run"), "{curves:?}");
        }

        // The query combines the two replicas of each μ as documented, from the stored scalars.
        let mut by_mu: BTreeMap<String, Vec<(f64, f64, f64)>> = BTreeMap::new();
        for row in store
            .scalars(None)
            .unwrap()
            .into_iter()
            .filter(|r| r.scalar.name == "lambda")
        {
            let scene: serde_json::Value = serde_json::from_str(&row.scene).unwrap();
            let s = &row.scalar;
            by_mu
                .entry(scene["mu"].to_string())
                .or_default()
                .push((s.mean, s.stderr, s.wall_s));
        }
        let csv = dir
            .ok(&["query", "lambda", "--by", "mu", "--format", "csv"])
            .stdout;
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "mu,lambda,stderr,scatter,replicas,collisions_per_particle,wall_s,steady"
        );
        assert_eq!(lines.len(), 3, "{csv}");
        for (line, key) in lines[1..].iter().zip(["0.1", "\"inf\""]) {
            let cells: Vec<&str> = line.split(',').collect();
            let reps = &by_mu[key];
            let mean = (0.0 + reps[0].0 + reps[1].0) / 2.0;
            let stderr = (0.0 + reps[0].1 * reps[0].1 + reps[1].1 * reps[1].1).sqrt() / 2.0;
            assert_eq!(cells[0], key.trim_matches('"'));
            assert_eq!(cells[1].parse::<f64>().unwrap(), mean, "{line}");
            assert_eq!(cells[2].parse::<f64>().unwrap(), stderr, "{line}");
            // Two replicas: their standard deviation over √2 is half their difference.
            let scatter = (reps[0].0 - reps[1].0).abs() / 2.0;
            let got = cells[3].parse::<f64>().unwrap();
            assert!(
                (got - scatter).abs() <= 1e-12 * scatter,
                "{line}: {scatter}"
            );
            assert_eq!((cells[4], cells[5]), ("2", "800"), "{line}");
            let wall = 0.0 + reps[0].2 + reps[1].2;
            assert_eq!(cells[6].parse::<f64>().unwrap(), wall, "{line}");
        }
        let table = dir.ok(&["query", "lambda", "--by", "mu"]).stdout;
        let lines: Vec<&str> = table.lines().collect();
        assert!(lines[0].starts_with("# lambda ± stderr by mu; fixed: beta0=0 collisions=400 discard=100 e=0.9 n=100 phi=0.01"), "{table}");
        assert!(
            lines[3].trim_start().starts_with("0.1 ") && lines[4].trim_start().starts_with("inf "),
            "{table}"
        );

        let status = dir.ok(&["status"]).stdout;
        assert!(
            status.contains("throughput: ") && status.ends_with("nothing left to run\n"),
            "{status}"
        );
    }

    /// Results of other estimators than the program's are noted by `status`, `query` and
    /// `export`: here a done job with no version recorded, as stores before versions kept
    /// none. A plain `run` leaves them; `run --redo-older` measures them again, to the same
    /// numbers (a scene and seed fix the trajectory whatever the estimators' version), and
    /// the notes are gone.
    #[test]
    fn results_of_older_estimators_are_noted_and_measured_again_to_the_same_numbers() {
        let dir = reference("redo-older", &grid("redo", 100, 400, "0.1, \"inf\"", 1));
        let (results, series) = (util::results(&dir.store()), util::series(&dir.store()));
        let curves = |store: &Store| -> Vec<_> {
            let jobs = store.jobs(None).unwrap();
            jobs.iter().map(|j| store.curves(j.id).unwrap()).collect()
        };
        let before = curves(&dir.store());
        let version = granular_engine::RESULTS_VERSION;
        let versions = |store: &Store| -> Vec<Option<u32>> {
            let jobs = store.jobs(None).unwrap();
            jobs.iter().map(|j| j.results_version).collect()
        };
        assert_eq!(versions(&dir.store()), [Some(version); 2]);
        let clean = dir.ok(&["status"]).stdout;
        assert!(!clean.contains("results: "), "{clean}");
        let raw = dir.raw();
        raw.execute("UPDATE jobs SET results_version = NULL WHERE id = 1", [])
            .unwrap();
        drop(raw);

        let note = format!(
            "1 of the 2 done jobs holds results of estimators of no recorded version (done \
             before stores kept one), not of this program's (results version {version}); sweep \
             run --redo-older runs every such job of the store again"
        );
        let status = dir.ok(&["status"]).stdout;
        assert!(status.contains(&format!("\nresults: {note}\n")), "{status}");
        let query = dir.ok(&["query", "lambda", "--by", "mu"]);
        assert_eq!(query.stderr, format!("note: {note}\n"), "{query}");
        // Only the jobs behind the rows count: job 1 is the point μ = 0.1.
        let other = dir.ok(&["query", "lambda", "--by", "e", "--where", "mu=inf"]);
        assert_eq!(other.stderr, "", "{other}");
        let plot = dir.ok(&["plot", "lambda", "--by", "mu", "-o", "l.svg"]);
        assert!(
            plot.stderr.starts_with(&format!("note: {note}\n")),
            "{plot}"
        );
        let export = dir.ok(&["export", "--format", "csv"]);
        assert_eq!(export.stderr, format!("note: {note}\n"), "{export}");
        let csv: Vec<Vec<&str>> = export
            .stdout
            .lines()
            .map(|l| l.split(',').collect())
            .collect();
        let col = csv[0].iter().position(|h| *h == "results_version").unwrap();
        let own = version.to_string();
        assert_eq!((csv[1][col], csv[2][col]), ("", own.as_str()));

        // A plain run has nothing to do and keeps the old results.
        let run = dir.ok(&["run", "--workers", "2"]);
        assert!(done_ids(&run).is_empty(), "{run}");
        assert_eq!(util::results(&dir.store()), results);

        let run = dir.ok(&["run", "--workers", "2", "--redo-older"]);
        assert_eq!(done_ids(&run), [1], "{run}");
        assert!(
            run.stderr.starts_with(&format!(
                "note: 1 done job of older estimators (or of no recorded version) put back to \
                 run again with results version {version}\n"
            )),
            "{run}"
        );
        let store = dir.store();
        assert_eq!(versions(&store), [Some(version); 2]);
        assert_eq!(util::results(&store), results, "scalars differ");
        assert_eq!(util::series(&store), series, "series differ");
        assert_eq!(curves(&store), before, "curves differ");
        let status = dir.ok(&["status"]).stdout;
        assert!(!status.contains("results: "), "{status}");
        assert_eq!(dir.ok(&["query", "lambda", "--by", "mu"]).stderr, "");
        let run = dir.ok(&["run", "--redo-older"]);
        assert!(done_ids(&run).is_empty(), "{run}");
        assert!(run.stderr.contains("none to run again"), "{run}");
    }

    /// Jobs of one point and seed that differ only in their observables or targets ran one
    /// trajectory: the query counts that run once (by its longest job), not as replicas,
    /// and says which jobs it left out.
    #[test]
    fn a_run_planned_again_with_other_observables_or_a_target_counts_once() {
        let dir = Dir::new("same-run");
        let a = grid("a", 100, 400, "0.1", 2);
        let b = a
            .replace("\"name\": \"a\"", "\"name\": \"b\"")
            .replace("[\"T\", \"lambda\"]", "[\"T\", \"lambda\", \"theta\"]");
        // A loose target stops each run at its first synchronisation point with samples.
        let c = a
            .replace("\"name\": \"a\"", "\"name\": \"c\"")
            .replace("\"seed\": 3,", "\"seed\": 3, \"targets\": {\"lambda\": 1},");
        assert!(b != a && c != a, "{b}\n{c}");
        for (name, text) in [("a.json", &a), ("b.json", &b), ("c.json", &c)] {
            dir.write(name, text);
            dir.ok(&["plan", name]);
        }
        dir.ok(&["run", "--workers", "2"]);
        let store = dir.store();
        let jobs = util::jobs(&store);
        assert_eq!(jobs.len(), 6);
        // The premise: what a run measures changes nothing of its trajectory (jobs 1, 2 of
        // seeds 3, 4 against 3, 4 measuring θ too), and a target only stops it earlier.
        let lambda = |job: i64| {
            let row = store
                .scalars(None)
                .unwrap()
                .into_iter()
                .find(|r| r.job.0 == job && r.scalar.name == "lambda")
                .unwrap();
            (
                row.scalar.mean,
                row.scalar.stderr,
                row.scalar.collisions_per_particle,
            )
        };
        assert_eq!(lambda(1), lambda(3));
        assert_eq!(lambda(2), lambda(4));
        assert!(
            lambda(5).2 < 400.0 && lambda(6).2 < 400.0,
            "{:?}",
            lambda(5)
        );
        // A run stopped by its target numbers its series points 0, 1, … without a gap, the
        // last at its end.
        for job in [5, 6] {
            let series = store.series(granular_store::JobId(job)).unwrap();
            let idx: BTreeSet<u32> = series.iter().map(|p| p.idx).collect();
            let last = idx.iter().max().copied().unwrap();
            assert_eq!(idx, (0..=last).collect(), "job {job}");
            let end = series.iter().find(|p| p.idx == last).unwrap();
            assert_eq!(end.collisions_per_particle, lambda(job).2, "job {job}");
        }
        // `export` gives each done job's run record: whether a target stopped it, and its
        // counters.
        let export = dir.ok(&["export", "--format", "json"]);
        let list: Vec<serde_json::Value> = serde_json::from_str(&export.stdout).unwrap();
        for job in &list {
            let id = job["id"].as_i64().unwrap();
            let run = &job["run"];
            assert_eq!(run["stopped_by_target"], id >= 5, "job {id}: {run}");
            let cpp = 2.0 * run["counters"]["collisions"].as_f64().unwrap() / 100.0;
            assert_eq!(cpp, lambda(id).2, "job {id}: {run}");
        }

        let q = dir.ok(&["query", "lambda", "--by", "mu", "--format", "csv"]);
        let lines: Vec<&str> = q.stdout.lines().collect();
        assert_eq!(lines.len(), 2, "{q}");
        let cells: Vec<&str> = lines[1].split(',').collect();
        let (m1, e1, _) = lambda(1);
        let (m2, e2, _) = lambda(2);
        assert_eq!(cells[1].parse::<f64>().unwrap(), (m1 + m2) / 2.0, "{q}");
        assert_eq!(
            cells[2].parse::<f64>().unwrap(),
            (e1 * e1 + e2 * e2).sqrt() / 2.0,
            "{q}"
        );
        // The scatter of the two runs counted, not of the repeats too.
        let scatter = (m1 - m2).abs() / 2.0;
        let got = cells[3].parse::<f64>().unwrap();
        assert!((got - scatter).abs() <= 1e-12 * scatter, "{q}: {scatter}");
        assert_eq!((cells[4], cells[5]), ("2", "800"), "{q}");
        assert!(
            q.stderr.contains("4 jobs repeat the runs of other jobs")
                && q.stderr.contains("(left out: 3, 4, 5, 6)"),
            "{q}"
        );
        // One sweep alone has no repeats.
        let q = dir.ok(&["query", "lambda", "--by", "mu", "--sweep", "c"]);
        assert_eq!(q.stderr, "", "{q}");
    }
}

// Replicas combine to the same digits whatever order their jobs were planned in.
mod replicas {
    use super::*;

    /// The columns of `query STAT --by mu --format csv` but the run time, which no seed fixes.
    fn rows(dir: &Dir, stat: &str) -> Vec<Vec<String>> {
        let q = dir.ok(&["query", stat, "--by", "mu", "--format", "csv"]);
        let mut lines = q.stdout.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let wall = header.iter().position(|&c| c == "wall_s").unwrap();
        lines
            .map(|l| {
                let mut cells: Vec<String> = l.split(',').map(str::to_string).collect();
                cells.remove(wall);
                cells
            })
            .collect()
    }

    #[test]
    fn a_grid_of_replicas_and_its_seeds_planned_one_by_one_backwards_query_alike() {
        let all = reference("replicas-all", &grid("a", 200, 400, "0.1, \"inf\"", 6));
        let one = Dir::new("replicas-one");
        for seed in (3..9).rev() {
            let name = format!("s{seed}");
            let text = grid(&name, 200, 400, "0.1, \"inf\"", 1)
                .replace("\"seed\": 3", &format!("\"seed\": {seed}"));
            one.write(&format!("{name}.json"), &text);
            one.ok(&["plan", &format!("{name}.json")]);
        }
        one.ok(&["run", "--workers", "2"]);
        assert_same_numbers(&all.store(), &one.store());
        for stat in ["T", "lambda", "drift_z"] {
            let (a, b) = (rows(&all, stat), rows(&one, stat));
            assert_eq!(a.len(), 2, "{stat}: {a:?}");
            assert_eq!(a, b, "{stat}");
        }
    }
}

// Jobs that differ only in how the velocity distributions are sampled ran one trajectory:
// one row for the statistics that do not depend on it, one per setting for those that do.
mod sampling_settings {
    use super::*;

    #[test]
    fn jobs_apart_only_in_the_vdf_reference_share_the_rows_of_what_it_does_not_touch() {
        let dir = Dir::new("settings");
        let a = grid("a", 200, 400, "0.1", 1).replace(
            "[\"T\", \"lambda\"]",
            "[\"T\", \"lambda\", \"kurtosis.Cx\"]",
        );
        let b = a.replace("\"name\": \"a\"", "\"name\": \"b\"").replace(
            "\"discard\": 100",
            "\"discard\": 100, \"vdf_reference\": \"cells\", \"stat_cells\": 2",
        );
        assert!(b.contains("\"cells\"") && b != a, "{b}");
        for (name, text) in [("a.json", &a), ("b.json", &b)] {
            dir.write(name, text);
            dir.ok(&["plan", name]);
        }
        dir.ok(&["run", "--workers", "2"]);
        let rows = |stat: &str| {
            let q = dir.ok(&["query", stat, "--by", "mu", "--format", "csv"]);
            (q.stdout.lines().count() - 1, q.stderr)
        };
        let (n, note) = rows("lambda");
        assert_eq!(n, 1, "{note}");
        assert!(
            note.contains("1 job repeats the run of another job"),
            "{note}"
        );
        let (n, note) = rows("kurtosis.Cx");
        assert_eq!(n, 2, "{note}");
        assert!(!note.contains("repeats"), "{note}");
    }
}

// `sweep demo`: plan, run and query in one command.
mod demo {
    use super::*;

    #[test]
    fn demo_plans_runs_and_prints_the_lambda_table() {
        let dir = Dir::new("demo");
        // A sweep planned before, which the demo leaves alone.
        dir.write("other.json", &grid("other", 100, 400, "0.5", 2));
        dir.ok(&["plan", "other.json"]);
        // One of its jobs was left running by a dead process with no attempt left: failed by
        // the demo's claims (store-wide), and said, but no failure of the demo's.
        dir.raw()
            .execute_batch(
                "UPDATE jobs SET state = 'running', worker = 'p1-dead-w0', heartbeat = 1, \
                 attempts = 3 WHERE id = 1",
            )
            .unwrap();
        dir.write("g.json", &grid("demo", 100, 400, "1, \"inf\"", 1));
        let run = dir.ok(&["demo", "--grid", "g.json"]);
        assert!(run.stderr.contains("job 1: failed: "), "{run}");
        let out = &run.stdout;
        assert!(out.starts_with("planned sweep \"demo\" in sweep.db: 2 points × 1 replica = 2 jobs (2 new, 0 already in the store)\n"), "{run}");
        assert!(out.contains("\nfinished: 2 done, 0 failed, 0 retried in this run; sweep demo: 0 pending, 0 running, 2 done, 0 failed\n\n# lambda ± stderr by mu; fixed: "), "{run}");
        let store = Store::open(dir.file("sweep.db")).unwrap();
        let other = store.jobs(Some("other")).unwrap();
        let states: Vec<JobState> = other.iter().map(|j| j.state).collect();
        assert_eq!(states, [JobState::Failed, JobState::Pending], "{run}");
        // `sweep run --sweep other` then runs the one left, and nothing else is left.
        let rest = dir.ok(&["run", "--sweep", "other", "--workers", "1"]);
        assert_eq!(done_ids(&rest), [2], "{rest}");
        assert!(
            rest.stdout
                .contains("sweep other: 0 pending, 0 running, 1 done, 1 failed"),
            "{rest}"
        );
        let unknown = dir.sweep(&["run", "--sweep", "nope"]);
        assert_eq!(unknown.code, Some(2), "{unknown}");
        assert_eq!(
            unknown.stderr,
            "error: --sweep: no sweep named \"nope\" (known: other, demo)\n"
        );
        let rows: Vec<&str> = out
            .lines()
            .skip_while(|l| !l.contains(" mu   lambda  stderr"))
            .filter(|l| !l.starts_with('#'))
            .collect();
        assert_eq!(rows.len(), 3, "{run}");
        assert!(
            rows[1].starts_with("  1 ") && rows[2].starts_with("inf "),
            "{run}"
        );
    }
}

// kill -9 in the middle of jobs, then resume.
mod crash {
    use super::*;

    #[test]
    fn a_run_killed_mid_job_resumes_every_job_once_to_the_same_numbers() {
        let text = grid("crash", 200, 1000, "0.1, \"inf\"", 2);
        let uninterrupted = reference("crash-reference", &text);

        let dir = Dir::new("crash");
        dir.write("g.json", &text);
        dir.ok(&["plan", "g.json"]);
        let args = ["run", "--workers", "2", "--checkpoint-every", "0"];
        let mut child = dir.spawn(&args);
        let store = dir.store();
        wait_for_checkpoint(&store);
        child.kill().unwrap(); // SIGKILL
        let first = util::finish(child, &args);
        let interrupted: Vec<_> = util::jobs(&store)
            .into_iter()
            .filter(|j| j.state == JobState::Running)
            .map(|j| j.id.0)
            .collect();
        assert!(!interrupted.is_empty(), "no job was mid-run:\n{first}");
        let kept: Vec<i64> = interrupted
            .iter()
            .copied()
            .filter(|&id| {
                let c = store.checkpoint(granular_store::JobId(id)).unwrap();
                matches!(c, CheckpointStatus::Valid(_))
            })
            .collect();

        let second = dir.ok(&["run", "--workers", "2", "--stale-after", "5"]);
        for id in &interrupted {
            let taken = format!("job {id} ");
            let said = |what: &str| {
                second
                    .stdout
                    .lines()
                    .any(|l| l.starts_with(&taken) && l.contains(what))
            };
            assert!(
                said(": taken over from p"),
                "job {id} not taken over:\n{second}"
            );
            // From its checkpoint, if it had one, not from the start (which would give the
            // same numbers).
            assert_eq!(
                said(": resumed at "),
                kept.contains(id),
                "job {id}, checkpointed: {}\n{second}",
                kept.contains(id)
            );
        }
        assert!(!kept.is_empty());
        let mut done: Vec<i64> = done_ids(&first);
        done.extend(done_ids(&second));
        done.sort();
        assert_eq!(
            done,
            [1, 2, 3, 4],
            "every job done exactly once:\n{first}\n{second}"
        );
        for job in util::jobs(&store) {
            let expected = if interrupted.contains(&job.id.0) {
                2
            } else {
                1
            };
            assert_eq!(
                (job.state, job.attempts),
                (JobState::Done, expected),
                "job {}",
                job.id
            );
        }
        assert_same_numbers(&store, &uninterrupted.store());
    }

    /// A dead process's job with no attempt left is failed for good when it is taken over,
    /// at the claim, and the run that took it over says so with exit status 1. A kill from
    /// outside looks the same, so the job keeps its checkpoint, and a run that allows more
    /// attempts resumes it from there.
    #[test]
    fn a_job_failed_at_its_takeover_fails_the_run_and_more_attempts_resume_it() {
        let dir = Dir::new("crash-exhausted");
        dir.write("g.json", &grid("exhausted", 200, 100_000, "0.1", 1));
        dir.ok(&["plan", "g.json"]);
        let args = ["run", "--workers", "1", "--checkpoint-every", "0"];
        let mut child = dir.spawn(&args);
        let store = dir.store();
        wait_for_checkpoint(&store);
        child.kill().unwrap(); // SIGKILL
        util::finish(child, &args);
        std::thread::sleep(std::time::Duration::from_secs(6));
        let second = dir.sweep(&["run", "--stale-after", "5", "--max-attempts", "1"]);
        assert_eq!(second.code, Some(1), "{second}");
        assert!(
            second.stderr.contains("1 job failed after 1 attempt"),
            "{second}"
        );
        assert!(
            second.stderr.contains("job 1: failed: worker")
                && second
                    .stderr
                    .contains("(`sweep run --max-attempts 2` resumes it)"),
            "{second}"
        );
        assert!(second.stdout.contains("0 done, 1 failed"), "{second}");
        assert_eq!(util::jobs(&store)[0].state, JobState::Failed);
        assert!(matches!(
            store.checkpoint(util::jobs(&store)[0].id).unwrap(),
            CheckpointStatus::Valid(_)
        ));
        // A run that allows a second attempt takes it up from its checkpoint.
        let args = ["run", "--workers", "1", "--max-attempts", "2"];
        let mut child = dir.spawn(&args);
        util::wait_for("the failed job to run again", PATIENCE, || {
            let j = &util::jobs(&store)[0];
            j.state == JobState::Running && j.attempts == 2
        });
        // Claimed with its checkpoint, which the claim would have deleted to start afresh.
        assert!(matches!(
            store.checkpoint(util::jobs(&store)[0].id).unwrap(),
            CheckpointStatus::Valid(_)
        ));
        child.kill().unwrap();
        let third = util::finish(child, &args);
        assert!(
            third
                .stdout
                .contains("failed before, retried (attempt 2 of 2)"),
            "{third}"
        );
    }
}

// Ctrl-C: checkpoint, release, exit 0; the next run resumes without a new attempt.
#[cfg(unix)]
mod interrupt {
    use super::*;

    #[test]
    fn ctrl_c_checkpoints_and_releases_and_the_next_run_resumes() {
        let text = grid("ctrl-c", 200, 1000, "0.1, \"inf\"", 1);
        let uninterrupted = reference("ctrl-c-reference", &text);

        let dir = Dir::new("ctrl-c");
        dir.write("g.json", &text);
        dir.ok(&["plan", "g.json"]);
        let args = ["run", "--workers", "2", "--checkpoint-every", "0"];
        let child = dir.spawn(&args);
        let store = dir.store();
        wait_for_checkpoint(&store);
        util::signal(&child, "INT");
        let first = util::finish(child, &args);
        assert_eq!(first.code, Some(0), "{first}");
        assert!(
            first.stdout.contains("\ninterrupted: checkpointing "),
            "{first}"
        );
        let released = first
            .stdout
            .lines()
            .filter(|l| l.ends_with(" and released"))
            .count();
        assert!(released >= 1, "{first}");
        // The jobs that finished before the signal are counted too (the store was new).
        let done = util::jobs(&store)
            .iter()
            .filter(|j| j.state == JobState::Done)
            .count();
        assert!(
            first.stdout.ends_with(&format!(
                "stopped: {done} done, 0 failed in this run; {released} job{} checkpointed and \
                 released; `sweep run` resumes them\n",
                if released == 1 { "" } else { "s" }
            )),
            "{first}"
        );
        let waiting: Vec<_> = util::jobs(&store)
            .into_iter()
            .filter(|j| j.state != JobState::Done)
            .collect();
        assert_eq!(waiting.len(), released);
        for job in &waiting {
            assert_eq!((job.state, job.attempts), (JobState::Pending, 1));
            assert!(matches!(
                store.checkpoint(job.id).unwrap(),
                CheckpointStatus::Valid(_)
            ));
        }

        let second = dir.ok(&["run", "--workers", "2"]);
        assert_eq!(
            second.stdout.matches(": resumed at ").count(),
            released,
            "{second}"
        );
        for job in util::jobs(&store) {
            assert_eq!(
                (job.state, job.attempts),
                (JobState::Done, 1),
                "a release is no attempt"
            );
        }
        assert_same_numbers(&store, &uninterrupted.store());
    }

    /// Leaves the single job of a fresh store released with a checkpoint, stopping the run
    /// with SIGTERM (a batch scheduler's signal), which acts as Ctrl-C.
    pub fn checkpointed(name: &str, text: &str) -> Dir {
        let dir = Dir::new(name);
        dir.write("g.json", text);
        dir.ok(&["plan", "g.json"]);
        let args = ["run", "--workers", "1", "--checkpoint-every", "0"];
        let child = dir.spawn(&args);
        wait_for_checkpoint(&dir.store());
        util::signal(&child, "TERM");
        let run = util::finish(child, &args);
        assert_eq!(run.code, Some(0), "{run}");
        assert!(run.stdout.contains(" and released\n"), "{run}");
        dir
    }
}

// A checkpoint that cannot be used is reported, discarded, and the job restarts correctly.
#[cfg(unix)]
mod corrupt {
    use super::*;

    /// Checkpoints a job, changes its checkpoint with `tamper`, runs it again: the warning
    /// starts with `warning`, and the job restarts and ends with the right numbers.
    fn tampered(name: &str, tamper: impl FnOnce(&rusqlite::Connection), warning: &str) {
        let text = grid(name, 200, 1000, "0.1", 1);
        let uninterrupted = reference(&format!("{name}-reference"), &text);
        let dir = interrupt::checkpointed(name, &text);
        tamper(&dir.raw());
        let run = dir.ok(&["run", "--workers", "1"]);
        let prefix = "warning: job 1 e=0.9 β0=0 μ=0.1 φ=0.01 N=200 seed=3: ";
        assert!(
            run.stderr.starts_with(&format!("{prefix}{warning}")),
            "{run}"
        );
        assert_eq!(run.stderr.lines().count(), 1, "{run}");
        assert!(
            run.stdout.contains(": started (attempt 1)"),
            "restarted from scratch:\n{run}"
        );
        assert_same_numbers(&dir.store(), &uninterrupted.store());
    }

    #[test]
    fn a_checkpoint_with_a_wrong_checksum_restarts_the_job() {
        let flip = |raw: &rusqlite::Connection| {
            let mut blob: Vec<u8> = raw
                .query_row("SELECT blob FROM checkpoints", [], |r| r.get(0))
                .unwrap();
            blob[40] ^= 0x10;
            raw.execute("UPDATE checkpoints SET blob = ?1", [blob])
                .unwrap();
        };
        tampered(
            "corrupt-checksum",
            flip,
            "its checkpoint is corrupt (checksum ",
        );
    }

    #[test]
    fn a_checkpoint_that_does_not_decode_restarts_the_job() {
        let garbage = |raw: &rusqlite::Connection| {
            let blob = b"not an engine state".to_vec();
            let checksum = granular_store::fnv1a64(&blob) as i64;
            let sql = "UPDATE checkpoints SET blob = ?1, checksum = ?2";
            assert_eq!(raw.execute(sql, (blob, checksum)).unwrap(), 1);
        };
        tampered(
            "corrupt-undecodable",
            garbage,
            "its checkpoint cannot be used (the engine state does not decode: ",
        );
    }

    #[test]
    fn a_checkpoint_of_another_engine_format_restarts_the_job() {
        let format = |raw: &rusqlite::Connection| {
            let sql = "UPDATE checkpoints SET format_version = 999";
            assert_eq!(raw.execute(sql, []).unwrap(), 1);
        };
        tampered(
            "corrupt-format",
            format,
            "its checkpoint is in engine format 999, this program reads ",
        );
    }
}

// Two processes on one store share the work and never run a job twice.
mod concurrency {
    use super::*;

    #[test]
    fn two_processes_on_one_store_run_each_job_exactly_once() {
        let dir = Dir::new("two-processes");
        dir.write("g.json", &grid("two", 100, 600, "0.01, 0.1, 1, \"inf\"", 2));
        dir.ok(&["plan", "g.json"]);
        let args = ["run", "--workers", "1"];
        let (a, b) = (dir.spawn(&args), dir.spawn(&args));
        let (a, b) = (util::finish(a, &args), util::finish(b, &args));
        assert_eq!((a.code, b.code), (Some(0), Some(0)), "{a}\n{b}");
        let (da, db) = (done_ids(&a), done_ids(&b));
        let mut all: Vec<i64> = da.iter().chain(&db).copied().collect();
        all.sort();
        assert_eq!(all, (1..=8).collect::<Vec<_>>(), "each job once:\n{a}\n{b}");
        for job in util::jobs(&dir.store()) {
            assert_eq!(
                (job.state, job.attempts),
                (JobState::Done, 1),
                "job {}",
                job.id
            );
        }
    }
}

// Another process's long write (a large `sweep plan`) holds the store's lock past the 10 s
// that other commands wait: the run waits for it (up to its --stale-after, 60 s), heartbeats
// and results included, and goes on.
mod lock {
    use super::*;

    #[test]
    fn a_run_outlasts_a_write_that_holds_the_lock_past_the_busy_timeout() {
        let dir = Dir::new("long-write");
        dir.write("g.json", &grid("w", 300, 1000, "0.1, 1", 1));
        dir.ok(&["plan", "g.json"]);
        let args = ["run", "--workers", "1"];
        let mut child = dir.spawn(&args);
        let store = dir.store();
        util::wait_for("a running job", PATIENCE, || {
            util::jobs(&store)
                .iter()
                .any(|j| j.state == JobState::Running)
        });
        let raw = dir.raw();
        raw.execute_batch("BEGIN IMMEDIATE; UPDATE sweeps SET updated_at = updated_at;")
            .unwrap();
        // A plan meanwhile waits the 10 s of its busy timeout and fails: not bad input,
        // exit 1, and nothing written.
        let plan = dir.spawn(&["plan", "g.json"]);
        std::thread::sleep(granular_store::BUSY_TIMEOUT + Duration::from_secs(2));
        // Its jobs take about a second: still there after 12 s, the run waited for the lock.
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended under the lock"
        );
        raw.execute_batch("COMMIT").unwrap();
        let plan = util::finish(plan, &["plan", "g.json"]);
        assert_eq!(plan.code, Some(1), "{plan}");
        assert_eq!(
            plan.stderr, "error: sweep.db: database is locked\n",
            "{plan}"
        );
        let run = util::finish(child, &args);
        assert_eq!(run.code, Some(0), "{run}");
        assert_eq!(done_ids(&run), [1, 2], "{run}");
        for job in util::jobs(&store) {
            assert_eq!((job.state, job.attempts), (JobState::Done, 1), "{run}");
        }
    }
}

// A job that fails is retried a bounded number of times; the others finish.
mod failure {
    use super::*;

    #[test]
    fn a_failing_job_is_retried_then_failed_and_does_not_stop_the_others() {
        // Job 2 has no shear: its dissipative gas cools until it freezes into a rigid drift
        // (after ~300 collisions per particle), which the engine refuses to go on from.
        let dir = Dir::new("failing-job");
        dir.write(
            "g.json",
            r#"{"version": 1, "name": "fail",
  "base": {"n": 100, "phi": 0.01, "e": 0.5, "beta0": 0, "mu": 1, "collisions": 1000,
           "discard": 250},
  "grid": {"shear": [1, 0, 0.5]}, "seed": 3, "observables": ["T", "lambda"]}"#,
        );
        dir.ok(&["plan", "g.json"]);
        let run = dir.sweep(&["run", "--workers", "1", "--max-attempts", "2"]);
        assert_eq!(run.code, Some(1), "{run}");
        let jobs = util::jobs(&dir.store());
        let error = jobs[1].last_error.clone().unwrap_or_default();
        assert!(error.starts_with("the gas has cooled to T = "), "{run}");
        let error = error.as_str();
        util::assert_text(
            &format!(
                "warning: job 2 e=0.5 β0=0 μ=1 φ=0.01 γ=0 N=100 seed=3: failed (attempt 1 of 2), will be retried: {error}
warning: job 2 e=0.5 β0=0 μ=1 φ=0.01 γ=0 N=100 seed=3: failed for good after 2 attempts: {error}
error: 1 job failed after 2 attempts; see `sweep status` (`sweep run --max-attempts 3` retries them)
"
            ),
            &run.stderr,
        );
        let mut done = done_ids(&run);
        done.sort();
        assert_eq!(done, [1, 3], "{run}");
        let jobs = util::jobs(&dir.store());
        assert_eq!((jobs[1].state, jobs[1].attempts), (JobState::Failed, 2));
        assert_eq!(jobs[1].last_error.as_deref(), Some(error));
        let status = dir.ok(&["status"]).stdout;
        assert!(
            status.contains(&format!(
                "failed: job 2 e=0.5 β0=0 μ=1 φ=0.01 γ=0 N=100 seed=3 after 2 attempts: {error}\n"
            )),
            "{status}"
        );
        assert!(
            status.contains("(`sweep run --max-attempts 3` retries all)"),
            "{status}"
        );
        // Nothing is left to retry: a second run has nothing to do.
        let again = dir.ok(&["run", "--workers", "1", "--max-attempts", "2"]);
        assert!(done_ids(&again).is_empty(), "{again}");
    }

    /// A store that refuses a write (here locked by another program for longer than the
    /// busy timeout) stops the run with its error; the jobs it held are put back, so that
    /// they do not look alive, and the next run resumes them without a new attempt.
    #[cfg(unix)]
    #[test]
    fn an_error_of_the_store_releases_the_held_jobs() {
        let dir = Dir::new("store-error");
        dir.write("g.json", &grid("locked", 200, 100_000, "0.1", 1));
        dir.ok(&["plan", "g.json"]);
        let args = [
            "run",
            "--workers",
            "1",
            "--checkpoint-every",
            "0",
            "--stale-after",
            "5",
        ];
        let child = dir.spawn(&args);
        let store = dir.store();
        wait_for_checkpoint(&store);
        let lock = dir.raw();
        lock.execute_batch("BEGIN IMMEDIATE").unwrap();
        // The run's next write (within a second) gives up after its --stale-after, 5 s; its
        // release of the job then gets through once the lock is gone.
        std::thread::sleep(std::time::Duration::from_secs(8));
        lock.execute_batch("COMMIT").unwrap();
        let run = util::finish(child, &args);
        assert_eq!(run.code, Some(1), "{run}");
        assert!(run.stderr.contains("database is locked"), "{run}");
        assert!(run.stderr.contains("note: 1 job released"), "{run}");
        let job = &util::jobs(&store)[0];
        assert_eq!((job.state, job.attempts), (JobState::Pending, 1), "{run}");
    }
}
