//! Planning: sweeps and the jobs they contain.
//!
//! A job is identified by the hash of its canonical scene, so adding the same scene twice, or
//! from two sweeps, yields one job linked to both sweeps.

use rusqlite::{Connection, OptionalExtension, TransactionBehavior};
use serde::Serialize;

use crate::migrations::{JOBS, SWEEPS, SWEEP_JOBS};
use crate::{check_json, check_nonempty, unix_now, JobId, Result, Store, StoreError, SweepId};

/// Counts of a batch of [`Store::add_jobs`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct AddedJobs {
    /// Jobs inserted by this batch.
    pub new: u64,
    /// Jobs that were already stored (possibly for another sweep); now linked to this one too.
    pub existing: u64,
}

/// What [`Store::plan_sweep`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct PlanOutcome {
    /// The sweep, new or updated.
    pub sweep: SweepId,
    /// Jobs inserted.
    pub new: u64,
    /// Jobs that were already stored.
    pub existing: u64,
    /// Jobs of the sweep's previous grid that the new one no longer holds.
    pub dropped: u64,
    /// Of those, the ones deleted: in no other sweep, and never started.
    pub deleted: u64,
}

/// One row of `sweeps`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// Its id.
    pub id: SweepId,
    /// Its unique name.
    pub name: String,
    /// The grid, JSON text as given.
    pub grid: String,
    /// Unix seconds of the first plan.
    pub created_at: f64,
    /// Unix seconds of the latest plan.
    pub updated_at: f64,
}

impl Store {
    /// Inserts a sweep, or replaces the grid of the sweep with this name. Returns its id.
    pub fn add_sweep(&mut self, name: &str, grid_json: &str) -> Result<SweepId> {
        upsert_sweep(&self.conn, name, grid_json)
    }

    /// Adds one job to `sweep`; see [`Store::add_jobs`]. Returns its id and whether it was
    /// newly inserted.
    pub fn add_job(
        &mut self,
        sweep: SweepId,
        hash: &str,
        scene_json: &str,
    ) -> Result<(JobId, bool)> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        require_sweep(&tx, sweep)?;
        let added = insert_job(&tx, sweep, hash, scene_json, unix_now())?;
        tx.commit()?;
        Ok(added)
    }

    /// Adds `(hash, scene_json)` jobs to `sweep` in one transaction: all of them or, on any
    /// error, none.
    ///
    /// Idempotent on the hash: a stored job is linked to `sweep` (if it was not already) and
    /// counted as existing. A stored hash with a different scene (compared as JSON values) is
    /// [`StoreError::HashConflict`].
    pub fn add_jobs<I, H, S>(&mut self, sweep: SweepId, jobs: I) -> Result<AddedJobs>
    where
        I: IntoIterator<Item = (H, S)>,
        H: AsRef<str>,
        S: AsRef<str>,
    {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        require_sweep(&tx, sweep)?;
        let added = insert_jobs(&tx, sweep, jobs)?;
        tx.commit()?;
        Ok(added)
    }

    /// The whole of `sweep plan` in one transaction: [`Store::add_sweep`] then
    /// [`Store::add_jobs`]. On any error nothing is written, not even the grid.
    ///
    /// Planning a name again replaces its grid: the sweep then holds exactly the jobs given.
    /// Jobs of its previous grid that are not among them leave it; those in no other sweep
    /// that never started (pending, no attempt) are deleted, so that `sweep run` does not run
    /// points the grid dropped. A dropped job with results or work in it stays in the store
    /// (`sweep export` lists it), as does one another sweep holds.
    pub fn plan_sweep<I, H, S>(
        &mut self,
        name: &str,
        grid_json: &str,
        jobs: I,
    ) -> Result<PlanOutcome>
    where
        I: IntoIterator<Item = (H, S)>,
        H: AsRef<str>,
        S: AsRef<str>,
    {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let sweep = upsert_sweep(&tx, name, grid_json)?;
        let before: Vec<JobId> = tx
            .prepare_cached(&format!(
                "SELECT job_id FROM {SWEEP_JOBS} WHERE sweep_id = ?1"
            ))?
            .query_map([sweep], |r| r.get(0))?
            .collect::<rusqlite::Result<_>>()?;
        tx.prepare_cached(&format!("DELETE FROM {SWEEP_JOBS} WHERE sweep_id = ?1"))?
            .execute([sweep])?;
        let AddedJobs { new, existing } = insert_jobs(&tx, sweep, jobs)?;
        let mut linked = tx.prepare_cached(&format!(
            "SELECT count(*) FROM {SWEEP_JOBS} WHERE sweep_id = ?1 AND job_id = ?2"
        ))?;
        let mut dropped = 0;
        for job in before {
            let n: i64 = linked.query_row((sweep, job), |r| r.get(0))?;
            dropped += u64::from(n == 0);
        }
        drop(linked);
        let deleted = tx
            .prepare_cached(&format!(
                "DELETE FROM {JOBS} WHERE state = 'pending' AND attempts = 0
                 AND id NOT IN (SELECT job_id FROM {SWEEP_JOBS})"
            ))?
            .execute([])? as u64;
        tx.commit()?;
        Ok(PlanOutcome {
            sweep,
            new,
            existing,
            dropped,
            deleted,
        })
    }

    /// The sweep with this name, if any.
    pub fn sweep(&self, name: &str) -> Result<Option<SweepRow>> {
        let sql =
            format!("SELECT id, name, grid, created_at, updated_at FROM {SWEEPS} WHERE name = ?1");
        let row = self
            .conn
            .prepare_cached(&sql)?
            .query_row([name], sweep_row)
            .optional()?;
        Ok(row)
    }

    /// All sweeps, oldest first.
    pub fn sweeps(&self) -> Result<Vec<SweepRow>> {
        let sql =
            format!("SELECT id, name, grid, created_at, updated_at FROM {SWEEPS} ORDER BY id");
        let mut stmt = self.conn.prepare_cached(&sql)?;
        let rows = stmt.query_map([], sweep_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }
}

fn sweep_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<SweepRow> {
    Ok(SweepRow {
        id: r.get(0)?,
        name: r.get(1)?,
        grid: r.get(2)?,
        created_at: r.get(3)?,
        updated_at: r.get(4)?,
    })
}

/// The id of the sweep named `name`, or [`StoreError::UnknownSweep`]; `None` passes through.
pub(crate) fn resolve_sweep(conn: &Connection, name: Option<&str>) -> Result<Option<SweepId>> {
    let Some(name) = name else { return Ok(None) };
    let sql = format!("SELECT id FROM {SWEEPS} WHERE name = ?1");
    conn.prepare_cached(&sql)?
        .query_row([name], |r| r.get(0))
        .optional()?
        .map(Some)
        .ok_or_else(|| StoreError::UnknownSweep(name.to_string()))
}

fn require_sweep(conn: &Connection, sweep: SweepId) -> Result<()> {
    let sql = format!("SELECT 1 FROM {SWEEPS} WHERE id = ?1");
    let found: Option<i64> = conn
        .prepare_cached(&sql)?
        .query_row([sweep], |r| r.get(0))
        .optional()?;
    found.map(|_| ()).ok_or(StoreError::UnknownSweepId(sweep))
}

fn upsert_sweep(conn: &Connection, name: &str, grid_json: &str) -> Result<SweepId> {
    check_nonempty("sweep name", name)?;
    check_json(|| format!("grid of sweep {name:?}"), grid_json)?;
    let sql = format!(
        "INSERT INTO {SWEEPS} (name, grid, created_at, updated_at) VALUES (?1, ?2, ?3, ?3)
         ON CONFLICT (name) DO UPDATE SET grid = excluded.grid, updated_at = excluded.updated_at
         RETURNING id"
    );
    let id = conn
        .prepare_cached(&sql)?
        .query_row((name, grid_json, unix_now()), |r| r.get(0))?;
    Ok(id)
}

fn insert_jobs<I, H, S>(conn: &Connection, sweep: SweepId, jobs: I) -> Result<AddedJobs>
where
    I: IntoIterator<Item = (H, S)>,
    H: AsRef<str>,
    S: AsRef<str>,
{
    let now = unix_now();
    let mut added = AddedJobs::default();
    for (hash, scene) in jobs {
        let (_, new) = insert_job(conn, sweep, hash.as_ref(), scene.as_ref(), now)?;
        if new {
            added.new += 1;
        } else {
            added.existing += 1;
        }
    }
    Ok(added)
}

/// Inserts the job unless its hash is stored, links it to `sweep`, and returns its id and
/// whether it is new. Runs inside the caller's transaction.
fn insert_job(
    conn: &Connection,
    sweep: SweepId,
    hash: &str,
    scene: &str,
    now: f64,
) -> Result<(JobId, bool)> {
    check_nonempty("job hash", hash)?;
    check_json(|| format!("scene of job {hash}"), scene)?;
    let insert = format!(
        "INSERT INTO {JOBS} (hash, scene, created_at) VALUES (?1, ?2, ?3)
         ON CONFLICT (hash) DO NOTHING RETURNING id"
    );
    let inserted: Option<JobId> = conn
        .prepare_cached(&insert)?
        .query_row((hash, scene, now), |r| r.get(0))
        .optional()?;
    let (id, new) = match inserted {
        Some(id) => (id, true),
        None => {
            let select = format!("SELECT id, scene FROM {JOBS} WHERE hash = ?1");
            let (id, stored): (JobId, String) = conn
                .prepare_cached(&select)?
                .query_row([hash], |r| Ok((r.get(0)?, r.get(1)?)))?;
            if !same_json(&stored, scene) {
                return Err(StoreError::HashConflict {
                    hash: hash.to_string(),
                });
            }
            (id, false)
        }
    };
    let link = format!(
        "INSERT INTO {SWEEP_JOBS} (sweep_id, job_id) VALUES (?1, ?2)
         ON CONFLICT (sweep_id, job_id) DO NOTHING"
    );
    conn.prepare_cached(&link)?.execute((sweep, id))?;
    Ok((id, new))
}

/// Equal as JSON values (whitespace and key order do not matter). Both texts are known to be
/// valid JSON: `a` was checked when stored, `b` just now.
fn same_json(a: &str, b: &str) -> bool {
    a == b
        || matches!(
            (serde_json::from_str::<serde_json::Value>(a), serde_json::from_str::<serde_json::Value>(b)),
            (Ok(x), Ok(y)) if x == y
        )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_json_ignores_layout_but_not_values() {
        assert!(same_json(
            r#"{"e":0.5,"mu":"inf"}"#,
            r#"{ "mu": "inf", "e": 0.5 }"#
        ));
        assert!(!same_json(r#"{"e":0.5}"#, r#"{"e":0.6}"#));
    }

    #[test]
    fn add_sweep_replaces_the_grid_of_an_existing_name() {
        let mut store = Store::open_in_memory().unwrap();
        let a = store.add_sweep("fig6", r#"{"grid": 1}"#).unwrap();
        let b = store.add_sweep("fig6", r#"{"grid": 2}"#).unwrap();
        assert_eq!(a, b);
        let row = store.sweep("fig6").unwrap().unwrap();
        assert_eq!(row.grid, r#"{"grid": 2}"#);
        assert!(row.updated_at >= row.created_at);
        assert_eq!(store.sweeps().unwrap().len(), 1);
        assert_eq!(store.sweep("fig7").unwrap(), None);
    }

    #[test]
    fn bad_input_is_refused_with_a_named_error() {
        let mut store = Store::open_in_memory().unwrap();
        let err = store.add_sweep("fig6", "{grid").unwrap_err();
        assert!(err.to_string().contains("grid of sweep \"fig6\""), "{err}");
        let err = store.add_sweep("", "{}").unwrap_err();
        assert!(err.to_string().contains("sweep name"), "{err}");
        let err = store.add_job(SweepId(99), "h", "{}").unwrap_err();
        assert!(
            matches!(err, StoreError::UnknownSweepId(SweepId(99))),
            "{err:?}"
        );
        let sweep = store.add_sweep("s", "{}").unwrap();
        let err = store.add_job(sweep, "", "{}").unwrap_err();
        assert!(err.to_string().contains("job hash"), "{err}");
        assert!(store.jobs(None).unwrap().is_empty());
    }
}
