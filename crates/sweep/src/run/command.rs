//! `sweep run`: its settings and entry point, and how the run works. The coordinator
//! (`coordinator.rs`, `handle.rs`) alone owns the store connection and the progress bars;
//! worker threads run the engines and send it a [`Msg`](crate::worker::Msg) for everything (STYLE 30).
//!
//! Each worker slot has its own store worker name. The coordinator claims a job for an idle
//! slot (atomically, so two processes never run the same job; a job whose heartbeat is older
//! than `--stale-after` is taken over), hands it to the slot's thread, heartbeats every held
//! job every [`TICK`], saves the checkpoints the workers send, and records results and
//! failures. When nothing is claimable it waits while jobs are running elsewhere (another
//! process, or a killed one whose jobs go stale), then exits.
//!
//! Ctrl-C or SIGTERM: every running job checkpoints at its next synchronisation point and is
//! released, then the program exits 0. A second Ctrl-C releases the jobs at once (they resume
//! from their previous checkpoint) and exits 130.
//!
//! Even with `--workers 1` the job runs on a thread of its own: the coordinator must keep
//! heartbeating whatever the worker is busy with (restoring a large scene, encoding its
//! checkpoint, a stretch of collisions).

use std::process::ExitCode;
use std::sync::mpsc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};
use granular_engine::RESULTS_VERSION;
use granular_store::{worker_id, StateCounts};

use super::coordinator::{Coordinator, End, Slot};
use crate::args::RunArgs;
use crate::db;
use crate::error::UsageError;
use crate::plan::plural;
use crate::progress::Progress;
use crate::signals;
use crate::worker;

/// Heartbeat and claim-poll interval.
pub const TICK: Duration = Duration::from_secs(1);
/// Smallest `--stale-after`: several heartbeats, so a live job is never taken over.
pub const MIN_STALE_AFTER: f64 = 5.0;
/// The longest the run's writes wait for another process's lock, whatever `--stale-after`.
pub const MAX_LOCK_WAIT_S: f64 = 3600.0;
/// Most `--workers`: a thread each; far more than any machine has cores, and far fewer than
/// the threads a process may start.
pub const MAX_WORKERS: usize = 1024;

/// The checked flags.
pub struct Settings {
    /// Worker threads.
    pub workers: usize,
    /// Wall time between checkpoints of a job.
    pub checkpoint_every: Duration,
    /// Heartbeat age after which another worker's job is taken over, seconds.
    pub stale_after: f64,
    /// Starts of a job before it is failed for good.
    pub max_attempts: u32,
    /// The sweep whose jobs are run (`None`: every job of the store).
    pub sweep: Option<String>,
}

impl Settings {
    fn from_args(a: &RunArgs) -> Result<Settings, UsageError> {
        let workers = match a.workers {
            Some(k) => usize::try_from(k)
                .ok()
                .filter(|k| (1..=MAX_WORKERS).contains(k))
                .ok_or_else(|| {
                    UsageError::flag("workers", format!("expected 1 to {MAX_WORKERS}, got {k}"))
                })?,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let every = a.checkpoint_every;
        if every.is_nan() || every < 0.0 {
            let msg = format!("expected a number of seconds ≥ 0 (or inf), got {every}");
            return Err(UsageError::flag("checkpoint-every", msg));
        }
        if !(a.stale_after.is_finite() && a.stale_after >= MIN_STALE_AFTER) {
            let msg = format!(
                "expected a finite number of seconds ≥ {MIN_STALE_AFTER} (heartbeats come every {} s), got {}",
                TICK.as_secs(),
                a.stale_after
            );
            return Err(UsageError::flag("stale-after", msg));
        }
        let max_attempts = u32::try_from(a.max_attempts)
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| {
                let msg = format!("expected 1 to {}, got {}", u32::MAX, a.max_attempts);
                UsageError::flag("max-attempts", msg)
            })?;
        Ok(Settings {
            workers,
            // Beyond what a `Duration` holds (~5.8e11 years): never.
            checkpoint_every: Duration::try_from_secs_f64(every).unwrap_or(Duration::MAX),
            stale_after: a.stale_after,
            max_attempts,
            sweep: a.sweep.clone(),
        })
    }
}

/// The flags of `sweep run` checked, as `run` checks them, before anything is written
/// (`sweep demo` plans into the store first).
pub fn check(args: &RunArgs) -> Result<(), UsageError> {
    Settings::from_args(args).map(|_| ())
}

/// `sweep run`.
pub fn run(args: &RunArgs) -> Result<ExitCode> {
    let settings = Settings::from_args(args)?;
    let mut store = db::open_existing_for_writing(&args.db.db)?;
    // The run's writes (heartbeats, checkpoints, results, claims) wait for another process's
    // lock as long as its jobs may go without a heartbeat (beyond it they look dead to other
    // runs anyway): by default longer than this program's longest transaction, a `sweep plan`
    // of 10^6 jobs (~30 s), so that planning into a running sweep's store does not stop it.
    // (At most an hour: SQLite's timeout is in milliseconds of an i32.)
    store.set_busy_timeout(Duration::from_secs_f64(
        settings.stale_after.min(MAX_LOCK_WAIT_S),
    ))?;
    let sweep_name = settings.sweep.clone();
    let sweep = sweep_name.as_deref();
    if let Err(e) = store.jobs(sweep) {
        return Err(db::sweep_error(&store, e));
    }
    if args.redo_older {
        let again = store.requeue_older_results(sweep, RESULTS_VERSION)?;
        if again.is_empty() {
            eprintln!(
                "note: every done job holds results of this program's estimators or newer ones \
                 (results version {RESULTS_VERSION} or above): none to run again"
            );
        } else {
            eprintln!(
                "note: {} of older estimators (or of no recorded version) put back to run again \
                 with results version {RESULTS_VERSION}",
                plural(again.len() as u64, "done job")
            );
        }
    }
    // A job can also fail for good at a claim: the takeover of a dead process's job that has
    // no attempt left. The run counts those from the store.
    let failed_before = counts_of(&store.status()?, sweep).failed;
    let (tx, rx) = mpsc::channel();
    signals::listen(tx.clone()).context("cannot install the Ctrl-C handler")?;
    let mut slots = Vec::with_capacity(settings.workers);
    for i in 0..settings.workers {
        let (orders, inbox) = mpsc::channel();
        let thread = worker::spawn(i, inbox, tx.clone()).context("cannot start a worker")?;
        slots.push(Slot {
            worker: worker_id(i),
            orders: Some(orders),
            thread: Some(thread),
            held: None,
        });
    }
    drop(tx);
    let progress = Progress::new(settings.workers);
    let mut c = Coordinator::new(store, settings, progress, slots, rx);
    let end = c.main_loop();
    c.progress.finish();
    let end = match end {
        Ok(end) => end,
        Err(error) => {
            // The store may refuse this too (a lock held by another program, a full disk):
            // then the jobs are taken over once their heartbeats are stale, as after a crash.
            match c.release_held() {
                Ok(n) if n > 0 => eprintln!(
                    "note: {} released; `sweep run` resumes from the last checkpoint",
                    plural(n, "job")
                ),
                _ => {}
            }
            return Err(error);
        }
    };
    match end {
        End::ForceQuit => Ok(ExitCode::from(130)),
        End::Interrupted => {
            c.join_workers();
            let t = &c.tally;
            let released = plural(t.released, "job");
            let failed = match c.store.status() {
                Ok(s) => t.failed_in_run(counts_of(&s, sweep).failed, failed_before),
                Err(_) => t.failed,
            };
            c.progress.line(&format!(
                "stopped: {} done, {failed} failed in this run; {released} checkpointed and \
                 released; `sweep run` resumes them",
                t.done
            ));
            Ok(ExitCode::SUCCESS)
        }
        End::Finished => {
            c.join_workers();
            let t = &c.tally;
            // With --sweep, the states of that sweep's jobs.
            let shown = counts_of(&c.store.status()?, sweep);
            let whose = sweep.map_or("store".to_string(), |name| format!("sweep {name}"));
            c.progress.line(&format!(
                "finished: {} done, {} failed, {} retried in this run; {whose}: {} pending, \
                 {} running, {} done, {} failed",
                t.done, t.failed, t.retried, shown.pending, shown.running, shown.done, shown.failed
            ));
            let failed = t.failed_in_run(shown.failed, failed_before);
            if failed > 0 {
                eprintln!(
                    "error: {} failed after {}; see `sweep status` (`sweep run --max-attempts \
                     {}` retries them)",
                    plural(failed, "job"),
                    plural(u64::from(c.settings.max_attempts), "attempt"),
                    c.settings
                        .max_attempts
                        .max(t.failed_attempts)
                        .saturating_add(1)
                );
                return Ok(ExitCode::FAILURE);
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The jobs per state of the sweep run (`None`: of the store).
fn counts_of(status: &granular_store::Status, sweep: Option<&str>) -> StateCounts {
    match sweep {
        Some(name) => status
            .sweeps
            .iter()
            .find(|s| s.name == name)
            .map_or_else(StateCounts::default, |s| s.counts),
        None => status.counts,
    }
}

/// Now, in unix seconds: the clock of claims and heartbeats.
pub fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}
