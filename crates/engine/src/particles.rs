//! Sphere state, stored for the event loop's access pattern.
//!
//! The position, local clock and velocity of a sphere share one 64-byte record ([`Kin`]),
//! since a neighbour scan reads exactly these of every sphere it visits; spins live in their
//! own array because only collisions touch them. Each sphere keeps its own clock `t`
//! ("delayed states"): `r` is its position at its time `t`, and it is brought to the present
//! only when one of its own events runs.

use serde::{Deserialize, Serialize};

use crate::vec3::{axpy, V3};

/// Position at the sphere's own time, that time, velocity, cell and event stamp.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[repr(C, align(64))]
pub struct Kin {
    /// Position at time `t`.
    pub r: V3,
    /// The sphere's local clock.
    pub t: f64,
    /// Velocity.
    pub v: V3,
    /// Coordinates of the cell that holds the sphere, packed ([`crate::cells::Cells::pack`]).
    pub cell: u32,
    /// Incremented whenever the velocity changes: an event predicted with an older stamp of
    /// its partner is stale.
    pub stamp: u32,
}

impl Kin {
    /// Position at time `now`, without moving the sphere.
    #[inline(always)]
    pub fn pos_at(&self, now: f64) -> V3 {
        axpy(self.r, now - self.t, self.v)
    }

    /// Brings the sphere to time `now`.
    #[inline(always)]
    pub fn advance(&mut self, now: f64) {
        self.r = self.pos_at(now);
        self.t = now;
    }
}
