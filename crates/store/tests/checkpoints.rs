//! Checkpoints round-trip byte-exact; corrupt ones are reported and never handed out.

mod common;

use common::{blob, point, scalar, TempDir};
use granular_store::{fnv1a64, CheckpointStatus, JobId, NewCheckpoint, Store};
use rusqlite::Connection;

/// A file store with one job, claimed by `"a"` at t = 1000, with a checkpoint of `bytes`
/// and partial statistics.
fn saved(dir: &TempDir, bytes: &[u8]) -> (Store, JobId) {
    let mut store = Store::open(dir.db()).unwrap();
    store.plan_sweep("s", "{}", [common::job(0)]).unwrap();
    let job = store.claim_job("a", 1000.0, 60.0, 3).unwrap().unwrap().job;
    let checkpoint = NewCheckpoint {
        blob: bytes,
        format_version: 7,
        collisions_per_particle: 1234.5,
        wall_s: 67.25,
    };
    let saved = store
        .save_checkpoint(
            job,
            "a",
            &checkpoint,
            &[point("lambda", 0, 0.5), point("lambda", 1, 0.52)],
            &[scalar("lambda", 0.52, 0.01, 1234.5)],
        )
        .unwrap();
    assert!(saved);
    (store, job)
}

#[test]
fn a_checkpoint_round_trips_byte_exact() {
    let dir = TempDir::new("roundtrip");
    let bytes = blob(1 << 20, 42);
    let (mut store, job) = saved(&dir, &bytes);
    assert!(store.release_job(job, "a").unwrap());
    drop(store);

    let mut store = Store::open(dir.db()).unwrap();
    let claim = store.claim_job("b", 1001.0, 60.0, 3).unwrap().unwrap();
    let CheckpointStatus::Valid(c) = claim.checkpoint else {
        panic!("expected a valid checkpoint, got {:?}", claim.checkpoint);
    };
    assert!(c.blob == bytes, "blob differs after the round trip");
    assert_eq!(c.format_version, 7);
    assert_eq!((c.collisions_per_particle, c.wall_s), (1234.5, 67.25));
    assert_eq!(c.worker, "a");
    assert!(c.saved_at > 0.0);
    assert_eq!(store.series(job).unwrap().len(), 2);
    assert_eq!(store.job_scalars(job).unwrap().len(), 1);
    let row = store.job(job).unwrap().unwrap();
    assert_eq!((row.progress, row.wall_s), (1234.5, 67.25));

    // The stored checksum is FNV-1a 64 of the bytes, as documented.
    let raw = Connection::open(dir.db()).unwrap();
    let stored: i64 = raw
        .query_row(
            "SELECT checksum FROM checkpoints WHERE job_id = ?1",
            [job],
            |r| r.get(0),
        )
        .unwrap();
    assert_eq!(stored as u64, fnv1a64(&bytes));
}

#[test]
fn an_empty_blob_is_a_valid_checkpoint() {
    let dir = TempDir::new("empty");
    let (store, job) = saved(&dir, &[]);
    assert!(
        matches!(store.checkpoint(job).unwrap(), CheckpointStatus::Valid(c) if c.blob.is_empty())
    );
}

/// Tampers with the stored blob through a separate raw connection, then lets worker `"b"`
/// take the job over; the corrupt checkpoint must be reported, discarded with its partial
/// statistics, and never handed out.
fn assert_tamper_detected(
    name: &str,
    tamper: impl FnOnce(&Connection, JobId),
    expected_len: usize,
) {
    let dir = TempDir::new(name);
    let bytes = blob(10_000, 9);
    let (mut store, job) = saved(&dir, &bytes);

    let raw = Connection::open(dir.db()).unwrap();
    tamper(&raw, job);
    drop(raw);

    // Inspection reports it without discarding it.
    let seen = store.checkpoint(job).unwrap();
    assert!(matches!(seen, CheckpointStatus::Corrupt { .. }), "{seen:?}");
    assert!(matches!(
        store.checkpoint(job).unwrap(),
        CheckpointStatus::Corrupt { .. }
    ));

    let claim = store.claim_job("b", 2000.0, 60.0, 3).unwrap().unwrap();
    match claim.checkpoint {
        CheckpointStatus::Corrupt {
            stored,
            computed,
            len,
            collisions_per_particle,
        } => {
            assert_eq!(stored, fnv1a64(&bytes));
            assert_ne!(computed, stored);
            assert_eq!(len, expected_len);
            assert_eq!(collisions_per_particle, 1234.5);
        }
        other => panic!("expected Corrupt, got {other:?}"),
    }
    // The job restarts from scratch: no checkpoint, no partial statistics, no progress.
    assert_eq!(store.checkpoint(job).unwrap(), CheckpointStatus::Absent);
    assert!(store.series(job).unwrap().is_empty());
    assert!(store.job_scalars(job).unwrap().is_empty());
    let row = store.job(job).unwrap().unwrap();
    assert_eq!((row.progress, row.wall_s), (0.0, 0.0));
    assert_eq!(row.attempts, 2);
}

/// Runs one `UPDATE` on the checkpoint of `job`.
fn update(raw: &Connection, sql: &str, params: impl rusqlite::Params) {
    assert_eq!(raw.execute(sql, params).unwrap(), 1);
}

#[test]
fn a_flipped_bit_is_reported_corrupt() {
    assert_tamper_detected(
        "flip",
        |raw, job| {
            let mut bytes: Vec<u8> = raw
                .query_row(
                    "SELECT blob FROM checkpoints WHERE job_id = ?1",
                    [job],
                    |r| r.get(0),
                )
                .unwrap();
            bytes[5000] ^= 0x10;
            update(
                raw,
                "UPDATE checkpoints SET blob = ?2 WHERE job_id = ?1",
                (job, bytes),
            );
        },
        10_000,
    );
}

#[test]
fn a_truncated_blob_is_reported_corrupt() {
    assert_tamper_detected(
        "truncate",
        |raw, job| {
            update(
                raw,
                "UPDATE checkpoints SET blob = substr(blob, 1, 100) WHERE job_id = ?1",
                [job],
            )
        },
        100,
    );
}

#[test]
fn a_blob_replaced_from_elsewhere_is_reported_corrupt() {
    assert_tamper_detected(
        "zeroed",
        |raw, job| {
            update(
                raw,
                "UPDATE checkpoints SET blob = zeroblob(10000) WHERE job_id = ?1",
                [job],
            )
        },
        10_000,
    );
}

#[test]
fn discard_checkpoint_restarts_a_job_from_scratch() {
    let dir = TempDir::new("discard");
    let (mut store, job) = saved(&dir, b"format 7 that the engine no longer reads");
    assert!(!store.discard_checkpoint(job, "someone else").unwrap());
    assert!(matches!(
        store.checkpoint(job).unwrap(),
        CheckpointStatus::Valid(_)
    ));
    assert!(store.discard_checkpoint(job, "a").unwrap());
    assert_eq!(store.checkpoint(job).unwrap(), CheckpointStatus::Absent);
    assert!(store.series(job).unwrap().is_empty());
    assert!(store.job_scalars(job).unwrap().is_empty());
    assert_eq!(store.job(job).unwrap().unwrap().progress, 0.0);
}

#[test]
fn a_new_checkpoint_replaces_the_old_one_and_upserts_series() {
    let dir = TempDir::new("replace-ok");
    let (mut store, job) = saved(&dir, b"first");
    let second = NewCheckpoint {
        blob: b"second",
        format_version: 8,
        collisions_per_particle: 2000.0,
        wall_s: 100.0,
    };
    assert!(store
        .save_checkpoint(job, "a", &second, &[point("lambda", 2, 0.53)], &[])
        .unwrap());
    let CheckpointStatus::Valid(c) = store.checkpoint(job).unwrap() else {
        panic!("expected a valid checkpoint");
    };
    assert_eq!((c.blob.as_slice(), c.format_version), (&b"second"[..], 8));
    let idx: Vec<u32> = store.series(job).unwrap().iter().map(|p| p.idx).collect();
    assert_eq!(idx, vec![0, 1, 2]);
    assert!(
        store.job_scalars(job).unwrap().is_empty(),
        "scalars are replaced as a set"
    );
}
