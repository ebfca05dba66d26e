//! The job life cycle: claim, heartbeat, fail, release; and listing jobs.
//!
//! What counts as an attempt: `jobs.attempts` is the number of times the job was *started*
//! by [`Store::claim_job`] — from `pending` (first run, or a retry after
//! [`Store::fail_job`]) or by taking over a `running` job whose heartbeat went stale. Resuming
//! a job put back by [`Store::release_job`] (Ctrl-C) is not a new attempt.

use rusqlite::{Connection, OptionalExtension, Row, TransactionBehavior};
use serde::Serialize;

use crate::checkpoints::{clear_progress, load_checkpoint, set_progress};
use crate::migrations::{CHECKPOINTS, CURVES, JOBS, SCALARS, SERIES, SWEEP_JOBS};
use crate::sweeps::resolve_sweep;
use crate::{
    check_amount, check_nonempty, unix_now, CheckpointStatus, JobId, JobState, Result, Store,
    StoreError,
};

/// A job claimed by [`Store::claim_job`]: the worker now holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The job.
    pub job: JobId,
    /// Identity of its canonical scene.
    pub hash: String,
    /// The scene, JSON text.
    pub scene: String,
    /// Attempts including this one.
    pub attempts: u32,
    /// Why the job was claimable.
    pub origin: ClaimOrigin,
    /// What to resume from. `Valid` only if the checksum matched; a `Corrupt` one has been
    /// discarded, with the job's partial statistics.
    pub checkpoint: CheckpointStatus,
}

/// Why a job was claimable.
#[derive(Debug, Clone, PartialEq)]
pub enum ClaimOrigin {
    /// It was pending: never run, or to be retried after a failure. A new attempt.
    Pending,
    /// It was put back by [`Store::release_job`]. Not a new attempt.
    Released,
    /// It had failed for good, and this run allows more attempts than it has had: a new
    /// attempt, from its checkpoint if it has one.
    Failed {
        /// Why it failed last.
        last_error: String,
    },
    /// It was running but its worker stopped heartbeating. A new attempt.
    Stale {
        /// The worker that held it.
        previous_worker: String,
        /// Its last heartbeat, unix seconds.
        last_heartbeat: f64,
    },
}

/// One job, as listed by [`Store::jobs`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JobRow {
    /// Its id.
    pub id: JobId,
    /// Identity of its canonical scene.
    pub hash: String,
    /// The scene, JSON text.
    pub scene: String,
    /// Where it is in its life cycle.
    pub state: JobState,
    /// Starts so far (see the module documentation).
    pub attempts: u32,
    /// Why the latest attempt failed (cleared when the job is done).
    pub last_error: Option<String>,
    /// The worker holding it, or that last held it.
    pub worker: Option<String>,
    /// Its worker's latest heartbeat, unix seconds.
    pub heartbeat: Option<f64>,
    /// Collisions per particle of its current state.
    pub progress: f64,
    /// Wall seconds spent on its current state.
    pub wall_s: f64,
    /// Unix seconds when planned.
    pub created_at: f64,
    /// Unix seconds of the latest claim.
    pub started_at: Option<f64>,
    /// Unix seconds when it became done or failed.
    pub finished_at: Option<f64>,
    /// The version of the caller's estimators that made its results
    /// ([`crate::JobResult::results_version`]); `None` while it is not done, and for jobs done
    /// before stores recorded it (schema version 1).
    pub results_version: Option<u32>,
}

impl Store {
    /// Atomically claims the lowest-id claimable job for `worker` at time `now` (unix
    /// seconds), or returns `None` if there is none.
    ///
    /// Claimable are: a `pending` job with `attempts < max_attempts`; a `pending` job put
    /// back by [`Store::release_job`], whatever its attempts, since resuming it is not a
    /// new attempt; a `running` job whose heartbeat is older than `now - stale_after_s`
    /// (its worker died), or later than `now + stale_after_s` (a heartbeat from the future:
    /// a clock set back, or a damaged store; a live worker that still holds the job learns
    /// of the takeover at its next [`Store::heartbeat`] and stops), with `attempts <
    /// max_attempts`; a `failed` job with `attempts <
    /// max_attempts` (a run that allows more attempts than it had retries it). A stale
    /// `running` job that has no attempt left is marked `failed` instead, with an error
    /// naming its worker ([`Store::fail_abandoned`]). Pending and failed jobs without
    /// attempts left stay as they are (a later run with a larger `max_attempts` may take
    /// them). A failed job keeps its checkpoint, so such a retry resumes from it.
    ///
    /// The claimed job becomes `running` with this worker and `heartbeat = now`. Its latest
    /// checkpoint comes verified in [`Claim::checkpoint`]; unless it is `Valid`, the job
    /// restarts from scratch, so its checkpoint and partial statistics are deleted and its
    /// progress reset, in the same transaction. With a `Valid` one, progress and wall time
    /// are reset to the checkpoint's (work after it is lost).
    pub fn claim_job(
        &mut self,
        worker: &str,
        now: f64,
        stale_after_s: f64,
        max_attempts: u32,
    ) -> Result<Option<Claim>> {
        self.claim_job_of(None, worker, now, stale_after_s, max_attempts)
    }

    /// [`Store::claim_job`] among the jobs of one sweep (`None`: of the store). The stale jobs
    /// without attempts left are failed store-wide, as a claim of any job would. An unknown
    /// sweep name is [`StoreError::UnknownSweep`].
    pub fn claim_job_of(
        &mut self,
        sweep: Option<&str>,
        worker: &str,
        now: f64,
        stale_after_s: f64,
        max_attempts: u32,
    ) -> Result<Option<Claim>> {
        check_nonempty("worker", worker)?;
        check_amount("now", now)?;
        check_stale_after(stale_after_s)?;
        let (cutoff, ahead) = (now - stale_after_s, now + stale_after_s);
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let sweep = resolve_sweep(&tx, sweep)?;
        fail_exhausted_stale(&tx, (cutoff, ahead), max_attempts)?;

        let pick = format!(
            "SELECT id, hash, scene, state, attempts, released, worker, heartbeat, last_error
             FROM {JOBS}
             WHERE ((state = 'pending' AND (released = 1 OR attempts < ?1))
                OR (state = 'running' AND (heartbeat < ?2 OR heartbeat > ?3) AND attempts < ?1)
                OR (state = 'failed' AND attempts < ?1))
               AND (?4 IS NULL OR id IN (SELECT job_id FROM {SWEEP_JOBS} WHERE sweep_id = ?4))
             ORDER BY id LIMIT 1"
        );
        let picked = tx
            .prepare_cached(&pick)?
            .query_row((max_attempts, cutoff, ahead, sweep), |r| {
                Ok((
                    r.get::<_, JobId>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, JobState>(3)?,
                    r.get::<_, u32>(4)?,
                    r.get::<_, bool>(5)?,
                    r.get::<_, Option<String>>(6)?,
                    r.get::<_, Option<f64>>(7)?,
                    r.get::<_, Option<String>>(8)?,
                ))
            })
            .optional()?;
        let Some((job, hash, scene, state, attempts, released, previous, heartbeat, error)) =
            picked
        else {
            tx.commit()?; // keeps the stale jobs just marked failed
            return Ok(None);
        };
        let origin = match state {
            JobState::Running => ClaimOrigin::Stale {
                previous_worker: previous.unwrap_or_default(),
                last_heartbeat: heartbeat.unwrap_or(f64::NAN),
            },
            JobState::Failed => ClaimOrigin::Failed {
                last_error: error.unwrap_or_default(),
            },
            _ if released => ClaimOrigin::Released,
            _ => ClaimOrigin::Pending,
        };
        let attempts = match origin {
            ClaimOrigin::Released => attempts,
            _ => attempts + 1,
        };
        let start = format!(
            "UPDATE {JOBS} SET state = 'running', worker = ?2, heartbeat = ?3, started_at = ?3,
                 attempts = ?4, released = 0, finished_at = NULL
             WHERE id = ?1"
        );
        tx.prepare_cached(&start)?
            .execute((job, worker, now, attempts))?;

        let checkpoint = load_checkpoint(&tx, job)?;
        match &checkpoint {
            CheckpointStatus::Valid(c) => {
                set_progress(&tx, job, c.collisions_per_particle, c.wall_s)?
            }
            CheckpointStatus::Absent | CheckpointStatus::Corrupt { .. } => {
                clear_progress(&tx, job)?
            }
        }
        tx.commit()?;
        Ok(Some(Claim {
            job,
            hash,
            scene,
            attempts,
            origin,
            checkpoint,
        }))
    }

    /// Records that `worker` is alive and working on `job`, if it still holds the job;
    /// returns whether it does. `false` means the job was taken over: stop working on it.
    pub fn heartbeat(
        &mut self,
        job: JobId,
        worker: &str,
        now: f64,
        progress: f64,
        wall_s: f64,
    ) -> Result<bool> {
        check_amount("now", now)?;
        check_amount("progress", progress)?;
        check_amount("wall_s", wall_s)?;
        let sql = format!(
            "UPDATE {JOBS} SET heartbeat = ?3, progress = ?4, wall_s = ?5
             WHERE id = ?1 AND state = 'running' AND worker = ?2"
        );
        let changed = self
            .conn
            .prepare_cached(&sql)?
            .execute((job, worker, now, progress, wall_s))?;
        Ok(changed == 1)
    }

    /// Records that the current attempt of `job` failed with `error`, if `worker` holds the
    /// job. Returns the new state — `Pending` (to be retried, from its checkpoint if any)
    /// while `attempts < max_attempts`, else `Failed` (its checkpoint and partial statistics
    /// kept, for a run that allows more attempts) — or `None` if `worker` does not hold the
    /// job (nothing written).
    pub fn fail_job(
        &mut self,
        job: JobId,
        worker: &str,
        error: &str,
        max_attempts: u32,
    ) -> Result<Option<JobState>> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let Some(attempts) = owned_attempts(&tx, job, worker)? else {
            return Ok(None);
        };
        let state = if attempts < max_attempts {
            JobState::Pending
        } else {
            JobState::Failed
        };
        let finished_at = (state == JobState::Failed).then(unix_now);
        let sql = format!(
            "UPDATE {JOBS} SET state = ?2, last_error = ?3, finished_at = ?4, released = 0
             WHERE id = ?1"
        );
        tx.prepare_cached(&sql)?
            .execute((job, state, error, finished_at))?;
        tx.commit()?;
        Ok(Some(state))
    }

    /// Marks `failed` the `running` jobs whose worker stopped heartbeating before `now -
    /// stale_after_s` and that have no attempt left under `max_attempts` (what
    /// [`Store::claim_job`] does before it claims), and returns each with its error and its
    /// attempts, so that a run can say so. Their checkpoints are kept.
    pub fn fail_abandoned(
        &mut self,
        now: f64,
        stale_after_s: f64,
        max_attempts: u32,
    ) -> Result<Vec<(JobId, String, u32)>> {
        check_amount("now", now)?;
        check_stale_after(stale_after_s)?;
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let failed = fail_exhausted_stale(
            &tx,
            (now - stale_after_s, now + stale_after_s),
            max_attempts,
        )?;
        tx.commit()?;
        Ok(failed)
    }

    /// Puts `job` back to `pending`, keeping its checkpoint, statistics and attempts, if
    /// `worker` holds it; returns whether it did. For an orderly stop (Ctrl-C): checkpoint
    /// first, then release. The next claim resumes it and does not count a new attempt. Its
    /// progress and wall time become its checkpoint's (none: 0), where it will resume, not
    /// those of its last heartbeat.
    pub fn release_job(&mut self, job: JobId, worker: &str) -> Result<bool> {
        let sql = format!(
            "UPDATE {JOBS} SET state = 'pending', released = 1,
                 progress = COALESCE(
                     (SELECT collisions_per_particle FROM {CHECKPOINTS} WHERE job_id = ?1), 0.0),
                 wall_s = COALESCE((SELECT wall_s FROM {CHECKPOINTS} WHERE job_id = ?1), 0.0)
             WHERE id = ?1 AND state = 'running' AND worker = ?2"
        );
        let changed = self.conn.prepare_cached(&sql)?.execute((job, worker))?;
        Ok(changed == 1)
    }

    /// The job with this id, if any.
    pub fn job(&self, id: JobId) -> Result<Option<JobRow>> {
        let version = self.results_version_column();
        let sql = format!("SELECT {JOB_COLUMNS}, {version} FROM {JOBS} WHERE id = ?1");
        let row = self
            .conn
            .prepare_cached(&sql)?
            .query_row([id], job_row)
            .optional()?;
        Ok(row)
    }

    /// The job with this scene hash, if any.
    pub fn job_by_hash(&self, hash: &str) -> Result<Option<JobRow>> {
        let version = self.results_version_column();
        let sql = format!("SELECT {JOB_COLUMNS}, {version} FROM {JOBS} WHERE hash = ?1");
        let row = self
            .conn
            .prepare_cached(&sql)?
            .query_row([hash], job_row)
            .optional()?;
        Ok(row)
    }

    /// The jobs of one sweep, or all jobs, by id. An unknown sweep name is
    /// [`StoreError::UnknownSweep`].
    pub fn jobs(&self, sweep: Option<&str>) -> Result<Vec<JobRow>> {
        let sweep = resolve_sweep(&self.conn, sweep)?;
        let version = self.results_version_column();
        let sql = format!(
            "SELECT {JOB_COLUMNS}, {version} FROM {JOBS}
             WHERE ?1 IS NULL OR id IN (SELECT job_id FROM {SWEEP_JOBS} WHERE sweep_id = ?1)
             ORDER BY id"
        );
        let mut stmt = self.conn.prepare_cached(&sql)?;
        let rows = stmt.query_map([sweep], job_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// The column of [`JobRow::results_version`], after [`JOB_COLUMNS`]: a store of schema 1
    /// (read as it is) has none.
    fn results_version_column(&self) -> &'static str {
        if self.version >= 2 {
            "results_version"
        } else {
            "NULL"
        }
    }

    /// Puts back to `pending`, as if never run, every done job (of `sweep`, or of the store)
    /// whose results were made by estimators older than `version`, or of an unknown version
    /// ([`JobRow::results_version`] `None`): deletes their results (scalars, series, curves)
    /// and resets their attempts, progress and wall time, in one transaction. Returns their
    /// ids. Jobs of a newer version than `version` are left alone. An unknown sweep name is
    /// [`StoreError::UnknownSweep`].
    pub fn requeue_older_results(
        &mut self,
        sweep: Option<&str>,
        version: u32,
    ) -> Result<Vec<JobId>> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let sweep = resolve_sweep(&tx, sweep)?;
        let sql = format!(
            "UPDATE {JOBS} SET state = 'pending', attempts = 0, released = 0, last_error = NULL,
                 worker = NULL, heartbeat = NULL, started_at = NULL, finished_at = NULL,
                 progress = 0, wall_s = 0, results_version = NULL
             WHERE state = 'done' AND (results_version IS NULL OR results_version < ?2)
               AND (?1 IS NULL OR id IN (SELECT job_id FROM {SWEEP_JOBS} WHERE sweep_id = ?1))
             RETURNING id"
        );
        let mut ids: Vec<JobId> = tx
            .prepare_cached(&sql)?
            .query_map((sweep, version), |r| r.get(0))?
            .collect::<rusqlite::Result<_>>()?;
        ids.sort();
        for table in [SCALARS, SERIES, CURVES] {
            let sql = format!("DELETE FROM {table} WHERE job_id = ?1");
            let mut stmt = tx.prepare_cached(&sql)?;
            for id in &ids {
                stmt.execute([id])?;
            }
        }
        tx.commit()?;
        Ok(ids)
    }
}

/// The columns of a [`JobRow`] but its `results_version`, as [`job_row`] reads them.
const JOB_COLUMNS: &str = "id, hash, scene, state, attempts, last_error, worker, heartbeat, \
                           progress, wall_s, created_at, started_at, finished_at";

fn job_row(r: &Row<'_>) -> rusqlite::Result<JobRow> {
    Ok(JobRow {
        id: r.get(0)?,
        hash: r.get(1)?,
        scene: r.get(2)?,
        state: r.get(3)?,
        attempts: r.get(4)?,
        last_error: r.get(5)?,
        worker: r.get(6)?,
        heartbeat: r.get(7)?,
        progress: r.get(8)?,
        wall_s: r.get(9)?,
        created_at: r.get(10)?,
        started_at: r.get(11)?,
        finished_at: r.get(12)?,
        results_version: r.get(13)?,
    })
}

/// The attempts of `job` if `worker` holds it (it is `running` under that name).
fn owned_attempts(conn: &Connection, job: JobId, worker: &str) -> Result<Option<u32>> {
    let sql =
        format!("SELECT attempts FROM {JOBS} WHERE id = ?1 AND state = 'running' AND worker = ?2");
    let attempts = conn
        .prepare_cached(&sql)?
        .query_row((job, worker), |r| r.get(0))
        .optional()?;
    Ok(attempts)
}

/// Whether `worker` holds `job`.
pub(crate) fn owns(conn: &Connection, job: JobId, worker: &str) -> Result<bool> {
    Ok(owned_attempts(conn, job, worker)?.is_some())
}

/// A heartbeat age past which a worker counts as dead: not negative (may be infinite).
fn check_stale_after(stale_after_s: f64) -> Result<()> {
    if stale_after_s.is_nan() || stale_after_s < 0.0 {
        return Err(StoreError::Invalid {
            what: "stale_after_s",
            reason: format!("must be >= 0 (may be infinite), got {stale_after_s}"),
        });
    }
    Ok(())
}

/// Marks `failed` the running jobs whose worker stopped heartbeating before `cutoff` (or whose
/// heartbeat lies beyond `ahead`, in the future) and that have no attempt left (their
/// checkpoints kept); returns each with its error and attempts.
fn fail_exhausted_stale(
    conn: &Connection,
    (cutoff, ahead): (f64, f64),
    max_attempts: u32,
) -> Result<Vec<(JobId, String, u32)>> {
    let sql = format!(
        "UPDATE {JOBS} SET state = 'failed', finished_at = ?3,
             last_error = printf('worker %s stopped sending heartbeats (last at unix time %.0f) \
                                  during attempt %d of %d', worker, heartbeat, attempts, ?1)
         WHERE state = 'running' AND (heartbeat < ?2 OR heartbeat > ?4) AND attempts >= ?1
         RETURNING id, last_error, attempts"
    );
    let mut stmt = conn.prepare_cached(&sql)?;
    let failed = stmt
        .query_map((max_attempts, cutoff, unix_now(), ahead), |r| {
            Ok((r.get(0)?, r.get(1)?, r.get(2)?))
        })?
        .collect::<rusqlite::Result<Vec<_>>>()?;
    Ok(failed)
}
