//! Errors of the engine: invalid scenes, and states the event loop refuses to continue from.

use std::borrow::Cow;

use thiserror::Error;

/// A scene that cannot be simulated; the message names the field and its value.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SceneError {
    /// A parameter outside its physical range.
    #[error("{field}: expected {expected}, got {value}")]
    OutOfRange {
        /// The scene field.
        field: &'static str,
        /// Its value, formatted.
        value: String,
        /// What would be accepted (a fixed text, or one that gives a bound of this scene).
        expected: Cow<'static, str>,
    },
    /// The periodic box is shorter than two diameters, so a sphere could touch its own image.
    #[error("n, phi: the box edge L = {length:.3} is below 2 diameters; raise n or lower phi")]
    BoxTooSmall {
        /// The box edge `L`.
        length: f64,
    },
    /// No non-overlapping initial configuration was found.
    #[error("phi: no non-overlapping initial configuration of {n} spheres at phi = {phi} (their lattice start holds them up to phi = {max:.4})")]
    NoInitialState {
        /// Number of spheres.
        n: usize,
        /// Volume fraction.
        phi: f64,
        /// The densest start of `n` spheres ([`crate::init::densest_start`]).
        max: f64,
    },
    /// An observable name that the engine does not know.
    #[error("observables: unknown observable \"{0}\" (known: {known})", known = crate::observables::Observable::names().join(", "))]
    UnknownObservable(String),
}

/// A state from which the event loop cannot go on; a bug or a numerical breakdown, reported
/// instead of producing wrong numbers.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EngineError {
    /// An event time that is not finite or lies in the past.
    #[error("event time {time} of particle {particle} is not finite or before now ({now})")]
    BadEventTime {
        /// The particle whose event it is.
        particle: u32,
        /// The predicted time.
        time: f64,
        /// The current time.
        now: f64,
    },
    /// Too many events without time advancing: the loop is stuck (e.g. inelastic collapse with
    /// the TC model switched off).
    #[error("{count} consecutive events at time {time} without progress (inelastic collapse?); set tc > 0")]
    Stuck {
        /// Number of events at the same time.
        count: u64,
        /// The time.
        time: f64,
    },
    /// A synchronisation interval of collisions took no time at all (`Engine::check_progress`).
    #[error(
        "{collisions_per_particle} collisions per particle took no time at t = {time}: pairs collide again and again at one instant without separating, as in an inelastic collapse; {hint}"
    )]
    NoProgress {
        /// Collisions per particle of the interval.
        collisions_per_particle: f64,
        /// The time of the run.
        time: f64,
        /// What may help, for the scene's `e` and `tc`.
        hint: String,
    },
    /// The gas has cooled until its thermal speeds are within a small factor of the mean
    /// velocity that rounding leaves (`Engine::check_not_frozen`): it would go on as a rigid
    /// body, hardly colliding.
    #[error(
        "the gas has cooled to T = {temperature:.2e} (from 1) at {collisions_per_particle:.0} collisions per particle: its thermal speeds are within 1000 times the mean velocity {drift:.1e} that rounding leaves, and it would go on as a rigid body, hardly colliding (a dissipative gas without shear has no steady state: ask for fewer collisions per particle)"
    )]
    Frozen {
        /// The temperature of the motion about the mean velocity.
        temperature: f64,
        /// The mean velocity's magnitude.
        drift: f64,
        /// Where the run stopped.
        collisions_per_particle: f64,
    },
    /// A velocity or spin became non-finite.
    #[error("particle {particle} has a non-finite velocity or spin after a collision")]
    NonFinite {
        /// The particle.
        particle: u32,
    },
    /// A snapshot does not fit the scene it is restored into.
    #[error("snapshot does not match the scene: {0}")]
    BadSnapshot(String),
}
