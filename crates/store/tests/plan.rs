//! Planning: idempotent jobs shared by sweeps, and all-or-nothing batches.

mod common;

use common::{job, planned};
use granular_store::{AddedJobs, JobState, Store, StoreError};

#[test]
fn add_job_is_idempotent_across_sweeps() {
    let mut store = Store::open_in_memory().unwrap();
    let a = store.add_sweep("a", r#"{"v":1}"#).unwrap();
    let b = store.add_sweep("b", r#"{"v":2}"#).unwrap();
    assert_ne!(a, b);
    let (hash, scene) = job(1);
    let (id, new) = store.add_job(a, &hash, &scene).unwrap();
    assert!(new);
    assert_eq!(store.add_job(a, &hash, &scene).unwrap(), (id, false));
    // The same scene from another sweep, differently laid out: the same job.
    let relaid = scene.replace(',', ", ");
    assert_eq!(store.add_job(b, &hash, &relaid).unwrap(), (id, false));

    let in_a: Vec<_> = store
        .jobs(Some("a"))
        .unwrap()
        .iter()
        .map(|j| j.id)
        .collect();
    let in_b: Vec<_> = store
        .jobs(Some("b"))
        .unwrap()
        .iter()
        .map(|j| j.id)
        .collect();
    assert_eq!(in_a, vec![id]);
    assert_eq!(in_b, vec![id]);
    let all = store.jobs(None).unwrap();
    assert_eq!(all.len(), 1);
    assert_eq!(all[0].scene, scene, "the first scene text is kept");
    assert_eq!(all[0].state, JobState::Pending);
    assert_eq!(all[0].attempts, 0);

    let status = store.status().unwrap();
    assert_eq!(status.counts.total(), 1);
    assert_eq!(status.sweeps.len(), 2);
    assert!(status.sweeps.iter().all(|s| s.counts.pending == 1));
}

#[test]
fn a_hash_with_a_different_scene_is_a_conflict() {
    let mut store = Store::open_in_memory().unwrap();
    let s = store.add_sweep("s", "{}").unwrap();
    store.add_job(s, "h", r#"{"e":0.5}"#).unwrap();
    let err = store.add_job(s, "h", r#"{"e":0.6}"#).unwrap_err();
    assert!(
        matches!(&err, StoreError::HashConflict { hash } if hash == "h"),
        "{err:?}"
    );
}

#[test]
fn batch_counts_new_and_existing() {
    let (mut store, sweep, ids) = planned(5);
    assert_eq!(ids.len(), 5);
    let added = store.add_jobs(sweep, (3..8).map(job)).unwrap();
    assert_eq!(
        added,
        AddedJobs {
            new: 3,
            existing: 2
        }
    );
    let again = store
        .plan_sweep("s", r#"{"grid":{}}"#, (0..8).map(job))
        .unwrap();
    assert_eq!((again.sweep, again.new, again.existing), (sweep, 0, 8));
    assert_eq!(store.jobs(Some("s")).unwrap().len(), 8);
}

#[test]
fn a_failing_plan_writes_nothing_not_even_the_sweep() {
    let mut store = Store::open_in_memory().unwrap();
    let mut batch: Vec<_> = (0..50).map(job).collect();
    // Job 40 reuses the hash of job 3 with another scene: the batch fails there.
    batch[40].0 = batch[3].0.clone();
    let err = store
        .plan_sweep("fig6", r#"{"grid":1}"#, batch)
        .unwrap_err();
    assert!(matches!(err, StoreError::HashConflict { .. }), "{err:?}");
    assert_eq!(store.sweep("fig6").unwrap(), None);
    assert!(store.jobs(None).unwrap().is_empty());
    assert_eq!(store.status().unwrap().counts.total(), 0);
}

#[test]
fn a_failing_replan_keeps_the_old_grid_and_jobs() {
    let mut store = Store::open_in_memory().unwrap();
    store
        .plan_sweep("fig6", r#"{"grid":1}"#, (0..3).map(job))
        .unwrap();
    let mut batch: Vec<_> = (0..6).map(job).collect();
    batch[4].1 = r#"{"e": 0.5, "unterminated": "#.to_string();
    let err = store
        .plan_sweep("fig6", r#"{"grid":2}"#, batch)
        .unwrap_err();
    assert!(matches!(err, StoreError::InvalidJson { .. }), "{err:?}");
    assert!(err.to_string().contains("hash-00004"), "{err}");
    assert_eq!(store.sweep("fig6").unwrap().unwrap().grid, r#"{"grid":1}"#);
    assert_eq!(store.jobs(None).unwrap().len(), 3);
}

#[test]
fn a_failing_add_jobs_batch_writes_nothing() {
    let (mut store, _, _) = planned(2);
    let other = store.add_sweep("other", "{}").unwrap();
    // Job 0 exists; linking it to `other` must be rolled back too.
    let batch = vec![
        job(0),
        job(10),
        job(11),
        ("hash-00010".to_string(), "{}".to_string()),
    ];
    let err = store.add_jobs(other, batch).unwrap_err();
    assert!(matches!(err, StoreError::HashConflict { .. }), "{err:?}");
    assert!(store.jobs(Some("other")).unwrap().is_empty());
    assert_eq!(store.jobs(None).unwrap().len(), 2);
    assert_eq!(store.jobs(Some("s")).unwrap().len(), 2);
}

#[test]
fn unknown_sweep_names_are_errors_in_queries() {
    let (store, _, _) = planned(1);
    let err = store.jobs(Some("nope")).unwrap_err();
    assert!(
        matches!(&err, StoreError::UnknownSweep(n) if n == "nope"),
        "{err:?}"
    );
    assert!(matches!(
        store.scalars(Some("nope")),
        Err(StoreError::UnknownSweep(_))
    ));
}

/// Planning a name again replaces its grid: the sweep holds exactly the new jobs. Dropped
/// jobs that never started and belong to no other sweep are deleted (so that `sweep run`
/// does not run them); one that was started, or that another sweep holds, stays.
#[test]
fn a_replan_holds_only_the_new_grid_and_deletes_untouched_dropped_jobs() {
    let mut store = Store::open_in_memory().unwrap();
    store
        .plan_sweep("fig6", r#"{"grid":1}"#, (0..4).map(job))
        .unwrap();
    store
        .plan_sweep("other", r#"{"grid":0}"#, [job(1)])
        .unwrap();
    // Job 2 starts (a claim takes the lowest id first: job 0, then 1, then 2).
    let claimed: Vec<_> = (0..3)
        .map(|_| common::claim(&mut store, "w").unwrap().job)
        .collect();
    store.release_job(claimed[0], "w").unwrap();
    store.release_job(claimed[1], "w").unwrap();
    let outcome = store
        .plan_sweep("fig6", r#"{"grid":2}"#, [job(3), job(4)])
        .unwrap();
    assert_eq!((outcome.new, outcome.existing), (1, 1));
    // Jobs 0, 1, 2 left the sweep; none of them was never started and in no other sweep.
    assert_eq!((outcome.dropped, outcome.deleted), (3, 0));
    let in_sweep: Vec<String> = store
        .jobs(Some("fig6"))
        .unwrap()
        .into_iter()
        .map(|j| j.hash)
        .collect();
    assert_eq!(in_sweep, ["hash-00003", "hash-00004"]);
    assert_eq!(
        store.jobs(None).unwrap().len(),
        5,
        "started or shared jobs stay"
    );
    // Planning the first grid again brings jobs 0–2 back (0, 1, 2 as they were) and drops 4,
    // which never started and no other sweep holds: it is deleted.
    let outcome = store
        .plan_sweep("fig6", r#"{"grid":1}"#, (0..4).map(job))
        .unwrap();
    assert_eq!((outcome.new, outcome.existing), (0, 4));
    assert_eq!((outcome.dropped, outcome.deleted), (1, 1));
    let all: Vec<String> = store
        .jobs(None)
        .unwrap()
        .into_iter()
        .map(|j| j.hash)
        .collect();
    assert_eq!(
        all,
        ["hash-00000", "hash-00001", "hash-00002", "hash-00003"]
    );
    assert_eq!(store.sweep("fig6").unwrap().unwrap().grid, r#"{"grid":1}"#);
}
