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

/// Most calibration runs of one density: its first, middle and last job.
const CALIBRATIONS_PER_DENSITY: usize = 3;

/// A measured speed of one worker.
#[derive(Clone, Debug, PartialEq)]
pub struct Speed {
    /// Collisions per wall second of one worker.
    pub collisions_per_s: f64,
    /// Calibration runs behind it.
    pub runs: usize,
    /// What it was measured on, e.g. `a 0.2 s calibration run`.
    pub source: String,
}

/// Total collisions of `row`'s current state, from its progress and scene.
pub fn collisions_done(row: &JobRow, scene: &Scene) -> f64 {
    row.progress * scene.n as f64 / 2.0
}

/// Collisions `row` has left to its end (its `collisions`; a target may end it earlier).
pub fn collisions_left(row: &JobRow, scene: &Scene) -> f64 {
    (scene.collisions - row.progress).max(0.0) * scene.n as f64 / 2.0
}

/// The speeds of the store's done jobs by density and size: the speed changes tenfold from
/// φ = 0.001 to 0.3, and grows slower with N beyond the caches, so one figure for a store of
/// several would be wrong by that much for some of its jobs.
#[derive(Clone, Debug, Default)]
pub struct Measured {
    /// `(φ, N, collisions, wall seconds, jobs)` of the done jobs of each φ and N.
    groups: Vec<(f64, usize, f64, f64, usize)>,
}

impl Measured {
    /// From the done jobs of `rows` (those with a wall time).
    pub fn from_done(rows: &[JobRow]) -> Measured {
        Measured::from_rows(rows.iter().filter(|r| r.state == JobState::Done))
    }

    /// From every job of `rows` that has run: done, stopped, running or failed, with work
    /// done (its pace so far).
    pub fn from_run(rows: &[JobRow]) -> Measured {
        Measured::from_rows(rows.iter())
    }

    fn from_rows<'a>(rows: impl Iterator<Item = &'a JobRow>) -> Measured {
        let mut m = Measured::default();
        for row in rows.filter(|r| r.wall_s > 0.0) {
            let Ok(scene) = parse_stored(&row.scene) else {
                continue;
            };
            let c = collisions_done(row, &scene);
            if c <= 0.0 {
                continue;
            }
            match m
                .groups
                .iter_mut()
                .find(|g| g.0 == scene.phi && g.1 == scene.n)
            {
                Some(g) => (g.2, g.3, g.4) = (g.2 + c, g.3 + row.wall_s, g.4 + 1),
                None => m.groups.push((scene.phi, scene.n, c, row.wall_s, 1)),
            }
        }
        m
    }

    /// Collisions per second of one worker on a job like `scene`: the done jobs of its φ and
    /// N, else those of its φ at the nearest N; `None` when no job measured has its φ.
    pub fn speed(&self, scene: &Scene) -> Option<f64> {
        let distance = |n: usize| (n as f64 / scene.n as f64).ln().abs();
        self.groups
            .iter()
            .filter(|g| g.0 == scene.phi)
            .min_by(|a, b| distance(a.1).total_cmp(&distance(b.1)))
            .map(|g| g.2 / g.3)
    }

    /// Collisions per second of one worker over every job measured, whatever its φ and N;
    /// `None` when none is.
    pub fn overall(&self) -> Option<f64> {
        let (c, wall) = self
            .groups
            .iter()
            .fold((0.0, 0.0), |(c, w), g| (c + g.2, w + g.3));
        (wall > 0.0).then(|| c / wall)
    }

    /// Jobs measured.
    pub fn jobs(&self) -> usize {
        self.groups.iter().map(|g| g.4).sum()
    }
}

/// A job's own pace so far, collisions per second: its progress over its wall time (a running
/// job, or one stopped with a checkpoint); `None` before it has any.
pub fn own_speed(row: &JobRow, scene: &Scene) -> Option<f64> {
    let c = collisions_done(row, scene);
    (c > 0.0 && row.wall_s > 0.0).then(|| c / row.wall_s)
}

/// Times short runs of `scenes` (at most [`CALIBRATION_N`] spheres, [`CALIBRATION_CPP`]
/// collisions per particle each): their collisions over their wall time together, the pace
/// of a worker that runs them all; `None` if one cannot run.
pub fn calibrate(scenes: &[&Scene]) -> Option<Speed> {
    let (mut collisions, mut wall) = (0.0, 0.0);
    for scene in scenes {
        let (c, w) = calibration_run(scene)?;
        (collisions, wall) = (collisions + c, wall + w);
    }
    (wall > 0.0).then(|| Speed {
        collisions_per_s: collisions / wall,
        runs: scenes.len(),
        source: {
            let took = fmt_duration(wall);
            match scenes.len() {
                1 => format!("{} {took} calibration run", article(&took)),
                k => format!("{k} calibration runs ({took})"),
            }
        },
    })
}

/// The collisions and wall seconds of a calibration run of `scene`; `None` if it cannot run.
fn calibration_run(scene: &Scene) -> Option<(f64, f64)> {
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
    Some((engine.collisions() as f64, start.elapsed().as_secs_f64()))
}

/// The speed of `scene`'s density from `runs`, the calibrations of an estimate (one per φ):
/// that of the density's if there is one, else of new runs, kept in `runs`, of the first,
/// middle and last of the scenes of `all` (the estimate's jobs, in order) at that density,
/// since the cost of a collision varies along a grid too; `None` if a run fails.
pub fn calibrated_speed<'a>(
    runs: &mut Vec<(f64, Speed)>,
    scene: &Scene,
    all: impl Iterator<Item = &'a Scene>,
) -> Option<f64> {
    if let Some((_, s)) = runs.iter().find(|(phi, _)| *phi == scene.phi) {
        return Some(s.collisions_per_s);
    }
    let same: Vec<&Scene> = all.filter(|s| s.phi == scene.phi).collect();
    let picked = spread(&same, CALIBRATIONS_PER_DENSITY);
    let speed = calibrate(if picked.is_empty() {
        std::slice::from_ref(&scene)
    } else {
        &picked
    })?;
    let rate = speed.collisions_per_s;
    runs.push((scene.phi, speed));
    Some(rate)
}

/// At most `k` of `items` spread over them: the first, the last and, between, those at even
/// steps (all of them when there are at most `k`).
fn spread<T: Copy>(items: &[T], k: usize) -> Vec<T> {
    let n = items.len();
    if n <= k {
        return items.to_vec();
    }
    (0..k).map(|i| items[i * (n - 1) / (k - 1)]).collect()
}

/// Speeds for an estimate's text: one, or the lowest to the highest.
pub fn rates_text(rates: impl Iterator<Item = f64> + Clone) -> String {
    let lo = rates.clone().fold(f64::INFINITY, f64::min);
    let hi = rates.fold(0.0, f64::max);
    if lo == hi {
        fmt_count(lo)
    } else {
        format!("{} to {}", fmt_count(lo), fmt_count(hi))
    }
}

/// What calibration runs were, for an estimate's text: the one run, or how many (one per φ).
pub fn calibration_text(calibrated: &[(f64, Speed)]) -> Option<String> {
    match calibrated {
        [] => None,
        [(_, one)] => Some(one.source.clone()),
        many => Some(format!(
            "{} calibration runs, up to {CALIBRATIONS_PER_DENSITY} per φ",
            many.iter().map(|(_, s)| s.runs).sum::<usize>()
        )),
    }
}

/// "a" or "an" before a number as it is read: an 8, an 11, an 18, an 80 ms; a 1.1, a 12 ms.
fn article(number: &str) -> &'static str {
    let whole: String = number.chars().take_while(char::is_ascii_digit).collect();
    if whole.starts_with('8') || whole == "11" || whole == "18" {
        "an"
    } else {
        "a"
    }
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

/// Wall seconds of jobs taking `times` seconds each, in that order (the order `sweep run`
/// takes them), one at a time per worker, on `cores` workers: each job goes to the worker that
/// is free first, so a long job last keeps one worker busy after the others are done. With
/// the workers that get a job (`cores`, or fewer when there are fewer jobs; at least 1).
pub fn wall_time(times: &[f64], cores: usize) -> (usize, f64) {
    let workers = cores.min(times.len()).max(1);
    let mut free = vec![0.0f64; workers];
    for &t in times {
        if let Some(first) = free.iter_mut().min_by(|a, b| a.total_cmp(b)) {
            *first += t;
        }
    }
    (workers, free.into_iter().fold(0.0, f64::max))
}

/// A count in three significant digits: `950`, `1.23e6`.
pub fn fmt_count(x: f64) -> String {
    if x.is_finite() && x.abs() < 1e4 {
        format!("{x:.0}")
    } else {
        format!("{x:.2e}")
    }
}

/// A duration for people: `40 ms`, `0.4 s`, `12 s`, `3 min 20 s`, `2 h 05 min`, `3 d 4 h`,
/// and from 1000 days on in Julian years (`27 years`, `3.17e292 years`).
pub fn fmt_duration(secs: f64) -> String {
    const DAY: f64 = 86_400.0;
    if !secs.is_finite() {
        return "forever".to_string();
    }
    let secs = secs.max(0.0);
    if secs >= 1000.0 * DAY {
        return format!("{} years", fmt_count(secs / (365.25 * DAY)));
    }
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

    /// The calibrations of a density: its first job, its last, and one between.
    #[test]
    fn calibrations_spread_over_the_jobs_of_a_density() {
        assert_eq!(spread(&[0, 1, 2, 3, 4, 5, 6], 3), [0, 3, 6]);
        assert_eq!(spread(&[0, 1, 2, 3], 3), [0, 1, 3]);
        assert_eq!(spread(&[0, 1], 3), [0, 1]);
        assert!(spread::<u8>(&[], 3).is_empty());
    }

    /// Jobs go to the worker free first, in their order: a long job last keeps one worker
    /// busy after the other is done, one first does not.
    #[test]
    fn the_wall_time_follows_the_order_of_the_jobs() {
        assert_eq!(wall_time(&[1.0, 1.0, 1.0, 1.0, 6.0], 2), (2, 8.0));
        assert_eq!(wall_time(&[6.0, 1.0, 1.0, 1.0, 1.0], 2), (2, 6.0));
        assert_eq!(wall_time(&[2.0], 4), (1, 2.0));
        assert_eq!(wall_time(&[], 2), (1, 0.0));
    }

    /// A grid may ask for any finite number of collisions; its time is still a number, not
    /// the largest one a 64-bit count holds.
    #[test]
    fn very_long_durations_are_told_in_years() {
        assert_eq!(fmt_duration(999.0 * 86_400.0), "999 d 0 h");
        assert_eq!(fmt_duration(1000.0 * 86_400.0), "3 years");
        assert_eq!(fmt_duration(1e300), "3.17e292 years");
    }

    #[test]
    fn a_duration_takes_the_article_it_is_read_with() {
        for (text, want) in [
            ("8 ms", "an"),
            ("11 ms", "an"),
            ("18 s", "an"),
            ("80 ms", "an"),
            ("1.1 s", "a"),
            ("12 ms", "a"),
            ("110 ms", "a"),
            ("0.2 s", "a"),
        ] {
            assert_eq!(article(text), want, "{text}");
        }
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
        let speed = calibrate(&[&scene]).expect("the scene runs");
        assert!(speed.collisions_per_s > 0.0);
        assert_eq!(speed.runs, 1);
        assert!(
            speed.source.ends_with(" calibration run"),
            "{}",
            speed.source
        );
        let two = calibrate(&[&scene, &scene]).expect("the scene runs");
        assert_eq!(two.runs, 2);
        assert!(
            two.source.starts_with("2 calibration runs ("),
            "{}",
            two.source
        );
    }

    /// The paper's Figs. 7–12: distributions about the means of 8³ cells, ~15 spheres each at
    /// N = 8000, but 2 at the calibration's N = 1000, which the engine refuses.
    #[test]
    fn a_calibration_runs_a_scene_with_cell_referenced_distributions() {
        let mut scene = Scene::new(8000, 0.01, 1.0, 0.0, 1.0);
        scene.vdf_reference = granular_engine::params::VdfReference::Cells;
        scene.stat_cells = 8;
        scene.validate().unwrap();
        let speed = calibrate(&[&scene]).expect("the scene runs");
        assert!(speed.collisions_per_s > 0.0);
    }
}
