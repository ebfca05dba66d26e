//! `sweep status`: jobs per state, per sweep and in total.

use serde::Serialize;

use crate::migrations::{JOBS, SWEEPS, SWEEP_JOBS};
use crate::{JobState, Result, Store, SweepId};

/// Number of jobs in each state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct StateCounts {
    /// Waiting to be claimed.
    pub pending: u64,
    /// Claimed by a worker (possibly a dead one, until its heartbeat goes stale).
    pub running: u64,
    /// Finished.
    pub done: u64,
    /// Out of attempts.
    pub failed: u64,
}

impl StateCounts {
    /// All jobs.
    pub fn total(&self) -> u64 {
        self.pending + self.running + self.done + self.failed
    }

    /// The count of one state.
    pub fn get(&self, state: JobState) -> u64 {
        match state {
            JobState::Pending => self.pending,
            JobState::Running => self.running,
            JobState::Done => self.done,
            JobState::Failed => self.failed,
        }
    }

    fn add(&mut self, state: JobState, n: u64) {
        match state {
            JobState::Pending => self.pending += n,
            JobState::Running => self.running += n,
            JobState::Done => self.done += n,
            JobState::Failed => self.failed += n,
        }
    }
}

/// The jobs of one sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepStatus {
    /// The sweep.
    pub sweep: SweepId,
    /// Its name.
    pub name: String,
    /// Its jobs per state.
    pub counts: StateCounts,
    /// Sum of `jobs.wall_s` over its jobs.
    pub wall_s: f64,
    /// Sum of `jobs.progress` (collisions per particle) over its jobs.
    pub progress: f64,
}

/// What [`Store::status`] returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Status {
    /// Every sweep, oldest first, including those without jobs.
    pub sweeps: Vec<SweepStatus>,
    /// Distinct jobs per state: a job shared by two sweeps counts once here, once in each
    /// sweep, so the sweeps' counts may add up to more than this.
    pub counts: StateCounts,
    /// Sum of `jobs.wall_s` over distinct jobs.
    pub wall_s: f64,
    /// Sum of `jobs.progress` over distinct jobs.
    pub progress: f64,
}

impl Store {
    /// Jobs per state per sweep, and totals of wall time and progress.
    pub fn status(&self) -> Result<Status> {
        // One read transaction, so the three queries see one snapshot. Unchecked is sound:
        // `Store` is not `Sync` and no method holds a transaction while calling another.
        let tx = self.conn.unchecked_transaction()?;
        let status = read_status(&tx)?;
        tx.commit()?;
        Ok(status)
    }
}

/// The body of [`Store::status`], inside its read transaction.
fn read_status(conn: &rusqlite::Connection) -> Result<Status> {
    let sql = format!("SELECT id, name FROM {SWEEPS} ORDER BY id");
    let mut sweeps = conn
        .prepare_cached(&sql)?
        .query_map([], |r| {
            Ok(SweepStatus {
                sweep: r.get(0)?,
                name: r.get(1)?,
                counts: StateCounts::default(),
                wall_s: 0.0,
                progress: 0.0,
            })
        })?
        .collect::<rusqlite::Result<Vec<_>>>()?;

    let sql = format!(
        "SELECT sj.sweep_id, j.state, count(*), total(j.wall_s), total(j.progress)
         FROM {SWEEP_JOBS} sj JOIN {JOBS} j ON j.id = sj.job_id
         GROUP BY sj.sweep_id, j.state"
    );
    let mut stmt = conn.prepare_cached(&sql)?;
    let rows = stmt.query_map([], |r| {
        Ok((
            r.get::<_, SweepId>(0)?,
            r.get::<_, JobState>(1)?,
            r.get::<_, u64>(2)?,
            r.get::<_, f64>(3)?,
            r.get::<_, f64>(4)?,
        ))
    })?;
    for row in rows {
        let (sweep, state, n, wall_s, progress) = row?;
        // Sweeps are never deleted, so every sweep_id is in `sweeps`.
        if let Some(s) = sweeps.iter_mut().find(|s| s.sweep == sweep) {
            s.counts.add(state, n);
            s.wall_s += wall_s;
            s.progress += progress;
        }
    }

    let mut status = Status {
        sweeps,
        counts: StateCounts::default(),
        wall_s: 0.0,
        progress: 0.0,
    };
    let sql = format!(
        "SELECT state, count(*), total(wall_s), total(progress) FROM {JOBS} GROUP BY state"
    );
    let mut stmt = conn.prepare_cached(&sql)?;
    let rows = stmt.query_map([], |r| {
        Ok((
            r.get::<_, JobState>(0)?,
            r.get::<_, u64>(1)?,
            r.get::<_, f64>(2)?,
            r.get::<_, f64>(3)?,
        ))
    })?;
    for row in rows {
        let (state, n, wall_s, progress) = row?;
        status.counts.add(state, n);
        status.wall_s += wall_s;
        status.progress += progress;
    }
    Ok(status)
}
