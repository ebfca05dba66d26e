//! Checkpoints: the whole state of an engine at a synchronisation point.
//!
//! At a synchronisation point every sphere is at clock time 0, and cells and event queue are a
//! function of the rest of the state, so a snapshot holds neither: [`Engine::restore`] rebuilds
//! them exactly as the uninterrupted run does, and the two continue bit for bit. The format is
//! serde-neutral; the caller chooses the encoding and stores [`FORMAT_VERSION`] beside it.

use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::boundary::Boundary;
use crate::counters::Counters;
use crate::error::EngineError;
use crate::params::Scene;
use crate::particles::Kin;
use crate::sim::{CellFrame, Engine};
use crate::stats::Blocks;
use crate::vec3::V3;

/// Version of the snapshot layout; a checkpoint of another version is not restored. Version
/// 4: the co-moving epoch counts the columns coming within reach ([`Boundary`]'s `reach`).
/// Version 5: the same layout, but the sums of the velocity distributions about the cell means
/// (Eq. 17) are of the velocities about the imposed profile, and the cell histograms of Fig. 2
/// have whole-count bins: a version-4 checkpoint's sums would mix the two meanings.
pub const FORMAT_VERSION: u32 = 5;

/// The state of an engine at a synchronisation point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    scene: Scene,
    kin: Vec<Kin>,
    spin: Vec<V3>,
    t_last: Vec<f64>,
    bnd: Boundary,
    elapsed: f64,
    counters: Counters,
    next_sample: f64,
    dt_sample: f64,
    last_sample_t: f64,
    last_counters: Counters,
    blocks: Blocks,
    evolution: Vec<[f64; 5]>,
    evo_stride: u64,
    evo_count: u64,
    next_sync: u64,
    last_sync: (f64, u64),
    e0: f64,
    p0: V3,
    rng: Xoshiro256PlusPlus,
    /// The grid asked for (the grid in use is `bnd`'s).
    frame: CellFrame,
}

impl Snapshot {
    pub(crate) fn of(e: &Engine) -> Snapshot {
        Snapshot {
            scene: e.scene.clone(),
            kin: e.kin.clone(),
            spin: e.spin.clone(),
            t_last: e.t_last.clone(),
            bnd: e.bnd.clone(),
            elapsed: e.elapsed,
            counters: e.counters.clone(),
            next_sample: e.next_sample,
            dt_sample: e.dt_sample,
            last_sample_t: e.last_sample_t,
            last_counters: e.last_counters.clone(),
            blocks: e.blocks.clone(),
            evolution: e.evolution.clone(),
            evo_stride: e.evo_stride,
            evo_count: e.evo_count,
            next_sync: e.next_sync,
            last_sync: e.last_sync,
            e0: e.e0,
            p0: e.p0,
            rng: e.rng.clone(),
            frame: e.frame,
        }
    }

    /// The scene of the snapshot.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Collisions per particle done at the snapshot.
    pub fn collisions_per_particle(&self) -> f64 {
        2.0 * self.counters.collisions as f64 / self.scene.n as f64
    }
}

impl Engine {
    /// Continues a run from a snapshot. `scene`, when given, must equal the snapshot's.
    pub fn restore(s: Snapshot, scene: Option<&Scene>) -> Result<Engine, EngineError> {
        if let Some(sc) = scene {
            if *sc != s.scene {
                return Err(EngineError::BadSnapshot(
                    "it belongs to another scene".into(),
                ));
            }
        }
        s.scene
            .validate()
            .map_err(|e| EngineError::BadSnapshot(e.to_string()))?;
        let n = s.scene.n;
        if s.kin.len() != n || s.spin.len() != n || s.t_last.len() != n {
            return Err(EngineError::BadSnapshot(format!(
                "{} spheres stored, scene has {n}",
                s.kin.len()
            )));
        }
        let finite = s
            .kin
            .iter()
            .all(|k| k.t == 0.0 && k.r.iter().chain(&k.v).all(|x| x.is_finite()))
            && s.spin.iter().flatten().all(|x| x.is_finite());
        if !finite {
            return Err(EngineError::BadSnapshot(
                "non-finite or unsynchronised sphere state".into(),
            ));
        }
        let mut e = Engine::empty(s.scene, s.rng);
        // The grid follows from the scene (`auto_cell_size` when it sets none), by the rule of
        // the version that took the snapshot; under another rule the stored boundary would
        // describe a grid the engine does not have.
        if s.bnd.cells_per_side() != e.cells_per_side() {
            return Err(EngineError::BadSnapshot(format!(
                "its grid has {} cells per side, the scene's has {} here",
                s.bnd.cells_per_side(),
                e.cells_per_side()
            )));
        }
        e.kin = s.kin;
        e.spin = s.spin;
        e.t_last = s.t_last;
        e.bnd = s.bnd;
        e.frame = s.frame;
        e.elapsed = s.elapsed;
        e.counters = s.counters;
        e.next_sample = s.next_sample;
        e.dt_sample = s.dt_sample;
        e.last_sample_t = s.last_sample_t;
        e.last_counters = s.last_counters;
        if s.blocks.dim() != e.lay.dim {
            return Err(EngineError::BadSnapshot(
                "statistics of another layout".into(),
            ));
        }
        e.blocks = s.blocks;
        e.evolution = s.evolution;
        e.evo_stride = s.evo_stride;
        e.evo_count = s.evo_count;
        e.next_sync = s.next_sync;
        e.last_sync = s.last_sync;
        e.e0 = s.e0;
        e.p0 = s.p0;
        e.rebuild();
        Ok(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A snapshot taken where the scene gave another grid (as under an earlier rule for the
    /// automatic cell width) is refused rather than continued on a mismatched grid.
    #[test]
    fn snapshot_of_another_grid_is_refused() {
        let mut scene = Scene::new(300, 0.01, 0.9, 0.0, 0.1);
        scene.shear = 1.0;
        let e = Engine::new(&scene).unwrap();
        let m = e.cells_per_side();
        assert!(Engine::restore(e.snapshot(), None).is_ok());
        let mut snap = e.snapshot();
        // The same state, but a scene whose cells are twice as wide.
        snap.scene.cell_size = Some(2.0 * scene.box_length() / m as f64);
        let Err(err) = Engine::restore(snap, None) else {
            panic!("restored on another grid");
        };
        let err = err.to_string();
        assert!(err.contains(&format!("{m} cells per side")), "{err}");
    }
}
