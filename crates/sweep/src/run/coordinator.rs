//! The coordinator of `sweep run`: its state, its loop, claims and heartbeats (the handling
//! of the workers' messages is in `handle.rs`).

use std::collections::HashMap;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use granular_engine::FORMAT_VERSION;
use granular_store::{CheckpointStatus, Claim, ClaimOrigin, JobId, JobState, Store};

use super::command::{unix_now, Settings, TICK};
use crate::cost::fmt_duration;
use crate::plan::plural;
use crate::progress::Progress;
use crate::scene::{label, parse_stored};
use crate::worker::{Control, Msg, Order};

/// How often the overall bar is recomputed from the store.
const OVERALL_EVERY: Duration = Duration::from_secs(5);

/// A job held by a slot.
pub(super) struct Held {
    pub(super) job: JobId,
    /// `job 3 e=0.9 β0=0 …`, the start of every line about it.
    pub(super) label: String,
    pub(super) control: Arc<Control>,
    /// Attempts including this one.
    pub(super) attempts: u32,
    /// Spheres.
    pub(super) n: usize,
    /// Collisions per particle of the whole run.
    pub(super) total: f64,
    /// Collisions per particle done, as last reported.
    pub(super) cpp: f64,
    /// Wall seconds spent, over all resumptions, as last reported.
    pub(super) wall_s: f64,
    /// Another worker took the job over: ignore what this one still sends about it.
    pub(super) lost: bool,
}

/// A worker thread and what it holds.
pub(super) struct Slot {
    /// Its name in the store (`granular_store::worker_id`).
    pub(super) worker: String,
    /// Where its jobs go; dropped to let the thread end.
    pub(super) orders: Option<Sender<Order>>,
    pub(super) thread: Option<JoinHandle<()>>,
    /// Its job, if it has one.
    pub(super) held: Option<Held>,
}

/// What happened in this run.
#[derive(Default)]
pub(super) struct Tally {
    pub(super) done: u64,
    pub(super) failed: u64,
    /// The most attempts of a job that failed in this run.
    pub(super) failed_attempts: u32,
    pub(super) retried: u64,
    pub(super) released: u64,
}

impl Tally {
    /// A job failed for good in this run after `attempts`.
    pub(super) fn count_failure(&mut self, attempts: u32) {
        self.failed += 1;
        self.failed_attempts = self.failed_attempts.max(attempts);
    }

    /// The jobs failed for good in this run, from its own count and the store's (`failed`
    /// now, `before` at the start): a job can also fail at a claim, silently.
    pub(super) fn failed_in_run(&self, failed: u64, before: u64) -> u64 {
        self.failed.max(failed.saturating_sub(before))
    }
}

/// Why the main loop ended.
pub(super) enum End {
    /// Nothing left to claim here or to wait for elsewhere.
    Finished,
    /// Ctrl-C: every job was checkpointed and released.
    Interrupted,
    /// A second Ctrl-C.
    ForceQuit,
}

/// The state of `sweep run`.
pub(super) struct Coordinator {
    pub(super) store: Store,
    pub(super) settings: Settings,
    pub(super) progress: Progress,
    pub(super) slots: Vec<Slot>,
    pub(super) rx: Receiver<Msg>,
    /// Ctrl-C was pressed: claim nothing more.
    pub(super) stopping: bool,
    pub(super) interrupts: u32,
    /// The last claim found a job (or nothing was tried since the last tick).
    pub(super) claimable: bool,
    /// The "waiting for jobs running elsewhere" line was shown.
    pub(super) waiting_shown: bool,
    pub(super) tally: Tally,
    pub(super) next_tick: Instant,
    pub(super) next_overall: Instant,
    /// Jobs' (N, collisions per particle), parsed once, for the overall bar.
    pub(super) sizes: HashMap<JobId, (usize, f64)>,
    /// Overall bar: jobs done, jobs to do, collisions done by jobs this run does not hold,
    /// collisions in all.
    pub(super) overall: (u64, u64, f64, f64),
}

impl Coordinator {
    /// A coordinator of these worker slots, whose threads send to `rx`.
    pub(super) fn new(
        store: Store,
        settings: Settings,
        progress: Progress,
        slots: Vec<Slot>,
        rx: Receiver<Msg>,
    ) -> Coordinator {
        Coordinator {
            store,
            settings,
            progress,
            slots,
            rx,
            stopping: false,
            interrupts: 0,
            claimable: true,
            waiting_shown: false,
            tally: Tally::default(),
            next_tick: Instant::now() + TICK,
            next_overall: Instant::now(),
            sizes: HashMap::new(),
            overall: (0, 0, 0.0, 0.0),
        }
    }

    pub(super) fn main_loop(&mut self) -> Result<End> {
        self.refresh_overall()?;
        loop {
            if !self.stopping {
                self.fill_idle_slots()?;
            }
            if self.slots.iter().all(|s| s.held.is_none()) {
                if self.stopping {
                    return Ok(End::Interrupted);
                }
                if !self.claimable {
                    let elsewhere = self.running_elsewhere()?;
                    if elsewhere == 0 {
                        return Ok(End::Finished);
                    }
                    if !self.waiting_shown {
                        self.waiting_shown = true;
                        self.progress.line(&format!(
                            "waiting for {} running elsewhere (another process, or a stopped \
                             one: taken over once silent for {} s)",
                            plural(elsewhere as u64, "job"),
                            self.settings.stale_after
                        ));
                    }
                }
            }
            let timeout = self.next_tick.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(timeout) {
                Ok(Msg::Interrupt) => {
                    if let Some(end) = self.interrupt()? {
                        return Ok(end);
                    }
                }
                Ok(msg) => self.handle(msg)?,
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => bail!("every worker thread has stopped"),
            }
            if Instant::now() >= self.next_tick {
                self.tick()?;
            }
        }
    }

    /// Heartbeats, and lets idle slots look for work again.
    pub(super) fn tick(&mut self) -> Result<()> {
        let now = unix_now();
        for i in 0..self.slots.len() {
            let Some(h) = &self.slots[i].held else {
                continue;
            };
            if h.lost {
                continue;
            }
            let alive = self
                .store
                .heartbeat(h.job, &self.slots[i].worker, now, h.cpp, h.wall_s)?;
            if !alive {
                self.lose(i);
            }
        }
        self.claimable = true;
        if Instant::now() >= self.next_overall {
            self.refresh_overall()?;
        }
        self.next_tick = Instant::now() + TICK;
        Ok(())
    }

    pub(super) fn fill_idle_slots(&mut self) -> Result<()> {
        if self.claimable && self.slots.iter().any(|s| s.held.is_none()) {
            // The jobs of dead processes that have no attempt left fail here (a claim would
            // fail them silently): say so, and how to resume them.
            let s = &self.settings;
            let abandoned = self
                .store
                .fail_abandoned(unix_now(), s.stale_after, s.max_attempts)?;
            for (job, error, attempts) in abandoned {
                // A job of another sweep than the one run is said, not counted as this run's.
                if self.runs(job)? {
                    self.tally.count_failure(attempts);
                }
                self.progress.warn(&format!(
                    "job {job}: failed: {error}; its checkpoint is kept \
                     (`sweep run --max-attempts {}` resumes it)",
                    attempts + 1
                ));
            }
        }
        for i in 0..self.slots.len() {
            if !self.claimable {
                break;
            }
            if self.slots[i].held.is_some() {
                continue;
            }
            let s = &self.settings;
            let claim = self.store.claim_job_of(
                s.sweep.as_deref(),
                &self.slots[i].worker,
                unix_now(),
                s.stale_after,
                s.max_attempts,
            )?;
            match claim {
                Some(claim) => self.start(i, claim)?,
                None => self.claimable = false,
            }
        }
        Ok(())
    }

    /// Hands a claimed job to slot `i`.
    pub(super) fn start(&mut self, i: usize, claim: Claim) -> Result<()> {
        let worker = self.slots[i].worker.clone();
        let job = claim.job;
        let scene = match parse_stored(&claim.scene) {
            Ok(scene) => scene,
            Err(error) => {
                let text = format!("job {job}");
                return self.record_failure(&text, job, &worker, claim.attempts, &error);
            }
        };
        let text = format!("job {job} {}", label(&scene));
        match &claim.origin {
            ClaimOrigin::Stale {
                previous_worker,
                last_heartbeat,
            } => {
                let silent = unix_now() - last_heartbeat;
                // A heartbeat far ahead of this clock (another machine's, or a clock set back)
                // is taken as stale (`docs/store.md`), and is no silence.
                let heard = if silent < 0.0 {
                    format!("its heartbeat {} in the future", fmt_duration(-silent))
                } else {
                    format!("silent for {}", fmt_duration(silent))
                };
                self.progress.line(&format!(
                    "{text}: taken over from {previous_worker}, {heard}"
                ))
            }
            ClaimOrigin::Failed { last_error } => self.progress.line(&format!(
                "{text}: failed before, retried (attempt {} of {}); last error: {last_error}",
                claim.attempts, self.settings.max_attempts
            )),
            ClaimOrigin::Pending | ClaimOrigin::Released => {}
        }
        // The checkpoint's progress is the job's from the claim on: a heartbeat before the
        // worker has restored it reports that, not 0.
        let (resume, wall_base, cpp_base) = match claim.checkpoint {
            CheckpointStatus::Valid(c) if c.format_version == FORMAT_VERSION => {
                (Some(c.blob), c.wall_s, c.collisions_per_particle)
            }
            CheckpointStatus::Valid(c) => {
                self.progress.warn(&format!(
                    "{text}: its checkpoint is in engine format {}, this program reads {}; \
                     restarting from scratch (losing {:.0} collisions per particle)",
                    c.format_version, FORMAT_VERSION, c.collisions_per_particle
                ));
                self.store.discard_checkpoint(job, &worker)?;
                (None, 0.0, 0.0)
            }
            CheckpointStatus::Corrupt {
                stored,
                computed,
                len,
                collisions_per_particle,
            } => {
                self.progress.warn(&format!(
                    "{text}: its checkpoint is corrupt (checksum {computed:016x} of {len} bytes, \
                     {stored:016x} stored); restarting from scratch (losing \
                     {collisions_per_particle:.0} collisions per particle)"
                ));
                (None, 0.0, 0.0)
            }
            CheckpointStatus::Absent => (None, 0.0, 0.0),
        };
        let control = Arc::new(Control::default());
        let held = Held {
            job,
            label: text,
            control: Arc::clone(&control),
            attempts: claim.attempts,
            n: scene.n,
            total: scene.collisions,
            cpp: cpp_base,
            wall_s: wall_base,
            lost: false,
        };
        let order = Order {
            job,
            scene,
            resume,
            wall_base,
            checkpoint_every: self.settings.checkpoint_every,
            control,
        };
        let sent = match &self.slots[i].orders {
            Some(tx) => tx.send(order).is_ok(),
            None => false,
        };
        if !sent {
            bail!("worker {i} has stopped");
        }
        self.slots[i].held = Some(held);
        if cpp_base > 0.0 {
            // The overall bar counted the job's stored progress until now, and counts it as
            // the held job's from here: not counted again, it would count twice.
            self.refresh_overall()?;
        }
        Ok(())
    }
}

impl Coordinator {
    /// Whether `job` is one this run runs (of its `--sweep`, or any).
    pub(super) fn runs(&self, job: JobId) -> Result<bool> {
        Ok(match self.settings.sweep.as_deref() {
            None => true,
            Some(name) => self.store.jobs(Some(name))?.iter().any(|j| j.id == job),
        })
    }

    /// Jobs (of the sweep run) running under workers that are not ours.
    pub(super) fn running_elsewhere(&self) -> Result<usize> {
        let ours: Vec<&str> = self.slots.iter().map(|s| s.worker.as_str()).collect();
        Ok(self
            .store
            .jobs(self.settings.sweep.as_deref())?
            .iter()
            .filter(|j| j.state == JobState::Running)
            .filter(|j| j.worker.as_deref().is_none_or(|w| !ours.contains(&w)))
            .count())
    }

    /// Recomputes the overall bar from the store.
    pub(super) fn refresh_overall(&mut self) -> Result<()> {
        self.next_overall = Instant::now() + OVERALL_EVERY;
        if !self.progress.has_bars() {
            return Ok(());
        }
        let held: Vec<JobId> = self
            .slots
            .iter()
            .filter_map(|s| Some(s.held.as_ref()?.job))
            .collect();
        let (mut done, mut total, mut work_done, mut work_total) = (0, 0, 0.0, 0.0);
        for row in self.store.jobs(self.settings.sweep.as_deref())? {
            if row.state == JobState::Failed {
                continue;
            }
            let size = match self.sizes.get(&row.id) {
                Some(size) => *size,
                None => match parse_stored(&row.scene) {
                    Ok(s) => *self.sizes.entry(row.id).or_insert((s.n, s.collisions)),
                    Err(_) => continue,
                },
            };
            let half_n = size.0 as f64 / 2.0;
            total += 1;
            work_total += size.1 * half_n;
            if row.state == JobState::Done {
                done += 1;
                work_done += size.1 * half_n;
            } else if !held.contains(&row.id) {
                work_done += row.progress * half_n;
            }
        }
        self.overall = (done, total, work_done, work_total);
        self.show_overall();
        Ok(())
    }

    /// Shows the overall bar, with the live progress of the held jobs.
    pub(super) fn show_overall(&self) {
        let (done, total, base, work_total) = self.overall;
        let live: f64 = self
            .slots
            .iter()
            .filter_map(|s| s.held.as_ref())
            .map(|h| h.cpp * h.n as f64 / 2.0)
            .sum();
        self.progress.overall(done, total, base + live, work_total);
    }

    /// Lets the (idle) worker threads end.
    pub(super) fn join_workers(&mut self) {
        for s in &mut self.slots {
            s.orders = None;
        }
        for s in &mut self.slots {
            if let Some(t) = s.thread.take() {
                let _ = t.join();
            }
        }
    }
}
