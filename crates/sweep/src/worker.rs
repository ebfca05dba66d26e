//! A worker thread of `sweep run`: runs the jobs the coordinator hands it, one at a time, and
//! reports everything as a [`Msg`] to the coordinator, which alone touches the store.
//!
//! A job is a loop of `Engine::advance_to`, which returns at every synchronisation point
//! (every 100 collisions per particle) and, between them, after about a second's worth of
//! collisions (a stop that changes nothing in the engine's state), where the worker reports
//! progress and obeys an abandonment. At a synchronisation point, and only there, the worker
//! records one series row per scalar observable and per conservation check (indexed by the
//! synchronisation point, so resumed
//! runs write the same rows), reports progress, obeys its [`Control`] (suspend: checkpoint and
//! stop; abandon: stop) and, when `checkpoint_every` has passed since the last one, sends a
//! checkpoint: the engine snapshot with the statistics and series rows up to that instant.
//! Because snapshots are taken only at synchronisation points, a resumed job repeats the
//! uninterrupted one bit for bit.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use granular_engine::{Engine, Scene, Snapshot, Status};
use granular_store::{Curve, JobId, Scalar, SeriesPoint};

use crate::outcome;

/// What the coordinator asks of a running job: a suspension is read at every
/// synchronisation point, an abandonment also at every progress report between them.
#[derive(Debug, Default)]
pub struct Control(AtomicU8);

const GO_ON: u8 = 0;
const SUSPEND: u8 = 1;
const ABANDON: u8 = 2;

impl Control {
    /// Checkpoint at the next synchronisation point, then stop (Ctrl-C).
    pub fn suspend(&self) {
        let _ = self
            .0
            .compare_exchange(GO_ON, SUSPEND, Ordering::SeqCst, Ordering::SeqCst);
    }

    /// Stop at the next progress report without saving: the job is no longer ours.
    pub fn abandon(&self) {
        self.0.store(ABANDON, Ordering::SeqCst);
    }

    fn get(&self) -> u8 {
        self.0.load(Ordering::SeqCst)
    }
}

/// A job handed to a worker.
pub struct Order {
    /// The job.
    pub job: JobId,
    /// Its scene, validated.
    pub scene: Scene,
    /// Engine state to resume from (a checkpoint whose checksum and format matched).
    pub resume: Option<Vec<u8>>,
    /// Wall seconds already spent to reach `resume`.
    pub wall_base: f64,
    /// Wall time between checkpoints.
    pub checkpoint_every: Duration,
    /// Requests from the coordinator.
    pub control: Arc<Control>,
}

/// A checkpoint: engine state and the statistics at the same instant.
pub struct Save {
    /// The postcard-encoded [`Snapshot`].
    pub blob: Vec<u8>,
    /// Collisions per particle of the state.
    pub cpp: f64,
    /// Wall seconds spent to reach it, over all resumptions.
    pub wall_s: f64,
    /// The partial scalars.
    pub scalars: Vec<Scalar>,
    /// The series rows since the previous checkpoint.
    pub series: Vec<SeriesPoint>,
}

/// A finished job's results.
pub struct Outcome {
    /// Final scalars.
    pub scalars: Vec<Scalar>,
    /// The series rows since the last checkpoint.
    pub series: Vec<SeriesPoint>,
    /// Curves (the `run` information).
    pub curves: Vec<Curve>,
    /// Collisions per particle of the run.
    pub cpp: f64,
    /// Wall seconds of the run, over all resumptions.
    pub wall_s: f64,
}

/// Everything the coordinator hears: from workers (tagged with their slot), and signals.
pub enum Msg {
    /// The engine is built or restored; `cpp` is where it starts.
    Started {
        slot: usize,
        job: JobId,
        cpp: f64,
        resumed: bool,
    },
    /// The checkpoint could not be used; the job restarts from scratch.
    BadCheckpoint {
        slot: usize,
        job: JobId,
        reason: String,
    },
    /// At a synchronisation point, and about every [`REPORT_EVERY`] between them.
    Progress {
        slot: usize,
        job: JobId,
        cpp: f64,
        wall_s: f64,
    },
    /// A checkpoint to save; with `suspend`, the worker has stopped the job after it.
    Checkpoint {
        slot: usize,
        job: JobId,
        save: Box<Save>,
        suspend: bool,
    },
    /// The job is done.
    Finished {
        slot: usize,
        job: JobId,
        outcome: Box<Outcome>,
    },
    /// The job failed (engine error, panic, unreadable scene).
    Failed {
        slot: usize,
        job: JobId,
        error: String,
    },
    /// The worker dropped the job as asked.
    Abandoned { slot: usize, job: JobId },
    /// Ctrl-C or SIGTERM.
    Interrupt,
}

/// Wall time between progress reports of a running job. Synchronisation points come every
/// 100 collisions per particle, minutes apart at N = 10^6; the bars and `sweep status` would
/// otherwise stand still that long.
const REPORT_EVERY: Duration = Duration::from_secs(1);

/// The collisions to run before the next progress report, from those of the last stretch and
/// the time it took: about [`REPORT_EVERY`], changing by at most 4× from one to the next.
fn next_stretch(last: u64, took: Duration) -> u64 {
    let factor = (REPORT_EVERY.as_secs_f64() / took.as_secs_f64()).clamp(0.25, 4.0);
    ((last as f64 * factor) as u64).clamp(MIN_STRETCH, 1 << 40)
}

/// The first stretch, and the shortest.
const MIN_STRETCH: u64 = 10_000;

/// Starts worker `slot`: it runs each order it receives until the coordinator drops the
/// sending end.
pub fn spawn(
    slot: usize,
    orders: Receiver<Order>,
    tx: Sender<Msg>,
) -> std::io::Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name(format!("worker-{slot}"))
        .spawn(move || {
            for order in orders {
                let job = order.job;
                let result = catch_unwind(AssertUnwindSafe(|| run_job(slot, order, &tx)));
                if let Err(panic) = result {
                    let what = panic
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| panic.downcast_ref::<String>().cloned())
                        .unwrap_or_else(|| "unknown cause".to_string());
                    let error = format!("the engine panicked: {what}");
                    let _ = tx.send(Msg::Failed { slot, job, error });
                }
            }
        })
}

/// The most memory one sphere of a run takes, with every observable and the start's arrays
/// (the peak of `sweep sim --n 1000000`: 250 bytes at φ = 0.01 with T, 300 at φ = 0.3 with
/// all observables), with a margin.
pub const PEAK_BYTES_PER_SPHERE: f64 = 400.0;

/// The memory the system can still give (Linux: `MemAvailable` of `/proc/meminfo`), in bytes;
/// `None` where it is not known.
pub fn available_memory() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// The most memory one cell of the neighbour grid takes, with its ghost layer (its head and
/// padded index, ~9 bytes; with a margin). A fine grid of a dilute gas, set by `cell_size`,
/// may hold far more cells than spheres.
pub const PEAK_BYTES_PER_CELL: f64 = 16.0;

/// Why a scene cannot run in the memory this machine has available now, if it cannot.
pub fn too_large_here(scene: &Scene) -> Option<String> {
    too_large(scene, available_memory())
}

/// Why a scene cannot run in `available` bytes of memory, if it cannot.
pub fn too_large(scene: &Scene, available: Option<f64>) -> Option<String> {
    let padded = (granular_engine::sim::cells_per_side_for(scene) + 2) as f64;
    let cells = padded.powi(3) * PEAK_BYTES_PER_CELL;
    let need = scene.n as f64 * PEAK_BYTES_PER_SPHERE + cells;
    let available = available?;
    (need > available).then(|| {
        format!(
            "{} spheres need about {:.1} GB of memory ({PEAK_BYTES_PER_SPHERE:.0} bytes a sphere \
             and {:.1} GB for the cells); the machine has {:.1} GB available",
            scene.n,
            need / 1e9,
            cells / 1e9,
            available / 1e9
        )
    })
}

/// Decodes a checkpoint blob and restores the engine from it.
pub fn restore(blob: &[u8], scene: &Scene) -> Result<Engine, String> {
    let snapshot: Snapshot =
        postcard::from_bytes(blob).map_err(|e| format!("the engine state does not decode: {e}"))?;
    Engine::restore(snapshot, Some(scene)).map_err(|e| e.to_string())
}

/// Runs one job to its end, to a suspension or to an abandonment. A send fails only when
/// the coordinator is gone, and then there is nobody to tell.
fn run_job(slot: usize, order: Order, tx: &Sender<Msg>) {
    let Order {
        job,
        scene,
        resume,
        wall_base,
        checkpoint_every,
        control,
    } = order;
    let send = |msg: Msg| {
        let _ = tx.send(msg);
    };
    // A job beyond the memory left would abort the whole process (and every other job of
    // the run) at its allocation: it fails alone, with the numbers, instead.
    if let Some(error) = too_large_here(&scene) {
        send(Msg::Failed { slot, job, error });
        return;
    }
    let start = Instant::now();
    let restored = resume.map(|blob| restore(&blob, &scene));
    let (mut engine, wall_base, resumed) = match restored {
        Some(Ok(engine)) => (engine, wall_base, true),
        other => {
            if let Some(Err(reason)) = other {
                send(Msg::BadCheckpoint { slot, job, reason });
            }
            match Engine::new(&scene) {
                Ok(engine) => (engine, 0.0, false),
                Err(e) => {
                    send(Msg::Failed {
                        slot,
                        job,
                        error: e.to_string(),
                    });
                    return;
                }
            }
        }
    };
    send(Msg::Started {
        slot,
        job,
        cpp: engine.collisions_per_particle(),
        resumed,
    });
    let wall = || wall_base + start.elapsed().as_secs_f64();
    let mut series = Vec::new();
    let mut last_save = Instant::now();
    let mut stretch = MIN_STRETCH;
    let mut since = Instant::now();
    loop {
        let limit = engine.collisions().saturating_add(stretch);
        match engine.advance_to(limit) {
            Err(e) => {
                let error = format!(
                    "{e} (at {:.0} collisions per particle)",
                    engine.collisions_per_particle()
                );
                send(Msg::Failed { slot, job, error });
                return;
            }
            Ok(Status::Finished) => {
                let report = engine.report();
                let wall_s = wall();
                // A run stopped by its targets stops at a synchronisation point, which the
                // engine has counted; one at its end of collisions has passed none since the
                // last point.
                let idx = sync_index(&engine).saturating_sub(u32::from(engine.stopped_by_target()));
                series.extend(outcome::series(&engine, idx, wall_s));
                let outcome = Outcome {
                    scalars: outcome::scalars(&report, wall_s),
                    series,
                    curves: outcome::curves(&report),
                    cpp: report.collisions_per_particle,
                    wall_s,
                };
                send(Msg::Finished {
                    slot,
                    job,
                    outcome: Box::new(outcome),
                });
                return;
            }
            Ok(Status::Limit) => {
                stretch = next_stretch(stretch, since.elapsed());
                since = Instant::now();
                send(Msg::Progress {
                    slot,
                    job,
                    cpp: engine.collisions_per_particle(),
                    wall_s: wall(),
                });
                if control.get() == ABANDON {
                    send(Msg::Abandoned { slot, job });
                    return;
                }
            }
            Ok(Status::Paused) => {
                let wall_s = wall();
                let cpp = engine.collisions_per_particle();
                // The engine counts the synchronisation it has just made.
                let idx = sync_index(&engine).saturating_sub(1);
                series.extend(outcome::series(&engine, idx, wall_s));
                send(Msg::Progress {
                    slot,
                    job,
                    cpp,
                    wall_s,
                });
                let request = control.get();
                if request == ABANDON {
                    send(Msg::Abandoned { slot, job });
                    return;
                }
                let suspend = request == SUSPEND;
                if suspend || last_save.elapsed() >= checkpoint_every {
                    let blob = match postcard::to_stdvec(&engine.snapshot()) {
                        Ok(blob) => blob,
                        Err(e) => {
                            let error = format!("cannot encode the engine state: {e}");
                            send(Msg::Failed { slot, job, error });
                            return;
                        }
                    };
                    let save = Save {
                        blob,
                        cpp,
                        wall_s,
                        scalars: outcome::scalars(&engine.report(), wall_s),
                        series: std::mem::take(&mut series),
                    };
                    send(Msg::Checkpoint {
                        slot,
                        job,
                        save: Box::new(save),
                        suspend,
                    });
                    if suspend {
                        return;
                    }
                    last_save = Instant::now();
                }
                // A stretch cut short by the synchronisation point: the next one is timed from
                // here, after the series and any checkpoint.
                since = Instant::now();
            }
        }
    }
}

/// Synchronisation points passed, as a series index.
fn sync_index(engine: &Engine) -> u32 {
    u32::try_from(engine.counters().syncs).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_beyond_the_memory_available_is_named_with_its_need() {
        let mut scene = Scene::new(10_000_000, 0.01, 0.9, 0.0, 1.0);
        let why = too_large(&scene, Some(1e9)).unwrap();
        assert_eq!(
            why,
            "10000000 spheres need about 4.4 GB of memory (400 bytes a sphere and 0.4 GB for \
             the cells); the machine has 1.0 GB available"
        );
        assert!(too_large(&scene, Some(8e9)).is_none());
        assert!(too_large(&scene, None).is_none());
        // Unit cells in a dilute gas (L = 806): 808³ padded cells, 8.4 GB, for 40 MB of
        // spheres.
        scene.n = 100_000;
        scene.phi = 1e-4;
        scene.cell_size = Some(1.0);
        let why = too_large(&scene, Some(8e9)).unwrap();
        assert!(why.contains("and 8.4 GB for the cells"), "{why}");
        assert!(available_memory().is_none_or(|m| m > 0.0));
    }

    #[test]
    fn stretches_aim_at_one_report_a_second() {
        let s = Duration::from_secs_f64;
        // A stretch that took half a second doubles; one of 2 s halves; 1 s stays.
        assert_eq!(next_stretch(1_000_000, s(0.5)), 2_000_000);
        assert_eq!(next_stretch(1_000_000, s(2.0)), 500_000);
        assert_eq!(next_stretch(1_000_000, s(1.0)), 1_000_000);
        // At most 4× either way, however fast or slow (a stretch timed at zero included).
        assert_eq!(next_stretch(1_000_000, Duration::ZERO), 4_000_000);
        assert_eq!(next_stretch(1_000_000, s(100.0)), 250_000);
        // Never below the first stretch.
        assert_eq!(next_stretch(MIN_STRETCH, s(100.0)), MIN_STRETCH);
    }
}
