//! How the coordinator of `sweep run` handles what the workers and the signals tell it.

use anyhow::Result;
use granular_engine::{FORMAT_VERSION, RESULTS_VERSION};
use granular_store::{JobId, JobResult, JobState, NewCheckpoint};

use super::coordinator::{Coordinator, End, Held};
use crate::cost::fmt_duration;
use crate::plan::plural;
use crate::worker::Msg;

impl Coordinator {
    /// The slot's held job, if the message is about it.
    pub(super) fn held(&mut self, slot: usize, job: JobId) -> Option<&mut Held> {
        self.slots
            .get_mut(slot)?
            .held
            .as_mut()
            .filter(|h| h.job == job)
    }

    /// Acts on one message of a worker: progress, checkpoints, results, failures.
    pub(super) fn handle(&mut self, msg: Msg) -> Result<()> {
        match msg {
            // Signals are handled by the main loop, which may end on them.
            Msg::Interrupt => {}
            Msg::Started {
                slot,
                job,
                cpp,
                resumed,
            } => {
                let Some(h) = self.held(slot, job) else {
                    return Ok(());
                };
                h.cpp = cpp;
                let line = if resumed {
                    format!(
                        "{}: resumed at {cpp:.0}/{:.0} collisions per particle (attempt {})",
                        h.label, h.total, h.attempts
                    )
                } else {
                    format!("{}: started (attempt {})", h.label, h.attempts)
                };
                let (text, total) = (h.label.clone(), h.total);
                self.progress.start_job(slot, &text, cpp, total);
                self.progress.line(&line);
            }
            Msg::BadCheckpoint { slot, job, reason } => {
                let Some(h) = self.held(slot, job) else {
                    return Ok(());
                };
                (h.cpp, h.wall_s) = (0.0, 0.0);
                let text = format!(
                    "{}: its checkpoint cannot be used ({reason}); restarting from scratch",
                    h.label
                );
                self.progress.warn(&text);
                self.store
                    .discard_checkpoint(job, &self.slots[slot].worker)?;
            }
            Msg::Progress {
                slot,
                job,
                cpp,
                wall_s,
            } => {
                let Some(h) = self.held(slot, job) else {
                    return Ok(());
                };
                h.cpp = cpp;
                h.wall_s = wall_s;
                self.progress.job_progress(slot, cpp);
                self.show_overall();
            }
            Msg::Checkpoint {
                slot,
                job,
                save,
                suspend,
            } => {
                let Some(h) = self.held(slot, job) else {
                    return Ok(());
                };
                let (lost, text, total) = (h.lost, h.label.clone(), h.total);
                let worker = self.slots[slot].worker.clone();
                let checkpoint = NewCheckpoint {
                    blob: &save.blob,
                    format_version: FORMAT_VERSION,
                    collisions_per_particle: save.cpp,
                    wall_s: save.wall_s,
                };
                let saved = !lost
                    && self.store.save_checkpoint(
                        job,
                        &worker,
                        &checkpoint,
                        &save.series,
                        &save.scalars,
                    )?;
                let at = format!("{:.0}/{total:.0} collisions per particle", save.cpp);
                if !saved {
                    self.lose(slot);
                } else if suspend {
                    if self.store.release_job(job, &worker)? {
                        self.tally.released += 1;
                        self.progress
                            .line(&format!("{text}: checkpointed at {at} and released"));
                    }
                } else {
                    self.progress.detail(&format!("{text}: checkpoint at {at}"));
                }
                if suspend {
                    self.free(slot)?;
                }
            }
            Msg::Finished { slot, job, outcome } => {
                let Some(h) = self.held(slot, job) else {
                    return Ok(());
                };
                let (lost, text) = (h.lost, h.label.clone());
                let result = JobResult {
                    scalars: &outcome.scalars,
                    series: &outcome.series,
                    curves: &outcome.curves,
                    collisions_per_particle: outcome.cpp,
                    wall_s: outcome.wall_s,
                    results_version: RESULTS_VERSION,
                };
                let worker = self.slots[slot].worker.clone();
                if !lost && self.store.finish_job(job, &worker, &result)? {
                    self.tally.done += 1;
                    self.progress.line(&format!(
                        "{text}: done, {:.0} collisions per particle in {}",
                        outcome.cpp,
                        fmt_duration(outcome.wall_s)
                    ));
                } else {
                    self.lose(slot);
                }
                self.free(slot)?;
            }
            Msg::Failed { slot, job, error } => {
                let Some(h) = self.held(slot, job) else {
                    return Ok(());
                };
                let (lost, text, attempts) = (h.lost, h.label.clone(), h.attempts);
                if !lost {
                    let worker = self.slots[slot].worker.clone();
                    self.record_failure(&text, job, &worker, attempts, &error)?;
                }
                self.free(slot)?;
            }
            Msg::Abandoned { slot, job } => {
                if self.held(slot, job).is_some() {
                    self.free(slot)?;
                }
            }
        }
        Ok(())
    }

    /// Records a failed attempt; the job is retried until it runs out of attempts.
    pub(super) fn record_failure(
        &mut self,
        text: &str,
        job: JobId,
        worker: &str,
        attempts: u32,
        error: &str,
    ) -> Result<()> {
        let max = self.settings.max_attempts;
        match self.store.fail_job(job, worker, error, max)? {
            Some(JobState::Failed) => {
                self.tally.count_failure(attempts);
                self.progress.warn(&format!(
                    "{text}: failed for good after {}: {error}",
                    plural(u64::from(attempts), "attempt")
                ));
            }
            Some(_) => {
                self.tally.retried += 1;
                self.progress.warn(&format!(
                    "{text}: failed (attempt {attempts} of {max}), will be retried: {error}"
                ));
            }
            None => self.progress.warn(&format!(
                "{text}: failed, but another worker had taken it over: {error}"
            )),
        }
        Ok(())
    }

    /// Another worker holds the job of slot `i` now: stop working on it.
    pub(super) fn lose(&mut self, i: usize) {
        if let Some(h) = &mut self.slots[i].held {
            if !h.lost {
                h.lost = true;
                h.control.abandon();
                let text = format!(
                    "{}: taken over by another worker (this one's heartbeat went stale); \
                     dropping it",
                    h.label
                );
                self.progress.warn(&text);
            }
        }
    }

    /// Slot `i` is idle again.
    pub(super) fn free(&mut self, i: usize) -> Result<()> {
        self.slots[i].held = None;
        self.progress.end_job(i);
        self.claimable = true;
        self.refresh_overall()
    }

    /// Ctrl-C: the first suspends every job; the second quits at once.
    pub(super) fn interrupt(&mut self) -> Result<Option<End>> {
        self.interrupts += 1;
        let held = || self.slots.iter().filter_map(|s| s.held.as_ref());
        if self.interrupts == 1 {
            self.stopping = true;
            let n = held().count() as u64;
            held().for_each(|h| h.control.suspend());
            self.progress.line(&if n == 0 {
                "interrupted: no job is running here; stopping".to_string()
            } else {
                format!(
                    "interrupted: checkpointing {} at the next synchronisation point; \
                     Ctrl-C again quits at once",
                    plural(n, "running job")
                )
            });
            return Ok(None);
        }
        let released = self.release_held()?;
        self.progress.line(&format!(
            "quit at once: {} released; `sweep run` resumes {} from the last checkpoint",
            plural(released, "job"),
            if released == 1 { "it" } else { "them" }
        ));
        Ok(Some(End::ForceQuit))
    }

    /// Stops every job this run holds and puts it back in the store, to resume from its last
    /// checkpoint without a new attempt; returns how many were put back. On a quit at once,
    /// and on an error of the store: jobs left `running` by a process that has gone would
    /// look alive until their heartbeats went stale, and then cost an attempt.
    pub(super) fn release_held(&mut self) -> Result<u64> {
        let mut released = 0;
        for s in &self.slots {
            if let Some(h) = &s.held {
                h.control.abandon();
                if !h.lost && self.store.release_job(h.job, &s.worker)? {
                    released += 1;
                }
            }
        }
        Ok(released)
    }
}
