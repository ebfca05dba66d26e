//! Command-line interface: clap derive only. The doc comments are the help text.

use clap::{Args, Parser, Subcommand};

/// Simulate sheared dilute gases of inelastic, rough, frictional spheres and map their steady
/// state over parameter grids.
#[derive(Debug, Parser)]
#[command(name = "sweep", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one scene given by flags, without a store, and print its statistics as JSON.
    Sim(SimArgs),
    /// Measure the engine's collisions per second on the benchmark scenes against N.
    Bench(BenchArgs),
}

/// `sweep bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Scenes: reference (N, φ = 0.01, e = 0.9, β0 = 0, μ = 0.1, shear 1), elastic (φ = 0.01,
    /// e = 1, smooth, no shear), dense (elastic at φ = 0.3), a comma-separated list, or all.
    #[arg(long, default_value = "all")]
    pub scene: String,
    /// Particle counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1000usize, 8000, 64000])]
    pub n: Vec<usize>,
    /// Collisions per particle run before timing starts.
    #[arg(long, default_value_t = 50.0)]
    pub warmup: f64,
    /// Collisions per particle timed.
    #[arg(long, default_value_t = 50.0)]
    pub measure: f64,
    /// Seed of the initial states.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// A scene from flags (`sweep sim`).
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Number of spheres N (≥ 2).
    #[arg(long, default_value_t = 1000)]
    pub n: usize,
    /// Volume fraction φ, in (0, 0.74).
    #[arg(long, default_value_t = 0.01)]
    pub phi: f64,
    /// Normal coefficient of restitution e, in [0, 1].
    #[arg(long, default_value_t = 0.9)]
    pub e: f64,
    /// Sticking tangential restitution β0, in [−1, 1].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub beta0: f64,
    /// Coulomb friction μ ≥ 0, or `inf` for the constant-β model.
    #[arg(long, default_value = "inf", value_parser = parse_mu)]
    pub mu: f64,
    /// Shear rate γ ≥ 0 (0: no shear, homogeneous cooling or equilibrium).
    #[arg(long, default_value_t = 1.0)]
    pub shear: f64,
    /// Run length in collisions per particle (2 × collisions / N).
    #[arg(long, default_value_t = 2000.0)]
    pub collisions: f64,
    /// Collisions per particle discarded as transient before statistics are taken.
    #[arg(long, default_value_t = 500.0)]
    pub discard: f64,
    /// Seed of the random initial state.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Reduced moment of inertia 4I/(m d²), in (0, 2/3]; 0.4 is a solid sphere.
    #[arg(long, default_value_t = 0.4)]
    pub inertia: f64,
    /// TC-model duration: a collision within this time of a sphere's previous one is elastic.
    #[arg(long, default_value_t = 1e-6)]
    pub tc: f64,
    /// Cell edge of the neighbour grid in diameters (≥ 1); chosen for the density if absent.
    #[arg(long)]
    pub cell_size: Option<f64>,
    /// Comma-separated observables to measure, or `all` (default: all).
    #[arg(long)]
    pub observables: Option<String>,
}

/// Parses μ: a number or `inf`.
fn parse_mu(s: &str) -> Result<f64, String> {
    match s {
        "inf" | "infinity" | "Inf" => Ok(f64::INFINITY),
        _ => s
            .parse::<f64>()
            .map_err(|_| format!("expected a number ≥ 0 or inf, got {s}")),
    }
}
