//! `sweep status`: jobs per state per sweep, the running and failed jobs, throughput and ETA.
//!
//! Throughput is collisions per wall second of one worker, measured on the done jobs of each
//! density and size (or, before any is done, on the running ones). The ETA takes each job
//! left at its own pace so far (a running job, or one stopped with a checkpoint), else at that
//! of the done jobs of its density and nearest size, else at the pace of all jobs measured,
//! and lays them on the workers running now (or this machine's cores) in the order they run.
//! A job with targets may end before its collisions: the ETA is then a bound.

use std::process::ExitCode;
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::Result;
use granular_store::{CheckpointStatus, JobId, JobRow, JobState, StateCounts};

use crate::args::{StatusArgs, DEFAULT_STALE_AFTER};
use crate::cost::{self, fmt_count, fmt_duration};
use crate::db;
use crate::outcome;
use crate::plan::plural;
use crate::scene::{label, parse_stored};
use crate::table::Table;

/// Failed jobs listed by name; the rest are counted.
const FAILED_SHOWN: usize = 10;

/// Seconds without a heartbeat after which a running job is said to be silent (its process
/// heartbeats every second).
const SILENT_AFTER: f64 = 15.0;

/// `sweep status`.
pub fn run(args: &StatusArgs) -> Result<ExitCode> {
    let store = db::open_existing(&args.db.db)?;
    let status = store.status()?;
    let mut jobs = store.jobs(None)?;
    let now = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    // A running job without a heartbeat for longer than `sweep run` waits before taking it
    // over belongs to a process that is gone: what is left of it is what its checkpoint holds
    // (none: it starts again), not the progress its worker last reported. As for `sweep run`
    // (`Store::claim_job`), a heartbeat as far in the future counts as gone too.
    let mut gone = Vec::new();
    for row in jobs.iter_mut().filter(|j| j.state == JobState::Running) {
        if (now - row.heartbeat.unwrap_or(now)).abs() > DEFAULT_STALE_AFTER {
            let (kept, wall) = match store.checkpoint(row.id)? {
                CheckpointStatus::Valid(c) => (c.collisions_per_particle, c.wall_s),
                _ => (0.0, 0.0),
            };
            gone.push((row.id, row.progress));
            (row.progress, row.wall_s) = (kept, wall);
        }
    }
    let mut out = String::new();
    if status.sweeps.is_empty() {
        out.push_str("no sweeps planned yet\n");
    } else {
        let right = vec![false, true, true, true, true, true];
        let header = ["sweep", "jobs", "pending", "running", "done", "failed"];
        let mut t = Table::new(header.iter().map(|h| h.to_string()).collect(), right);
        let row = |name: &str, c: &StateCounts| {
            let n = [c.total(), c.pending, c.running, c.done, c.failed];
            std::iter::once(name.to_string())
                .chain(n.iter().map(u64::to_string))
                .collect()
        };
        for s in &status.sweeps {
            t.push(row(&s.name, &s.counts));
        }
        if status.sweeps.len() > 1 {
            t.push(row("(all)", &status.counts));
        }
        out.push_str(&t.render());
    }
    for row in jobs.iter().filter(|j| j.state == JobState::Running) {
        let total = parse_stored(&row.scene).map_or("?".into(), |s| format!("{:.0}", s.collisions));
        let silent = now - row.heartbeat.unwrap_or(now);
        // A heartbeat ahead of this clock was written by a machine whose clock is ahead.
        let heard = if silent < 0.0 {
            format!("{} in the future", fmt_duration(-silent))
        } else {
            format!("{} ago", fmt_duration(silent))
        };
        let worker = row.worker.as_deref().unwrap_or("?");
        match gone.iter().find(|(id, _)| *id == row.id) {
            // Heartbeats come every second; a silence of several is a process stopped or
            // stalled (a store lock held by another program waits up to 10 s).
            None if silent > SILENT_AFTER => out.push_str(&format!(
                "running: {}: {:.0}/{total} collisions per particle, worker {worker}, silent for \
                 {} (stopped? `sweep run` takes a job over once silent for {:.0} s by \
                 default)\n",
                job_name(row),
                row.progress,
                fmt_duration(silent),
                DEFAULT_STALE_AFTER,
            )),
            None => out.push_str(&format!(
                "running: {}: {:.0}/{total} collisions per particle, worker {worker}, heartbeat {heard}\n",
                job_name(row),
                row.progress,
            )),
            Some(&(_, reported)) => out.push_str(&format!(
                "running: {}: worker {worker} gone (last heartbeat {heard}, at {reported:.0}/{total}); \
                 `sweep run` takes it over {}\n",
                job_name(row),
                if row.progress > 0.0 {
                    format!("from its checkpoint at {:.0}", row.progress)
                } else {
                    "from the start (no checkpoint)".to_string()
                },
            )),
        }
    }
    let failed: Vec<&JobRow> = jobs
        .iter()
        .filter(|j| j.state == JobState::Failed)
        .collect();
    for row in failed.iter().take(FAILED_SHOWN) {
        out.push_str(&format!(
            "failed: {} after {}: {}\n",
            job_name(row),
            plural(u64::from(row.attempts), "attempt"),
            row.last_error.as_deref().unwrap_or("no error recorded")
        ));
    }
    if failed.len() > FAILED_SHOWN {
        out.push_str(&format!(
            "failed: {} more (sweep export lists them all)\n",
            failed.len() - FAILED_SHOWN
        ));
    }
    if let Some(most) = failed.iter().map(|row| row.attempts).max() {
        // A failed job keeps its checkpoint; a run allowing more attempts takes it up.
        out.push_str(&format!(
            "failed jobs are retried from their checkpoints by a run that allows more attempts \
             than they have had (`sweep run --max-attempts {}` retries all)\n",
            most + 1
        ));
    }
    if let Some(note) = outcome::version_note(&jobs) {
        out.push_str(&format!("results: {note}\n"));
    }
    out.push_str(&throughput(&jobs, &gone));
    use std::io::Write;
    std::io::stdout().write_all(out.as_bytes())?;
    Ok(ExitCode::SUCCESS)
}

/// `job 3 e=0.9 β0=0 μ=inf φ=0.01 N=500 seed=1`.
fn job_name(row: &JobRow) -> String {
    match parse_stored(&row.scene) {
        Ok(scene) => format!("job {} {}", row.id, label(&scene)),
        Err(_) => format!("job {}", row.id),
    }
}

/// A job left, for the ETA.
struct Left {
    /// Running under a live process (it holds a worker).
    running: bool,
    /// Collisions it has left.
    collisions: f64,
    /// Its speed: its own pace so far, else that of the done jobs of its density, else that
    /// of the jobs of its density that have run part of the way.
    speed: Option<f64>,
    /// It has targets, and may end before its collisions.
    targeted: bool,
    /// Its scene, for a calibration run when no job has run yet.
    scene: granular_engine::Scene,
}

/// The throughput and ETA lines; `gone`: the running jobs whose process is gone (they count
/// as left, not as running).
fn throughput(jobs: &[JobRow], gone: &[(JobId, f64)]) -> String {
    let measured = cost::Measured::from_done(jobs);
    // Every job's work so far (a failed job's too: it ran on this machine): the pace of a
    // density none of whose jobs is done yet, and the overall one.
    let partly = cost::Measured::from_run(jobs);
    let is_gone = |row: &JobRow| gone.iter().any(|(id, _)| *id == row.id);
    // The jobs left, the running ones first (they hold the workers).
    let mut left: Vec<Left> = Vec::new();
    for row in jobs {
        let Ok(scene) = parse_stored(&row.scene) else {
            continue;
        };
        if matches!(row.state, JobState::Pending | JobState::Running) {
            left.push(Left {
                running: row.state == JobState::Running && !is_gone(row),
                collisions: cost::collisions_left(row, &scene),
                speed: cost::own_speed(row, &scene)
                    .or_else(|| measured.speed(&scene))
                    .or_else(|| partly.speed(&scene)),
                targeted: !scene.targets.is_empty(),
                scene,
            });
        }
    }
    // (A stable sort: within each group, the order of the jobs.)
    left.sort_by_key(|j| !j.running);
    let overall = partly.overall();
    // Before any job has run, a short calibration run per density, as `sweep plan` measures.
    let mut calibrated = Vec::new();
    if overall.is_none() {
        for k in 0..left.len() {
            let all = left.iter().map(|j| &j.scene);
            let speed = cost::calibrated_speed(&mut calibrated, &left[k].scene, all);
            left[k].speed = speed;
        }
    }
    let running = left.iter().filter(|j| j.running).count();
    let mut out = String::new();
    if let Some(rate) = overall {
        let source = if measured.jobs() > 0 {
            plural(measured.jobs() as u64, "done job")
        } else {
            "the jobs run so far".to_string()
        };
        out.push_str(&format!(
            "throughput: {} collisions/s per job (measured on {source})\n",
            fmt_count(rate)
        ));
    }
    if left.is_empty() {
        out.push_str("nothing left to run\n");
        return out;
    }
    let collisions: f64 = left.iter().map(|j| j.collisions).sum();
    let left_text = format!(
        "left: {}, {} collisions",
        plural(left.len() as u64, "job"),
        fmt_count(collisions)
    );
    let fallback = overall.or_else(|| calibrated.first().map(|(_, s)| s.collisions_per_s));
    let Some(fallback) = fallback else {
        out.push_str(&format!(
            "{left_text} (no speed measured yet: run `sweep run`)\n"
        ));
        return out;
    };
    let measured_on = cost::calibration_text(&calibrated)
        .map(|source| {
            format!(
                " at {} collisions/s measured on {source}",
                cost::rates_text(calibrated.iter().map(|(_, s)| s.collisions_per_s))
            )
        })
        .unwrap_or_default();
    let times: Vec<f64> = left
        .iter()
        .map(|j| j.collisions / j.speed.unwrap_or(fallback))
        .collect();
    let guessed = left.iter().filter(|j| j.speed.is_none()).count();
    let targeted = left.iter().filter(|j| j.targeted).count();
    let about = if targeted > 0 { "at most" } else { "about" };
    if running > 0 {
        // While jobs run, on as many workers.
        let (_, wall) = cost::wall_time(&times, running);
        out.push_str(&format!(
            "{left_text}, {about} {} with {} at a time{measured_on}\n",
            fmt_duration(wall),
            plural(running as u64, "job")
        ));
    } else {
        // Nothing running: as `plan` says it, on every core of this machine.
        let (cores, wall) = cost::wall_time(&times, cost::cores());
        out.push_str(&format!(
            "{left_text}, {about} {} of CPU time ({} on {} with `sweep run --workers \
             {cores}`){measured_on}\n",
            fmt_duration(times.iter().sum()),
            fmt_duration(wall),
            plural(cores as u64, "core")
        ));
    }
    if !calibrated.is_empty() {
        let largest = left.iter().map(|j| j.scene.n).max().unwrap_or(0);
        if let Some(note) = cost::size_note(largest) {
            out.push_str(&note);
            out.push('\n');
        }
    }
    if guessed > 0 {
        out.push_str(&format!(
            "note: {} of a density no job has run yet {} counted at the pace of \
             the others (`sweep plan` of {} grid measures {})\n",
            plural(guessed as u64, "job"),
            if guessed == 1 { "is" } else { "are" },
            if guessed == 1 { "its" } else { "their" },
            if guessed == 1 { "it" } else { "them" },
        ));
    }
    if targeted > 0 {
        out.push_str(&format!(
            "note: {} of them {} targets and may end well before their collisions\n",
            targeted,
            if targeted == 1 { "has" } else { "have" }
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(id: i64, phi: f64, progress: f64, wall_s: f64) -> JobRow {
        let scene = format!(
            r#"{{"n": 1000, "phi": {phi}, "e": 0.9, "beta0": 0, "mu": 0.1,
                "collisions": 3000, "discard": 500, "seed": 1}}"#
        );
        JobRow {
            id: JobId(id),
            hash: String::new(),
            scene,
            state: JobState::Pending,
            attempts: u32::from(progress > 0.0),
            last_error: None,
            worker: None,
            heartbeat: None,
            progress,
            wall_s,
            created_at: 0.0,
            started_at: None,
            finished_at: None,
            results_version: None,
        }
    }

    /// A job of a density whose jobs have only run part of the way (stopped with a
    /// checkpoint, none done) is taken at their pace, and only a density no job has run
    /// is noted as guessed.
    #[test]
    fn jobs_of_a_partly_run_density_take_its_pace() {
        // 700 collisions per particle of 1000 spheres in 3.5 s: 10^5 collisions/s.
        let jobs = [
            row(1, 0.01, 700.0, 3.5),
            row(2, 0.01, 0.0, 0.0),
            row(3, 0.1, 0.0, 0.0),
        ];
        let out = throughput(&jobs, &[]);
        assert!(
            out.contains("note: 1 job of a density no job has run yet is counted"),
            "{out}"
        );
        // Job 1: 2300 × 500 collisions left, job 2: 3000 × 500, job 3 at the same pace:
        // 4.15 × 10^6 collisions, 41.5 s of CPU.
        assert!(out.contains("about 42 s of CPU time"), "{out}");
    }
}
