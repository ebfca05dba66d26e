//! The job life cycle: claim, heartbeat, stale takeover, failure, release, finish.

mod common;

use common::{blob, claim, planned, point, scalar};
use granular_store::{
    CheckpointStatus, ClaimOrigin, Curve, JobResult, JobState, NewCheckpoint, Store, StoreError,
};

fn checkpoint(bytes: &[u8], cpp: f64) -> NewCheckpoint<'_> {
    NewCheckpoint {
        blob: bytes,
        format_version: 1,
        collisions_per_particle: cpp,
        wall_s: cpp / 100.0,
    }
}

fn state(store: &Store, job: granular_store::JobId) -> (JobState, u32) {
    let row = store.job(job).unwrap().unwrap();
    (row.state, row.attempts)
}

#[test]
fn jobs_are_claimed_in_id_order_once_each() {
    let (mut store, _, ids) = planned(3);
    let claimed: Vec<_> = (0..3)
        .map(|_| claim(&mut store, "w").unwrap().job)
        .collect();
    assert_eq!(claimed, ids);
    assert!(claim(&mut store, "w").is_none());
    let first = store.job(ids[0]).unwrap().unwrap();
    assert_eq!(first.state, JobState::Running);
    assert_eq!(first.worker.as_deref(), Some("w"));
    assert_eq!(first.heartbeat, Some(1000.0));
    assert_eq!(first.attempts, 1);
}

#[test]
fn a_claim_of_one_sweep_takes_only_its_jobs() {
    let (mut store, _, ids) = planned(3);
    // A second sweep shares the last job of "s" and adds one of its own.
    store
        .plan_sweep("t", r#"{"grid":{}}"#, [common::job(2), common::job(7)])
        .unwrap();
    let t_only = store.jobs(Some("t")).unwrap()[1].id;
    let of = |store: &mut Store, sweep| {
        store
            .claim_job_of(Some(sweep), "w", 1000.0, 60.0, 3)
            .unwrap()
            .map(|c| c.job)
    };
    assert_eq!(of(&mut store, "t"), Some(ids[2]));
    assert_eq!(of(&mut store, "t"), Some(t_only));
    assert_eq!(of(&mut store, "t"), None);
    // The other sweep's jobs were left pending, and are claimed in order.
    assert_eq!(state(&store, ids[0]), (JobState::Pending, 0));
    assert_eq!(of(&mut store, "s"), Some(ids[0]));
    assert_eq!(claim(&mut store, "w").map(|c| c.job), Some(ids[1]));
    let unknown = store.claim_job_of(Some("u"), "w", 1000.0, 60.0, 3);
    assert!(matches!(unknown, Err(StoreError::UnknownSweep(n)) if n == "u"));
}

#[test]
fn a_stale_running_job_is_taken_over() {
    let (mut store, _, ids) = planned(1);
    let job = ids[0];
    let first = store.claim_job("a", 1000.0, 60.0, 3).unwrap().unwrap();
    assert_eq!(
        (first.job, first.attempts, first.origin),
        (job, 1, ClaimOrigin::Pending)
    );
    let bytes = blob(4096, 1);
    assert!(store
        .save_checkpoint(job, "a", &checkpoint(&bytes, 500.0), &[], &[])
        .unwrap());

    // Fresh heartbeats keep it: at 1100 the cutoff is 1040 and the last beat was at 1050.
    assert!(store.heartbeat(job, "a", 1050.0, 600.0, 6.0).unwrap());
    assert!(store.claim_job("b", 1100.0, 60.0, 3).unwrap().is_none());

    // Silence past the staleness limit: b takes over, as a new attempt, from a's checkpoint.
    let taken = store.claim_job("b", 1111.0, 60.0, 3).unwrap().unwrap();
    assert_eq!(taken.job, job);
    assert_eq!(taken.attempts, 2);
    assert_eq!(
        taken.origin,
        ClaimOrigin::Stale {
            previous_worker: "a".into(),
            last_heartbeat: 1050.0
        }
    );
    match &taken.checkpoint {
        CheckpointStatus::Valid(c) => {
            assert_eq!(c.blob, bytes);
            assert_eq!(c.worker, "a");
        }
        other => panic!("expected the checkpoint, got {other:?}"),
    }
    let row = store.job(job).unwrap().unwrap();
    assert_eq!(row.worker.as_deref(), Some("b"));
    assert_eq!(row.progress, 500.0, "progress after the checkpoint is lost");

    // The old worker has lost the job: everything it tries is refused and writes nothing.
    assert!(!store.heartbeat(job, "a", 1112.0, 700.0, 7.0).unwrap());
    assert!(!store
        .save_checkpoint(job, "a", &checkpoint(b"stale", 700.0), &[], &[])
        .unwrap());
    let result = JobResult {
        scalars: &[scalar("T", 1.0, 0.1, 700.0)],
        series: &[],
        curves: &[],
        collisions_per_particle: 700.0,
        wall_s: 7.0,
        results_version: 1,
    };
    assert!(!store.finish_job(job, "a", &result).unwrap());
    assert_eq!(store.fail_job(job, "a", "boom", 3).unwrap(), None);
    assert!(!store.release_job(job, "a").unwrap());
    assert!(!store.discard_checkpoint(job, "a").unwrap());
    assert_eq!(state(&store, job), (JobState::Running, 2));
    assert!(store.job_scalars(job).unwrap().is_empty());
    assert!(
        matches!(store.checkpoint(job).unwrap(), CheckpointStatus::Valid(c) if c.blob == bytes)
    );

    assert!(store.finish_job(job, "b", &result).unwrap());
    assert_eq!(state(&store, job), (JobState::Done, 2));
}

#[test]
fn a_heartbeat_from_the_future_is_stale_too() {
    // A clock set back (or a damaged store) leaves a heartbeat later than now: within the
    // staleness limit it may be a live worker's, beyond it no worker can have sent it, and
    // waiting for it to age would wait for as long as it lies ahead.
    let (mut store, _, ids) = planned(1);
    let job = ids[0];
    store.claim_job("a", 1000.0, 60.0, 3).unwrap().unwrap();
    assert!(store.heartbeat(job, "a", 5000.0, 10.0, 1.0).unwrap());
    assert!(store.claim_job("b", 4950.0, 60.0, 3).unwrap().is_none());
    let taken = store.claim_job("b", 1100.0, 60.0, 3).unwrap().unwrap();
    assert_eq!(taken.job, job);
    assert_eq!(
        taken.origin,
        ClaimOrigin::Stale {
            previous_worker: "a".into(),
            last_heartbeat: 5000.0
        }
    );
    // The worker that wrote it has lost the job; with no attempt left it fails instead.
    assert!(!store.heartbeat(job, "a", 1101.0, 11.0, 1.1).unwrap());
    assert!(store.heartbeat(job, "b", 9000.0, 1.0, 0.1).unwrap());
    let failed = store.fail_abandoned(1200.0, 60.0, 2).unwrap();
    assert_eq!(failed.len(), 1);
    assert_eq!(state(&store, job), (JobState::Failed, 2));
}

#[test]
fn a_stale_job_without_attempts_left_is_failed_not_claimed() {
    let (mut store, _, ids) = planned(2);
    let first = store.claim_job("a", 1000.0, 60.0, 1).unwrap().unwrap();
    assert_eq!(first.job, ids[0]);
    store
        .save_checkpoint(ids[0], "a", &checkpoint(b"state", 10.0), &[], &[])
        .unwrap();
    // b skips the dead job (failing it) and takes the next one.
    let next = store.claim_job("b", 2000.0, 60.0, 1).unwrap().unwrap();
    assert_eq!(next.job, ids[1]);
    let dead = store.job(ids[0]).unwrap().unwrap();
    assert_eq!(dead.state, JobState::Failed);
    assert_eq!(dead.attempts, 1);
    let error = dead.last_error.unwrap();
    assert!(
        error.contains("worker a") && error.contains("heartbeats"),
        "{error}"
    );
    assert!(dead.finished_at.is_some());
    // A kill from outside looks the same as a job that kills its process: the failed job
    // keeps its checkpoint, and a run that allows another attempt resumes it.
    assert!(store.claim_job("b", 2001.0, 60.0, 1).unwrap().is_none());
    let again = store.claim_job("c", 2002.0, 60.0, 2).unwrap().unwrap();
    assert_eq!((again.job, again.attempts), (ids[0], 2));
    assert!(matches!(again.origin, ClaimOrigin::Failed { ref last_error } if *last_error == error));
    assert!(matches!(&again.checkpoint, CheckpointStatus::Valid(k) if k.blob == b"state"));
    let row = store.job(ids[0]).unwrap().unwrap();
    assert_eq!((row.state, row.finished_at), (JobState::Running, None));
}

#[test]
fn fail_abandoned_names_the_jobs_it_fails() {
    let (mut store, _, ids) = planned(2);
    store.claim_job("a", 1000.0, 60.0, 1).unwrap().unwrap();
    store.claim_job("b", 1050.0, 60.0, 1).unwrap().unwrap();
    // At 1100 only a's heartbeat (1000) is older than 60 s.
    let failed = store.fail_abandoned(1100.0, 60.0, 1).unwrap();
    assert_eq!(failed.len(), 1, "{failed:?}");
    assert_eq!(failed[0].0, ids[0]);
    assert!(failed[0].1.contains("worker a"), "{}", failed[0].1);
    assert_eq!(store.job(ids[0]).unwrap().unwrap().state, JobState::Failed);
    assert_eq!(store.job(ids[1]).unwrap().unwrap().state, JobState::Running);
    // With attempts left, a dead worker's job is not failed but left to be taken over.
    assert!(store.fail_abandoned(1200.0, 60.0, 2).unwrap().is_empty());
    assert_eq!(store.job(ids[1]).unwrap().unwrap().state, JobState::Running);
    assert!(store.fail_abandoned(1200.0, f64::NAN, 2).is_err());
}

#[test]
fn fail_job_retries_then_marks_failed() {
    let (mut store, _, ids) = planned(1);
    let job = ids[0];
    for attempt in 1..=3 {
        let c = store.claim_job("w", 1000.0, 60.0, 3).unwrap().unwrap();
        assert_eq!((c.job, c.attempts), (job, attempt));
        if attempt == 1 {
            assert_eq!(c.checkpoint, CheckpointStatus::Absent);
            store
                .save_checkpoint(job, "w", &checkpoint(b"after one", 50.0), &[], &[])
                .unwrap();
        } else {
            // A retry resumes from the checkpoint saved before the failure.
            assert!(matches!(&c.checkpoint, CheckpointStatus::Valid(k) if k.blob == b"after one"));
        }
        let error = format!("non-finite time in attempt {attempt}");
        let expected = if attempt < 3 {
            JobState::Pending
        } else {
            JobState::Failed
        };
        assert_eq!(store.fail_job(job, "w", &error, 3).unwrap(), Some(expected));
        let row = store.job(job).unwrap().unwrap();
        assert_eq!((row.state, row.attempts), (expected, attempt));
        assert_eq!(row.last_error, Some(error));
    }
    assert!(store.claim_job("w", 1000.0, 60.0, 3).unwrap().is_none());
    let status = store.status().unwrap();
    assert_eq!(status.counts.failed, 1);
    assert_eq!(status.sweeps[0].counts.failed, 1);
    // The failed job keeps its checkpoint: a run that allows a fourth attempt resumes it.
    let c = store.claim_job("w", 1001.0, 60.0, 4).unwrap().unwrap();
    assert_eq!((c.job, c.attempts), (job, 4));
    assert!(matches!(&c.checkpoint, CheckpointStatus::Valid(k) if k.blob == b"after one"));
    assert_eq!(store.status().unwrap().counts.failed, 0);
}

#[test]
fn a_released_job_resumes_without_using_an_attempt() {
    let (mut store, _, ids) = planned(1);
    let job = ids[0];
    let c = store.claim_job("w1", 1000.0, 60.0, 1).unwrap().unwrap();
    assert_eq!(c.attempts, 1);
    let bytes = blob(1000, 7);
    store
        .save_checkpoint(
            job,
            "w1",
            &checkpoint(&bytes, 300.0),
            &[point("T", 0, 1.0)],
            &[],
        )
        .unwrap();
    // A heartbeat past the checkpoint, then a release: the job shows the progress it will
    // resume from, not the heartbeat's.
    assert!(store.heartbeat(job, "w1", 1000.5, 450.0, 9.0).unwrap());
    assert!(store.release_job(job, "w1").unwrap());
    assert_eq!(state(&store, job), (JobState::Pending, 1));
    let row = store.job(job).unwrap().unwrap();
    assert_eq!(row.progress, 300.0);

    // max_attempts = 1 is used up, yet the released job is claimable: resuming is free.
    let again = store.claim_job("w2", 1001.0, 60.0, 1).unwrap().unwrap();
    assert_eq!(
        (again.job, again.attempts, again.origin),
        (job, 1, ClaimOrigin::Released)
    );
    assert!(matches!(&again.checkpoint, CheckpointStatus::Valid(k) if k.blob == bytes));
    assert_eq!(store.series(job).unwrap(), vec![point("T", 0, 1.0)]);

    // After a release the next start from pending is a normal one again.
    assert_eq!(
        store.fail_job(job, "w2", "oom", 2).unwrap(),
        Some(JobState::Pending)
    );
    let retry = store.claim_job("w2", 1002.0, 60.0, 2).unwrap().unwrap();
    assert_eq!((retry.attempts, retry.origin), (2, ClaimOrigin::Pending));
}

#[test]
fn finish_job_writes_results_and_removes_the_checkpoint() {
    let (mut store, _, ids) = planned(2);
    let job = claim(&mut store, "w").unwrap().job;
    assert_eq!(job, ids[0]);
    store
        .save_checkpoint(
            job,
            "w",
            &checkpoint(&blob(2048, 3), 100.0),
            &[point("T", 0, 0.9)],
            &[
                scalar("T", 0.9, 0.2, 100.0),
                scalar("stale-name", 1.0, 1.0, 100.0),
            ],
        )
        .unwrap();
    assert_eq!(
        store.job_scalars(job).unwrap().len(),
        2,
        "partial scalars are visible"
    );
    assert!(
        store.scalars(None).unwrap().is_empty(),
        "but not as results"
    );

    let scalars = [
        scalar("T", 1.0, 0.05, 200.0),
        scalar("lambda", -0.25, f64::NAN, 200.0),
        scalar("theta", f64::INFINITY, 0.0, 200.0),
    ];
    let curves = [Curve {
        name: "vdf.Cx".into(),
        payload: r#"{"x":[-1,0,1],"y":[0.2,0.6,0.2]}"#.into(),
    }];
    let result = JobResult {
        scalars: &scalars,
        series: &[point("T", 1, 1.0)],
        curves: &curves,
        collisions_per_particle: 200.0,
        wall_s: 2.0,
        results_version: 1,
    };
    assert!(store.finish_job(job, "w", &result).unwrap());

    assert_eq!(store.checkpoint(job).unwrap(), CheckpointStatus::Absent);
    let row = store.job(job).unwrap().unwrap();
    assert_eq!(row.state, JobState::Done);
    assert_eq!((row.progress, row.wall_s), (200.0, 2.0));
    assert!(row.finished_at.is_some());

    let stored = store.job_scalars(job).unwrap();
    let names: Vec<_> = stored.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["T", "lambda", "theta"],
        "the final set replaces the partial one"
    );
    assert_eq!(stored[0], scalars[0]);
    assert_eq!(stored[1].mean, -0.25);
    assert!(stored[1].stderr.is_nan(), "NaN round-trips");
    assert_eq!(stored[2].mean, f64::INFINITY);

    let rows = store.scalars(Some("s")).unwrap();
    assert_eq!(rows.len(), 3);
    assert!(rows
        .iter()
        .all(|r| r.job == job && r.scene == common::job(0).1));
    assert_eq!(rows[0].scalar, scalars[0]);
    assert_eq!(store.scalars(None).unwrap().len(), 3);

    assert_eq!(
        store.series(job).unwrap(),
        vec![point("T", 0, 0.9), point("T", 1, 1.0)]
    );
    assert_eq!(store.curves(job).unwrap(), curves);

    let status = store.status().unwrap();
    assert_eq!(
        (
            status.counts.done,
            status.counts.running,
            status.counts.pending
        ),
        (1, 0, 1)
    );
    assert_eq!(status.wall_s, 2.0);
    assert_eq!(status.progress, 200.0);

    let next = claim(&mut store, "w").unwrap();
    assert_eq!(next.job, ids[1], "a done job is never claimed again");
}

#[test]
fn finish_job_refuses_a_curve_that_is_not_json_and_writes_nothing() {
    let (mut store, _, ids) = planned(1);
    let job = claim(&mut store, "w").unwrap().job;
    let result = JobResult {
        scalars: &[scalar("T", 1.0, 0.1, 10.0)],
        series: &[],
        curves: &[Curve {
            name: "g_r".into(),
            payload: "[1, 2".into(),
        }],
        collisions_per_particle: 10.0,
        wall_s: 1.0,
        results_version: 1,
    };
    let err = store.finish_job(job, "w", &result).unwrap_err();
    assert!(err.to_string().contains("g_r"), "{err}");
    assert_eq!(state(&store, ids[0]), (JobState::Running, 1));
    assert!(store.job_scalars(job).unwrap().is_empty());
}

#[test]
fn bad_numbers_are_refused() {
    let (mut store, _, _) = planned(1);
    assert!(store.claim_job("w", f64::NAN, 60.0, 3).is_err());
    assert!(store.claim_job("w", 1000.0, -1.0, 3).is_err());
    assert!(store.claim_job("", 1000.0, 60.0, 3).is_err());
    let c = store
        .claim_job("w", 1000.0, f64::INFINITY, 3)
        .unwrap()
        .unwrap();
    assert!(store.heartbeat(c.job, "w", 1001.0, f64::NAN, 1.0).is_err());
    assert!(store
        .save_checkpoint(c.job, "w", &checkpoint(b"x", -5.0), &[], &[])
        .is_err());
}

/// A done job keeps the version of the estimators that made its results; putting back the
/// older ones takes exactly the done jobs of lower versions (of the sweep asked for), deletes
/// their results and resets them to never run, and leaves the current and newer ones, and
/// the jobs not done, as they were.
#[test]
fn done_jobs_of_older_results_are_put_back_with_their_results_deleted() {
    let (mut store, _, ids) = planned(5);
    let other = store
        .plan_sweep("other", r#"{"grid":{}}"#, [common::job(4)])
        .unwrap();
    assert_eq!(other.existing, 1, "job 4 is in both sweeps");
    // Versions 0, 1, 2 and 0 for jobs 0–3; job 4 stays running.
    for (i, version) in [0, 1, 2, 0].into_iter().enumerate() {
        let c = claim(&mut store, "w").unwrap();
        assert_eq!(c.job, ids[i]);
        let result = JobResult {
            scalars: &[scalar("T", 1.0, 0.1, 100.0)],
            series: &[point("T", 0, 1.0)],
            curves: &[Curve {
                name: "vdf".into(),
                payload: "[1]".into(),
            }],
            collisions_per_particle: 100.0,
            wall_s: 1.0,
            results_version: version,
        };
        assert!(store.finish_job(c.job, "w", &result).unwrap());
        assert_eq!(
            store.job(c.job).unwrap().unwrap().results_version,
            Some(version)
        );
    }
    assert_eq!(claim(&mut store, "w").unwrap().job, ids[4]);
    assert_eq!(store.job(ids[4]).unwrap().unwrap().results_version, None);

    // Only sweep "other": job 4 is running, so nothing.
    assert!(store
        .requeue_older_results(Some("other"), 1)
        .unwrap()
        .is_empty());
    let again = store.requeue_older_results(Some("s"), 1).unwrap();
    assert_eq!(again, vec![ids[0], ids[3]]);
    for &job in &again {
        let row = store.job(job).unwrap().unwrap();
        assert_eq!(row.state, JobState::Pending);
        assert_eq!(
            (row.attempts, row.progress, row.wall_s),
            (0, 0.0, 0.0),
            "as never run"
        );
        assert_eq!((row.results_version, row.finished_at), (None, None));
        assert!(store.job_scalars(job).unwrap().is_empty());
        assert!(store.series(job).unwrap().is_empty());
        assert!(store.curves(job).unwrap().is_empty());
    }
    for (job, version) in [(ids[1], 1), (ids[2], 2)] {
        let row = store.job(job).unwrap().unwrap();
        assert_eq!(
            (row.state, row.results_version),
            (JobState::Done, Some(version))
        );
        assert_eq!(store.job_scalars(job).unwrap().len(), 1);
        assert_eq!(store.series(job).unwrap().len(), 1);
        assert_eq!(store.curves(job).unwrap().len(), 1);
    }
    assert_eq!(state(&store, ids[4]), (JobState::Running, 1));
    // Put back, they run again (a first attempt); a second call finds nothing.
    assert!(store.requeue_older_results(None, 1).unwrap().is_empty());
    let c = claim(&mut store, "w").unwrap();
    assert_eq!(
        (c.job, c.attempts, c.origin),
        (ids[0], 1, ClaimOrigin::Pending)
    );
    assert!(matches!(
        store.requeue_older_results(Some("nope"), 1),
        Err(granular_store::StoreError::UnknownSweep(_))
    ));
}
