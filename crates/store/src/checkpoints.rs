//! Checkpoints: the engine state of an unfinished job, with its partial statistics.
//!
//! A checkpoint is written in the same transaction as the statistics accumulated up to it,
//! so after any crash the stored state and the stored statistics describe the same instant.
//! Its checksum is computed here on save and verified on every load.

use rusqlite::{Connection, OptionalExtension, TransactionBehavior};

use crate::jobs::owns;
use crate::migrations::{CHECKPOINTS, CURVES, JOBS, SCALARS, SERIES};
use crate::results::{replace_scalars, upsert_series, Scalar, SeriesPoint};
use crate::{check_amount, check_nonempty, unix_now, JobId, Result, Store};

/// 64-bit FNV-1a of `bytes` (offset basis `0xcbf29ce484222325`, prime `0x100000001b3`).
///
/// Detects accidental corruption (a flipped bit, truncation, a foreign blob); it is not a
/// defence against deliberate tampering.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes.iter().fold(OFFSET_BASIS, |hash, &byte| {
        (hash ^ u64::from(byte)).wrapping_mul(PRIME)
    })
}

/// A checkpoint to save with [`Store::save_checkpoint`].
#[derive(Debug, Clone, Copy)]
pub struct NewCheckpoint<'a> {
    /// Engine state, opaque bytes.
    pub blob: &'a [u8],
    /// The engine's version of the blob's format, returned unchanged on load.
    pub format_version: u32,
    /// Collisions per particle of the saved state.
    pub collisions_per_particle: f64,
    /// Wall seconds spent to reach the saved state, over all resumptions.
    pub wall_s: f64,
}

/// A checkpoint whose checksum matched.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// Engine state, byte-exact as saved.
    pub blob: Vec<u8>,
    /// As given to [`Store::save_checkpoint`].
    pub format_version: u32,
    /// Collisions per particle of the saved state.
    pub collisions_per_particle: f64,
    /// Wall seconds spent to reach it.
    pub wall_s: f64,
    /// The worker that saved it.
    pub worker: String,
    /// Unix seconds when it was saved.
    pub saved_at: f64,
}

/// What a job has to resume from.
#[derive(Debug, Clone, PartialEq)]
pub enum CheckpointStatus {
    /// No checkpoint: start from scratch.
    Absent,
    /// A checkpoint whose checksum matched: resume from it (if its format is readable;
    /// otherwise call [`Store::discard_checkpoint`] and start from scratch).
    Valid(Checkpoint),
    /// A checkpoint whose bytes do not match their checksum. Warn and start from scratch;
    /// [`Store::claim_job`] has already discarded it with the job's partial statistics.
    Corrupt {
        /// The checksum stored with the blob.
        stored: u64,
        /// The checksum of the bytes found.
        computed: u64,
        /// How many bytes were found.
        len: usize,
        /// Collisions per particle the checkpoint claimed to hold (the work lost).
        collisions_per_particle: f64,
    },
}

impl Store {
    /// Saves the checkpoint of `job` and its partial statistics in one transaction, if
    /// `worker` still holds the job; returns whether it did (if not, nothing is written).
    ///
    /// Replaces the previous checkpoint and the job's whole set of scalars with `scalars`;
    /// upserts `series` rows by `(name, idx)`, so pass either the new rows or all of them.
    /// Also sets the job's progress and wall time to those of the checkpoint.
    pub fn save_checkpoint(
        &mut self,
        job: JobId,
        worker: &str,
        checkpoint: &NewCheckpoint<'_>,
        series: &[SeriesPoint],
        scalars: &[Scalar],
    ) -> Result<bool> {
        check_nonempty("worker", worker)?;
        check_amount(
            "checkpoint collisions_per_particle",
            checkpoint.collisions_per_particle,
        )?;
        check_amount("checkpoint wall_s", checkpoint.wall_s)?;
        let checksum = fnv1a64(checkpoint.blob);
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        if !owns(&tx, job, worker)? {
            return Ok(false);
        }
        let sql = format!(
            "INSERT INTO {CHECKPOINTS}
                 (job_id, blob, format_version, checksum, collisions_per_particle, wall_s,
                  worker, saved_at)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)
             ON CONFLICT (job_id) DO UPDATE SET
                 blob = excluded.blob, format_version = excluded.format_version,
                 checksum = excluded.checksum,
                 collisions_per_particle = excluded.collisions_per_particle,
                 wall_s = excluded.wall_s, worker = excluded.worker, saved_at = excluded.saved_at"
        );
        tx.prepare_cached(&sql)?.execute((
            job,
            checkpoint.blob,
            checkpoint.format_version,
            checksum as i64,
            checkpoint.collisions_per_particle,
            checkpoint.wall_s,
            worker,
            unix_now(),
        ))?;
        replace_scalars(&tx, job, scalars)?;
        upsert_series(&tx, job, series)?;
        set_progress(
            &tx,
            job,
            checkpoint.collisions_per_particle,
            checkpoint.wall_s,
        )?;
        tx.commit()?;
        Ok(true)
    }

    /// The verified checkpoint of `job`, for inspection. Unlike [`Store::claim_job`] this
    /// only reads: a corrupt checkpoint is reported, not discarded.
    pub fn checkpoint(&self, job: JobId) -> Result<CheckpointStatus> {
        load_checkpoint(&self.conn, job)
    }

    /// Deletes the checkpoint and all partial statistics of `job` and resets its progress, if
    /// `worker` holds it; returns whether it did. For a caller that cannot use a valid
    /// checkpoint (an unknown `format_version`, a blob that does not decode) and restarts
    /// the job from scratch.
    pub fn discard_checkpoint(&mut self, job: JobId, worker: &str) -> Result<bool> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        if !owns(&tx, job, worker)? {
            return Ok(false);
        }
        clear_progress(&tx, job)?;
        tx.commit()?;
        Ok(true)
    }
}

/// Reads and verifies the checkpoint of `job`.
pub(crate) fn load_checkpoint(conn: &Connection, job: JobId) -> Result<CheckpointStatus> {
    let sql = format!(
        "SELECT blob, format_version, checksum, collisions_per_particle, wall_s, worker, saved_at
         FROM {CHECKPOINTS} WHERE job_id = ?1"
    );
    let row = conn
        .prepare_cached(&sql)?
        .query_row([job], |r| {
            let stored: i64 = r.get(2)?;
            Ok((
                stored as u64,
                Checkpoint {
                    blob: r.get(0)?,
                    format_version: r.get(1)?,
                    collisions_per_particle: r.get(3)?,
                    wall_s: r.get(4)?,
                    worker: r.get(5)?,
                    saved_at: r.get(6)?,
                },
            ))
        })
        .optional()?;
    Ok(match row {
        None => CheckpointStatus::Absent,
        Some((stored, checkpoint)) => {
            let computed = fnv1a64(&checkpoint.blob);
            if computed == stored {
                CheckpointStatus::Valid(checkpoint)
            } else {
                CheckpointStatus::Corrupt {
                    stored,
                    computed,
                    len: checkpoint.blob.len(),
                    collisions_per_particle: checkpoint.collisions_per_particle,
                }
            }
        }
    })
}

/// Deletes the checkpoint of `job`.
pub(crate) fn delete_checkpoint(conn: &Connection, job: JobId) -> Result<()> {
    let sql = format!("DELETE FROM {CHECKPOINTS} WHERE job_id = ?1");
    conn.prepare_cached(&sql)?.execute([job])?;
    Ok(())
}

/// Sets `jobs.progress` and `jobs.wall_s`.
pub(crate) fn set_progress(conn: &Connection, job: JobId, cpp: f64, wall_s: f64) -> Result<()> {
    let sql = format!("UPDATE {JOBS} SET progress = ?2, wall_s = ?3 WHERE id = ?1");
    conn.prepare_cached(&sql)?.execute((job, cpp, wall_s))?;
    Ok(())
}

/// Returns `job` to a clean slate: no checkpoint, no statistics, no progress.
pub(crate) fn clear_progress(conn: &Connection, job: JobId) -> Result<()> {
    delete_checkpoint(conn, job)?;
    for table in [SCALARS, SERIES, CURVES] {
        let sql = format!("DELETE FROM {table} WHERE job_id = ?1");
        conn.prepare_cached(&sql)?.execute([job])?;
    }
    set_progress(conn, job, 0.0, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_published_test_vectors() {
        // From the FNV reference test suite (Landon Curt Noll, "FNV-1a 64-bit").
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
