//! Event counters, by kind, and the collision sums the observables need.

use serde::{Deserialize, Serialize};

/// What the event loop has done so far.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    /// Collisions executed.
    pub collisions: u64,
    /// Sphere events popped from the queue (collisions, crossings and stale ones).
    pub events: u64,
    /// Popped collisions whose partner had changed since the prediction.
    pub stale: u64,
    /// Cell crossings, including those through a sheared y face.
    pub cell_crossings: u64,
    /// Crossings through a sheared y face.
    pub le_crossings: u64,
    /// Lees–Edwards epoch events (the offset passing a cell width).
    pub epochs: u64,
    /// Samples recorded in the steady state.
    pub samples: u64,
    /// Synchronisations (clock rebases and rebuilds).
    pub syncs: u64,
    /// Changes of the neighbour grid (fixed and co-moving cells) at synchronisation points.
    #[serde(default)]
    pub grid_changes: u64,
    /// Collisions made elastic by the TC model.
    pub tc_collisions: u64,
    /// Collisions on the sliding (Coulomb) branch of Eq. 12.
    pub sliding: u64,
    /// Kinetic energy dissipated by collisions.
    pub dissipated: f64,
    /// Sum over collisions of `r_ij,a J_b` (row-major; `r_ij` from i to j, `J` the impulse on
    /// i): the collisional part of the pressure tensor. Summed only when pressure is measured.
    pub virial: [f64; 9],
}
