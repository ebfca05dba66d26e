//! How fast jobs run, for the estimates of `sweep plan` and `sweep status`: measured on the
//! store's done jobs, or by a short calibration run when there are none.
//!
//! The unit of work is a collision: a job costs `collisions × N / 2` of them. The engine's cost
//! per collision is flat while its state fits in the processor's caches (N up to ~10^4) and
//! grows beyond them (4–6 times at N = 10^6, docs/performance.md), which a calibration at
//! [`CALIBRATION_N`] spheres does not see: [`size_note`] says so.

use std::time::Instant;

use granular_engine::params::MIN_PER_STAT_CELL;
use granular_engine::{Engine, Scene};
use granular_store::{JobRow, JobState};

use crate::scene::parse_stored;

/// Largest N of a calibration run.
const CALIBRATION_N: usize = 1000;
/// Length of a calibration run, collisions per particle.
const CALIBRATION_CPP: f64 = 100.0;

/// A measured speed of one worker.
#[derive(Clone, Debug, PartialEq)]
pub struct Speed {
    /// Collisions per wall second of one worker.
    pub collisions_per_s: f64,
    /// Where it was measured, e.g. `measured on 8 done jobs`.
    pub source: String,
}

/// Total collisions of `row`'s current state, from its progress and scene.
pub fn collisions_done(row: &JobRow, scene: &Scene) -> f64 {
    row.progress * scene.n as f64 / 2.0
}

/// The speed of the done jobs: their collisions over their wall time.
pub fn from_done(rows: &[JobRow]) -> Option<Speed> {
    let (mut collisions, mut wall, mut count) = (0.0, 0.0, 0usize);
    for row in rows.iter().filter(|r| r.state == JobState::Done) {
        if let Ok(scene) = parse_stored(&row.scene) {
            collisions += collisions_done(row, &scene);
            wall += row.wall_s;
            count += 1;
        }
    }
    (count > 0 && wall > 0.0).then(|| Speed {
        collisions_per_s: collisions / wall,
        source: format!(
            "measured on {count} done job{}",
            if count == 1 { "" } else { "s" }
        ),
    })
}

/// Times a short run of `scene` (at most [`CALIBRATION_N`] spheres, [`CALIBRATION_CPP`]
/// collisions per particle); `None` if that scene cannot run.
pub fn calibrate(scene: &Scene) -> Option<Speed> {
    let mut s = scene.clone();
    s.n = s.n.min(CALIBRATION_N);
    s.collisions = CALIBRATION_CPP;
    s.discard = 0.0;
    if s.validate().is_err() {
        // What the job's N allows and the calibration's may not: its cells, and as many
        // statistics cells as hold 8 spheres each (the cell-wise reference of Eq. 17).
        s.cell_size = None;
        let most = (s.n as f64 / MIN_PER_STAT_CELL).cbrt().floor() as usize;
        s.stat_cells = s.stat_cells.min(most.max(1));
    }
    let start = Instant::now();
    let mut engine = Engine::new(&s).ok()?;
    engine.run().ok()?;
    let wall = start.elapsed().as_secs_f64();
    (wall > 0.0).then(|| Speed {
        collisions_per_s: engine.collisions() as f64 / wall,
        source: format!("measured on a {} calibration run", fmt_duration(wall)),
    })
}

/// Spheres up to which the state of a job stays in the caches of the development machine and a
/// collision costs about what it costs at [`CALIBRATION_N`] (docs/performance.md: 13% more at
/// N = 8000).
pub const CACHED_N: usize = 16_000;

/// For an estimate from a calibration run, a warning when jobs are larger than what stays in
/// the caches; `None` when every job is at most [`CACHED_N`] spheres.
pub fn size_note(largest_n: usize) -> Option<String> {
    (largest_n > CACHED_N).then(|| {
        format!(
            "note: the calibration ran at N = {CALIBRATION_N}; jobs of up to N = {largest_n} \
             will take longer, since beyond the processor's caches a collision costs more (4–6 \
             times at N = 10^6, docs/performance.md)"
        )
    })
}

/// The cores of this machine (1 when it does not say).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Wall seconds of jobs taking `times` seconds each, one at a time per worker, on `cores`
/// workers: at least each worker's share of the whole and the longest job. With the workers
/// that get a job (`cores`, or fewer when there are fewer jobs; at least 1).
pub fn wall_time(times: &[f64], cores: usize) -> (usize, f64) {
    let workers = cores.min(times.len()).max(1);
    let cpu: f64 = times.iter().sum();
    let wall = times.iter().fold(cpu / workers as f64, |a, &t| a.max(t));
    (workers, wall)
}

/// A count in three significant digits: `950`, `1.23e6`.
pub fn fmt_count(x: f64) -> String {
    if x.is_finite() && x.abs() < 1e4 {
        format!("{x:.0}")
    } else {
        format!("{x:.2e}")
    }
}

/// A duration for people: `40 ms`, `0.4 s`, `12 s`, `3 min 20 s`, `2 h 05 min`, `3 d 4 h`.
pub fn fmt_duration(secs: f64) -> String {
    if !secs.is_finite() {
        return "forever".to_string();
    }
    let secs = secs.max(0.0);
    if secs < 0.0995 {
        return format!("{:.0} ms", secs * 1000.0);
    }
    if secs < 9.95 {
        return format!("{secs:.1} s");
    }
    let s = secs.round() as u64;
    match s {
        0..=59 => format!("{s} s"),
        60..=3599 => format!("{} min {:02} s", s / 60, s % 60),
        3600..=86_399 => format!("{} h {:02} min", s / 3600, s % 3600 / 60),
        _ => format!("{} d {} h", s / 86_400, s % 86_400 / 3600),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_jobs_get_a_note_on_the_calibration() {
        assert_eq!(size_note(CACHED_N), None);
        let note = size_note(1_000_000).unwrap();
        assert!(
            note.contains("N = 1000000") && note.contains("N = 1000;"),
            "{note}"
        );
    }

    #[test]
    fn durations_read_naturally() {
        assert_eq!(fmt_duration(0.042), "42 ms");
        assert_eq!(fmt_duration(0.42), "0.4 s");
        assert_eq!(fmt_duration(12.4), "12 s");
        assert_eq!(fmt_duration(200.0), "3 min 20 s");
        assert_eq!(fmt_duration(7500.0), "2 h 05 min");
        assert_eq!(fmt_duration(3.0 * 86_400.0 + 4.0 * 3600.0), "3 d 4 h");
        assert_eq!(fmt_duration(f64::INFINITY), "forever");
    }

    #[test]
    fn counts_keep_three_digits() {
        assert_eq!(fmt_count(950.0), "950");
        assert_eq!(fmt_count(1_234_567.0), "1.23e6");
    }

    #[test]
    fn a_calibration_run_measures_a_speed() {
        let mut scene = Scene::new(5000, 0.01, 0.9, 0.0, 0.1);
        scene.collisions = 20_000.0;
        let speed = calibrate(&scene).expect("the scene runs");
        assert!(speed.collisions_per_s > 0.0);
        assert!(speed.source.contains("calibration"), "{}", speed.source);
    }

    /// The paper's Figs. 7–12: distributions about the means of 8³ cells, ~15 spheres each at
    /// N = 8000, but 2 at the calibration's N = 1000, which the engine refuses.
    #[test]
    fn a_calibration_runs_a_scene_with_cell_referenced_distributions() {
        let mut scene = Scene::new(8000, 0.01, 1.0, 0.0, 1.0);
        scene.vdf_reference = granular_engine::params::VdfReference::Cells;
        scene.stat_cells = 8;
        scene.validate().unwrap();
        let speed = calibrate(&scene).expect("the scene runs");
        assert!(speed.collisions_per_s > 0.0);
    }
}
