//! Results: scalars, series and curves, and finishing a job.
//!
//! `mean` and `stderr` may be NaN (too few blocks for an error bar, an undefined ratio);
//! SQLite has no NaN, so they are stored as NULL and read back as NaN. Infinities are stored
//! as they are.

use rusqlite::{Connection, Row, TransactionBehavior};
use serde::{Deserialize, Serialize};

use crate::checkpoints::{delete_checkpoint, set_progress};
use crate::migrations::{CURVES, JOBS, SCALARS, SERIES, SWEEP_JOBS};
use crate::sweeps::resolve_sweep;
use crate::{
    check_amount, check_json, check_nonempty, jobs::owns, unix_now, JobId, JobState, Result, Store,
};

/// A steady-state average (`scalars` row).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scalar {
    /// Observable name, e.g. `lambda` or `kurtosis.Cx`.
    pub name: String,
    /// The average.
    pub mean: f64,
    /// Its standard error, accounting for time correlation.
    pub stderr: f64,
    /// Number of blocks behind `stderr`.
    pub blocks: u32,
    /// Collisions per particle of the run behind the estimate.
    pub collisions_per_particle: f64,
    /// Wall seconds of the run behind the estimate.
    pub wall_s: f64,
}

/// One point of a statistic against run time (`series` row).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeriesPoint {
    /// Observable name, or a conservation check (`energy_drift`, `momentum_drift`).
    pub name: String,
    /// Position in the series, from 0.
    pub idx: u32,
    /// Collisions per particle at this point.
    pub collisions_per_particle: f64,
    /// Wall seconds at this point.
    pub wall_s: f64,
    /// The estimate at this point.
    pub mean: f64,
    /// Its standard error.
    pub stderr: f64,
}

/// A histogram, profile or correlation function (`curves` row): one JSON document whose
/// shape the caller chooses, e.g. `{"x": [...], "y": [...], "err": [...]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Curve name, e.g. `vdf.Cx` or `g_r`.
    pub name: String,
    /// JSON text.
    pub payload: String,
}

/// Everything [`Store::finish_job`] writes.
#[derive(Debug, Clone, Copy)]
pub struct JobResult<'a> {
    /// Final scalars: replace all the job's scalars.
    pub scalars: &'a [Scalar],
    /// Series rows, upserted by `(name, idx)` (rows saved with checkpoints are kept).
    pub series: &'a [SeriesPoint],
    /// Final curves: replace all the job's curves.
    pub curves: &'a [Curve],
    /// Collisions per particle of the whole run.
    pub collisions_per_particle: f64,
    /// Wall seconds of the whole run, over all resumptions.
    pub wall_s: f64,
    /// The version of the caller's estimators that made these results, kept with the job
    /// ([`crate::JobRow::results_version`]) so that results of older estimators can be told
    /// apart and measured again ([`Store::requeue_older_results`]).
    pub results_version: u32,
}

/// A scalar of a done job, with the job's scene ([`Store::scalars`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScalarRow {
    /// The job.
    pub job: JobId,
    /// Its scene, JSON text.
    pub scene: String,
    /// The scalar.
    #[serde(flatten)]
    pub scalar: Scalar,
}

impl Store {
    /// Writes the results of `job`, marks it done and deletes its checkpoint, in one
    /// transaction, if `worker` still holds the job; returns whether it did (if not,
    /// nothing is written). Clears `last_error`.
    pub fn finish_job(&mut self, job: JobId, worker: &str, result: &JobResult<'_>) -> Result<bool> {
        check_nonempty("worker", worker)?;
        check_amount("collisions_per_particle", result.collisions_per_particle)?;
        check_amount("wall_s", result.wall_s)?;
        for curve in result.curves {
            check_json(
                || format!("curve {:?} of job {job}", curve.name),
                &curve.payload,
            )?;
        }
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        if !owns(&tx, job, worker)? {
            return Ok(false);
        }
        replace_scalars(&tx, job, result.scalars)?;
        upsert_series(&tx, job, result.series)?;
        replace_curves(&tx, job, result.curves)?;
        delete_checkpoint(&tx, job)?;
        set_progress(&tx, job, result.collisions_per_particle, result.wall_s)?;
        let sql = format!(
            "UPDATE {JOBS} SET state = ?2, finished_at = ?3, last_error = NULL,
                 results_version = ?4
             WHERE id = ?1"
        );
        tx.prepare_cached(&sql)?.execute((
            job,
            JobState::Done,
            unix_now(),
            result.results_version,
        ))?;
        tx.commit()?;
        Ok(true)
    }

    /// Scalars of done jobs, of one sweep or of all, ordered by job id then name.
    pub fn scalars(&self, sweep: Option<&str>) -> Result<Vec<ScalarRow>> {
        let sweep = resolve_sweep(&self.conn, sweep)?;
        let sql = format!(
            "SELECT j.id, j.scene, s.name, s.mean, s.stderr, s.blocks,
                    s.collisions_per_particle, s.wall_s
             FROM {SCALARS} s JOIN {JOBS} j ON j.id = s.job_id
             WHERE j.state = 'done'
               AND (?1 IS NULL OR j.id IN (SELECT job_id FROM {SWEEP_JOBS} WHERE sweep_id = ?1))
             ORDER BY j.id, s.name"
        );
        let mut stmt = self.conn.prepare_cached(&sql)?;
        let rows = stmt.query_map([sweep], |r| {
            Ok(ScalarRow {
                job: r.get(0)?,
                scene: r.get(1)?,
                scalar: scalar(r, 2)?,
            })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// The current scalars of `job` in any state (partial, as of its latest checkpoint,
    /// while it is not done), ordered by name.
    pub fn job_scalars(&self, job: JobId) -> Result<Vec<Scalar>> {
        let sql = format!(
            "SELECT name, mean, stderr, blocks, collisions_per_particle, wall_s
             FROM {SCALARS} WHERE job_id = ?1 ORDER BY name"
        );
        let mut stmt = self.conn.prepare_cached(&sql)?;
        let rows = stmt.query_map([job], |r| scalar(r, 0))?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// The series of `job`, ordered by name then index.
    pub fn series(&self, job: JobId) -> Result<Vec<SeriesPoint>> {
        let sql = format!(
            "SELECT name, idx, collisions_per_particle, wall_s, mean, stderr
             FROM {SERIES} WHERE job_id = ?1 ORDER BY name, idx"
        );
        let mut stmt = self.conn.prepare_cached(&sql)?;
        let rows = stmt.query_map([job], |r| {
            Ok(SeriesPoint {
                name: r.get(0)?,
                idx: r.get(1)?,
                collisions_per_particle: r.get(2)?,
                wall_s: r.get(3)?,
                mean: nan_from_null(r, 4)?,
                stderr: nan_from_null(r, 5)?,
            })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// The curves of `job`, ordered by name.
    pub fn curves(&self, job: JobId) -> Result<Vec<Curve>> {
        let sql = format!("SELECT name, payload FROM {CURVES} WHERE job_id = ?1 ORDER BY name");
        let mut stmt = self.conn.prepare_cached(&sql)?;
        let rows = stmt.query_map([job], |r| {
            Ok(Curve {
                name: r.get(0)?,
                payload: r.get(1)?,
            })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }
}

fn scalar(r: &Row<'_>, first: usize) -> rusqlite::Result<Scalar> {
    Ok(Scalar {
        name: r.get(first)?,
        mean: nan_from_null(r, first + 1)?,
        stderr: nan_from_null(r, first + 2)?,
        blocks: r.get(first + 3)?,
        collisions_per_particle: r.get(first + 4)?,
        wall_s: r.get(first + 5)?,
    })
}

fn nan_from_null(r: &Row<'_>, i: usize) -> rusqlite::Result<f64> {
    Ok(r.get::<_, Option<f64>>(i)?.unwrap_or(f64::NAN))
}

fn null_from_nan(x: f64) -> Option<f64> {
    (!x.is_nan()).then_some(x)
}

/// Replaces the whole set of scalars of `job`.
pub(crate) fn replace_scalars(conn: &Connection, job: JobId, scalars: &[Scalar]) -> Result<()> {
    let sql = format!("DELETE FROM {SCALARS} WHERE job_id = ?1");
    conn.prepare_cached(&sql)?.execute([job])?;
    let sql = format!(
        "INSERT INTO {SCALARS}
             (job_id, name, mean, stderr, blocks, collisions_per_particle, wall_s)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"
    );
    let mut stmt = conn.prepare_cached(&sql)?;
    for s in scalars {
        check_nonempty("scalar name", &s.name)?;
        check_amount("scalar collisions_per_particle", s.collisions_per_particle)?;
        check_amount("scalar wall_s", s.wall_s)?;
        stmt.execute((
            job,
            &s.name,
            null_from_nan(s.mean),
            null_from_nan(s.stderr),
            s.blocks,
            s.collisions_per_particle,
            s.wall_s,
        ))?;
    }
    Ok(())
}

/// Inserts or overwrites series rows of `job` by `(name, idx)`.
pub(crate) fn upsert_series(conn: &Connection, job: JobId, series: &[SeriesPoint]) -> Result<()> {
    let sql = format!(
        "INSERT OR REPLACE INTO {SERIES}
             (job_id, name, idx, collisions_per_particle, wall_s, mean, stderr)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"
    );
    let mut stmt = conn.prepare_cached(&sql)?;
    for p in series {
        check_nonempty("series name", &p.name)?;
        check_amount("series collisions_per_particle", p.collisions_per_particle)?;
        check_amount("series wall_s", p.wall_s)?;
        stmt.execute((
            job,
            &p.name,
            p.idx,
            p.collisions_per_particle,
            p.wall_s,
            null_from_nan(p.mean),
            null_from_nan(p.stderr),
        ))?;
    }
    Ok(())
}

/// Replaces the whole set of curves of `job`.
fn replace_curves(conn: &Connection, job: JobId, curves: &[Curve]) -> Result<()> {
    let sql = format!("DELETE FROM {CURVES} WHERE job_id = ?1");
    conn.prepare_cached(&sql)?.execute([job])?;
    let sql = format!("INSERT INTO {CURVES} (job_id, name, payload) VALUES (?1, ?2, ?3)");
    let mut stmt = conn.prepare_cached(&sql)?;
    for c in curves {
        check_nonempty("curve name", &c.name)?;
        stmt.execute((job, &c.name, &c.payload))?;
    }
    Ok(())
}
