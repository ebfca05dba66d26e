//! Event-driven molecular dynamics of inelastic, rough, frictional hard spheres under
//! Lees–Edwards uniform shear: the engine of granular-sweep.
//!
//! The physics is that of Gayen & Alam, Phys. Rev. E 84, 021304 (2011): Walton's collision
//! model with normal restitution `e`, sticking tangential restitution `β0` and Coulomb friction
//! `μ` ([`collision`]), in a cubic box under uniform shear ([`boundary`]), simulated event by
//! event ([`sim`]) and measured in the steady state ([`observables`], [`stats`]).
//!
//! ```
//! use granular_engine::{Engine, Scene};
//! let mut scene = Scene::new(64, 0.05, 0.9, 0.0, 0.5);
//! scene.collisions = 50.0;
//! scene.discard = 10.0;
//! let mut engine = Engine::new(&scene).unwrap();
//! engine.run().unwrap();
//! let report = engine.report();
//! assert_eq!(report.collisions, 64 * 25);
//! ```
//!
//! The engine does no input or output: scenes come in as values, results go out as values.
#![warn(missing_docs)]

pub mod boundary;
pub mod cells;
pub mod collision;
pub mod counters;
pub mod error;
mod hint;
pub mod init;
pub mod observables;
pub mod params;
pub mod particles;
pub mod predict;
pub mod queue;
pub mod report;
mod sampling;
pub mod sim;
pub mod snapshot;
pub mod stats;
pub mod vec3;

pub use error::{EngineError, SceneError};
pub use observables::{Observable, ObservableSet};
pub use params::Scene;
pub use report::{Report, RESULTS_VERSION};
pub use sim::{CellFrame, Engine, Status};
pub use snapshot::{Snapshot, FORMAT_VERSION};
pub use stats::Estimate;
