//! What `sweep run` shows: indicatif bars (one per worker, one overall) when both stdout and
//! stderr are terminals, plain log lines otherwise; and the one bar of `sweep bench`
//! ([`Steps`]). The only module that knows indicatif.
//!
//! Lines come in three kinds: [`Progress::line`] (shown in both modes: a job starts, ends,
//! fails), [`Progress::detail`] (plain mode only: checkpoints, which the bars show anyway)
//! and [`Progress::warn`] (stderr in plain mode, prefixed `warning: `).

use std::fmt::Write as _;
use std::io::IsTerminal;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};

/// A worker's bar, on two lines so that the scene shows whole at 80 columns: slot, job and
/// scene; then the bar, collisions per particle done/total, rate, ETA.
const WORKER_TEMPLATE: &str = "{prefix:>4.bold} {wide_msg}\n     [{wide_bar:.cyan/blue}] {pos:>6}/{len:<6} cpp {rate:>10} eta {eta:>4}";
/// An idle worker's bar.
const IDLE_TEMPLATE: &str = "{prefix:>4.bold} {wide_msg:.dim}";
/// The overall bar: jobs done, bar over all collisions, rate, ETA.
const OVERALL_TEMPLATE: &str =
    "{prefix:>4.bold} {wide_msg} [{bar:24.green/white}] {percent:>3}% {rate:>14} eta {eta:>4}";
const BAR_CHARS: &str = "=> ";
/// The bar of [`Steps`]: what is running, bar over the steps, steps done/total, ETA.
const STEPS_TEMPLATE: &str = "{wide_msg} [{bar:24.cyan/blue}] {pos:>3}/{len:<3} eta {eta:>4}";

/// The bars, or nothing but lines.
pub struct Progress {
    multi: Option<MultiProgress>,
    workers: Vec<ProgressBar>,
    overall: ProgressBar,
}

impl Progress {
    /// Bars for `workers` workers if stdout and stderr are terminals, else plain lines.
    pub fn new(workers: usize) -> Progress {
        let interactive = std::io::stdout().is_terminal() && std::io::stderr().is_terminal();
        if !interactive {
            return Progress {
                multi: None,
                workers: (0..workers).map(|_| ProgressBar::hidden()).collect(),
                overall: ProgressBar::hidden(),
            };
        }
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr_with_hz(4));
        let workers = (0..workers)
            .map(|i| {
                let bar = multi.add(ProgressBar::new(0));
                bar.set_style(idle_style());
                bar.set_prefix(format!("w{i}"));
                bar.set_message("idle");
                bar
            })
            .collect();
        let overall = multi.add(ProgressBar::new(0));
        overall.set_style(
            ProgressStyle::with_template(OVERALL_TEMPLATE)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .with_key("rate", |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{} coll/s", si(s.per_sec()));
                })
                .progress_chars(BAR_CHARS),
        );
        overall.set_prefix("all");
        Progress {
            multi: Some(multi),
            workers,
            overall,
        }
    }

    /// Whether bars are shown (else plain lines).
    pub fn has_bars(&self) -> bool {
        self.multi.is_some()
    }

    /// Worker `slot` starts (or resumes) a job at `from` of `total` collisions per particle.
    pub fn start_job(&self, slot: usize, text: &str, from: f64, total: f64) {
        if let Some(bar) = self.workers.get(slot) {
            bar.set_style(worker_style());
            bar.set_length(total.round() as u64);
            bar.set_position(from.round() as u64);
            bar.reset_eta();
            bar.set_message(text.to_string());
        }
    }

    /// Worker `slot` is at `cpp` collisions per particle.
    pub fn job_progress(&self, slot: usize, cpp: f64) {
        if let Some(bar) = self.workers.get(slot) {
            bar.set_position(cpp.round() as u64);
        }
    }

    /// Worker `slot` has no job.
    pub fn end_job(&self, slot: usize) {
        if let Some(bar) = self.workers.get(slot) {
            bar.set_style(idle_style());
            bar.set_message("idle");
        }
    }

    /// The overall state: jobs done of total, collisions done of total.
    pub fn overall(&self, done: u64, total: u64, work_done: f64, work_total: f64) {
        self.overall.set_length(work_total.max(0.0) as u64);
        let first = self.overall.position() == 0;
        self.overall.set_position(work_done.max(0.0) as u64);
        if first {
            // The work already in the store when the run began is no work of this run: the
            // rate (and the ETA) start from here.
            self.overall.reset_eta();
        }
        self.overall
            .set_message(format!("{done}/{total} jobs done"));
    }

    /// A line shown in both modes.
    pub fn line(&self, text: &str) {
        match &self.multi {
            Some(multi) => {
                let _ = multi.println(text);
            }
            None => plain(text),
        }
    }

    /// A line shown only without bars.
    pub fn detail(&self, text: &str) {
        if self.multi.is_none() {
            plain(text);
        }
    }

    /// A warning, on stderr without bars.
    pub fn warn(&self, text: &str) {
        match &self.multi {
            Some(multi) => {
                let _ = multi.println(format!("warning: {text}"));
            }
            None => eprintln!("warning: {text}"),
        }
    }

    /// Removes the bars.
    pub fn finish(&self) {
        if let Some(multi) = &self.multi {
            for bar in &self.workers {
                bar.finish_and_clear();
            }
            self.overall.finish_and_clear();
            let _ = multi.clear();
        }
    }
}

/// A count of steps on one bar (`sweep bench`: warm-ups and timed windows), on stderr when it
/// is a terminal, else nothing.
pub struct Steps(ProgressBar);

impl Steps {
    /// A bar for `total` steps.
    pub fn new(total: u64) -> Steps {
        if !std::io::stderr().is_terminal() {
            return Steps(ProgressBar::hidden());
        }
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr_with_hz(4));
        bar.set_style(
            ProgressStyle::with_template(STEPS_TEMPLATE)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars(BAR_CHARS),
        );
        Steps(bar)
    }

    /// The next step is `what`.
    pub fn start(&self, what: String) {
        self.0.set_message(what);
    }

    /// A step is done.
    pub fn done(&self) {
        self.0.inc(1);
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// A line on stdout; a closed pipe (`sweep run | head`) must not stop the run.
fn plain(text: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout(), "{text}");
}

fn worker_style() -> ProgressStyle {
    ProgressStyle::with_template(WORKER_TEMPLATE)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .with_key("rate", |s: &ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{:.1} cpp/s", s.per_sec());
        })
        .progress_chars(BAR_CHARS)
}

fn idle_style() -> ProgressStyle {
    ProgressStyle::with_template(IDLE_TEMPLATE).unwrap_or_else(|_| ProgressStyle::default_bar())
}

/// A rate with an SI prefix: `950`, `12.3k`, `4.56M`.
fn si(x: f64) -> String {
    let mut out = String::new();
    let _ = match x {
        x if x >= 1e9 => write!(out, "{:.2}G", x / 1e9),
        x if x >= 1e6 => write!(out, "{:.2}M", x / 1e6),
        x if x >= 1e3 => write!(out, "{:.1}k", x / 1e3),
        x => write!(out, "{x:.0}"),
    };
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn templates_parse() {
        for t in [
            WORKER_TEMPLATE,
            IDLE_TEMPLATE,
            OVERALL_TEMPLATE,
            STEPS_TEMPLATE,
        ] {
            assert!(ProgressStyle::with_template(t).is_ok(), "{t}");
        }
    }

    #[test]
    fn rates_get_si_prefixes() {
        assert_eq!(si(950.0), "950");
        assert_eq!(si(12_345.0), "12.3k");
        assert_eq!(si(4_560_000.0), "4.56M");
    }
}
