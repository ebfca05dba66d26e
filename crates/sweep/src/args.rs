//! Command-line interface: clap derive only. The doc comments are the help text.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use granular_engine::params::is_infinity_word;

/// Seconds without a heartbeat after which `sweep run` takes a running job over
/// (`--stale-after`).
pub const DEFAULT_STALE_AFTER: f64 = 60.0;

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
    /// Check a grid file, expand it into jobs and add them to the store (idempotent).
    Plan(PlanArgs),
    /// Run the store's pending and interrupted jobs on worker threads, checkpointing as
    /// they go; resumable after Ctrl-C, kill or power loss.
    Run(RunArgs),
    /// Jobs per state per sweep, throughput and ETA.
    Status(StatusArgs),
    /// A statistic ± its standard error against a parameter, one series per combination of
    /// the other parameters that vary, replicas combined (with the error from their scatter).
    Query(QueryArgs),
    /// Draw a statistic against a parameter (like query) or jobs' curves, as SVG or PNG.
    Plot(PlotArgs),
    /// Every job with its sweeps, scene, state, attempts and results, for pandas.
    Export(ExportArgs),
    /// A first try: plan the quick sweep, run it and print Λ(μ) (plan, run, query in one).
    Demo(DemoArgs),
    /// Run one scene given by flags, without a store, and print its statistics as JSON.
    Sim(SimArgs),
    /// Measure the engine's collisions per second on the benchmark scenes against N.
    Bench(BenchArgs),
}

/// The store, shared by every subcommand that uses one.
#[derive(Debug, Clone, Args)]
pub struct DbArgs {
    /// The store file (SQLite); `sweep plan` creates it if missing.
    #[arg(long, value_name = "PATH", default_value = "sweep.db")]
    pub db: PathBuf,
}

/// `sweep plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The grid file (see docs/cli.md for its format).
    #[arg(value_name = "GRID.json")]
    pub grid: PathBuf,
    #[command(flatten)]
    pub db: DbArgs,
}

/// `sweep run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub db: DbArgs,
    /// Jobs run at once, each on its own thread [default: the number of cores].
    #[arg(long, value_name = "K", allow_hyphen_values = true, value_parser = integer)]
    pub workers: Option<i64>,
    /// Wall seconds between checkpoints of a running job (taken at the engine's next
    /// synchronisation point); 0 checkpoints at every one, inf never (but at Ctrl-C).
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 30.0,
        allow_hyphen_values = true,
        value_parser = number
    )]
    pub checkpoint_every: f64,
    /// A running job whose heartbeat is older than this many seconds belongs to a dead
    /// process and is taken over. A finite number, at least 5; keep it well above the 1 s
    /// heartbeat of every process sharing the store.
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = DEFAULT_STALE_AFTER,
        allow_hyphen_values = true,
        value_parser = number
    )]
    pub stale_after: f64,
    /// Attempts (starts, including takeovers after a crash) before a job is failed; a failed
    /// job with fewer attempts is retried, from its checkpoint.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 3,
        allow_hyphen_values = true,
        value_parser = integer
    )]
    pub max_attempts: i64,
    /// Only the jobs of this sweep (as `sweep plan` named it); by default every job of the
    /// store.
    #[arg(long, value_name = "NAME")]
    pub sweep: Option<String>,
    /// First put back every done job whose results were made by older estimators than this
    /// program's, or by estimators of no recorded version (`sweep status` counts them): their
    /// results are deleted and they run again, from the start, with the other jobs left.
    #[arg(long)]
    pub redo_older: bool,
}

/// `sweep status`.
#[derive(Debug, Args)]
pub struct StatusArgs {
    #[command(flatten)]
    pub db: DbArgs,
}

/// Output formats of `sweep query`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum QueryFormat {
    /// Aligned columns, one block per series.
    Table,
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON document.
    Json,
}

/// `sweep query`.
#[derive(Debug, Args)]
pub struct QueryArgs {
    /// The statistic, e.g. lambda, T, theta, ratio, steady.
    pub stat: String,
    /// The scene parameter on the horizontal axis, e.g. mu.
    #[arg(long, value_name = "PARAM")]
    pub by: String,
    /// Only jobs whose parameter KEY equals VALUE (repeatable: a job must match every one;
    /// e.g. --where e=0.9 --where mu=inf).
    #[arg(long = "where", value_name = "KEY=VALUE")]
    pub filters: Vec<String>,
    /// Only the jobs of this sweep.
    #[arg(long, value_name = "NAME")]
    pub sweep: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = QueryFormat::Table)]
    pub format: QueryFormat,
    #[command(flatten)]
    pub db: DbArgs,
}

/// `sweep plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A statistic (with --by), or a curve of jobs (with --job): vdf, dev, tail, gr,
    /// corr.CxCx, profile, cells, evolution.
    pub what: String,
    /// The scene parameter on the horizontal axis of a statistic (log axis for mu; mu = inf
    /// drawn at the right).
    #[arg(long, value_name = "PARAM")]
    pub by: Option<String>,
    /// The job whose curve to draw (ids as in `sweep export`); repeated, the jobs' curves
    /// drawn together, one panel a column.
    #[arg(long, value_name = "ID", allow_hyphen_values = true)]
    pub job: Vec<i64>,
    /// Only jobs whose parameter KEY equals VALUE (repeatable: a job must match every one).
    #[arg(long = "where", value_name = "KEY=VALUE")]
    pub filters: Vec<String>,
    /// Only the jobs of this sweep.
    #[arg(long, value_name = "NAME")]
    pub sweep: Option<String>,
    /// The figure file (.svg or .png).
    #[arg(short = 'o', long, value_name = "FILE.svg|FILE.png")]
    pub output: PathBuf,
    #[command(flatten)]
    pub db: DbArgs,
}

/// Output formats of `sweep export`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    /// One row per job, one column per scene field and result (`pandas.read_csv`).
    Csv,
    /// A list of job objects (`pandas.json_normalize`).
    Json,
}

/// `sweep export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t = ExportFormat::Csv)]
    pub format: ExportFormat,
    /// Only the jobs of this sweep.
    #[arg(long, value_name = "NAME")]
    pub sweep: Option<String>,
    /// With --format json: also every done job's curves (VDFs, D(x), tails, g(r),
    /// correlations, profiles, cell PDFs, evolution) and its error-against-run-time series.
    #[arg(long)]
    pub curves: bool,
    #[command(flatten)]
    pub db: DbArgs,
}

/// `sweep demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// The grid file [default: sweeps/quick.json, built into the program].
    #[arg(long, value_name = "GRID.json")]
    pub grid: Option<PathBuf>,
    /// Jobs run at once.
    #[arg(
        long,
        value_name = "K",
        default_value_t = 2,
        allow_hyphen_values = true,
        value_parser = integer
    )]
    pub workers: i64,
    #[command(flatten)]
    pub db: DbArgs,
}

/// `sweep bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Scenes: reference (N, φ = 0.01, e = 0.9, β0 = 0, μ = 0.1, shear 1), elastic (φ = 0.01,
    /// e = 1, smooth, no shear), dense (elastic at φ = 0.3), a comma-separated list, or all.
    #[arg(long, default_value = "all")]
    pub scene: String,
    /// Particle counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1000usize, 8000, 64000],
          allow_hyphen_values = true, value_parser = whole)]
    pub n: Vec<usize>,
    /// Collisions per particle run before timing starts.
    #[arg(long, default_value_t = 50.0, allow_hyphen_values = true, value_parser = number)]
    pub warmup: f64,
    /// Collisions per particle timed in each round.
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true, value_parser = number)]
    pub measure: f64,
    /// Timed rounds of every scene and N, taken in turn (one round of each, then the next):
    /// the figures are their medians, so a noisy spell of the machine spoils one round, not the
    /// figure.
    #[arg(long, default_value_t = 5, allow_hyphen_values = true, value_parser = whole)]
    pub rounds: usize,
    /// Seed of the initial states (at most 2^53).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true,
          value_parser = seed)]
    pub seed: u64,
    /// Neighbour grid under shear: auto (co-moving cells for large boxes), lab (cells fixed
    /// in the box) or comoving (cells moving with the mean flow).
    #[arg(long, default_value = "auto", value_parser = ["auto", "lab", "comoving"])]
    pub cells: String,
}

/// A scene from flags (`sweep sim`).
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Number of spheres N (≥ 2).
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true, value_parser = whole)]
    pub n: usize,
    /// Volume fraction φ, in [1e-6, 0.74), and no denser than the initial lattice of N spheres holds.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true, value_parser = number)]
    pub phi: f64,
    /// Normal coefficient of restitution e, in (0, 1].
    #[arg(long, default_value_t = 0.9, allow_hyphen_values = true, value_parser = number)]
    pub e: f64,
    /// Sticking tangential restitution β0, in [−1, 1].
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = number)]
    pub beta0: f64,
    /// Coulomb friction μ ≥ 0, or `inf` for the constant-β model.
    #[arg(long, default_value = "inf", value_parser = parse_mu, allow_hyphen_values = true)]
    pub mu: f64,
    /// Shear rate γ: 0 (no shear: homogeneous cooling or equilibrium) or in [1e-6, 1e6]. It is
    /// the unit of time (the initial temperature is (γd)²), so only 0 or not changes the physics.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true, value_parser = number)]
    pub shear: f64,
    /// Run length in collisions per particle (2 × collisions / N).
    #[arg(long, default_value_t = 2000.0, allow_hyphen_values = true, value_parser = number)]
    pub collisions: f64,
    /// Collisions per particle discarded as transient before statistics are taken [default:
    /// a quarter of --collisions, 500 at its default].
    #[arg(long, allow_hyphen_values = true, value_parser = number)]
    pub discard: Option<f64>,
    /// Seed of the random initial state (at most 2^53).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true,
          value_parser = seed)]
    pub seed: u64,
    /// Reduced moment of inertia 4I/(m d²), in [1e-6, 2/3]; 0.4 is a solid sphere.
    #[arg(long, default_value_t = 0.4, allow_hyphen_values = true, value_parser = number)]
    pub inertia: f64,
    /// TC-model duration, in units of 1/γ (without shear, of the initial thermal time): a
    /// collision within this time of a sphere's previous one is elastic and smooth (e = 1,
    /// β = −1: no spin change).
    #[arg(long, default_value_t = 1e-6, allow_hyphen_values = true, value_parser = number)]
    pub tc: f64,
    /// Cell edge of the neighbour grid in diameters (≥ 1), or `auto` (the default): chosen
    /// for the density.
    #[arg(long, value_name = "WIDTH", allow_hyphen_values = true, value_parser = cell_size)]
    pub cell_size: Option<CellSize>,
    /// Comma-separated observables to measure, or `all` (default: T, theta, ratio, lambda,
    /// kurtosis.Cx, kurtosis.Omz, collision_frequency).
    #[arg(long)]
    pub observables: Option<String>,
    /// Target standard error NAME=VALUE (repeatable, once per observable): stop at the first
    /// synchronisation point (every 100 collisions per particle) where all are reached;
    /// --collisions is the cap.
    #[arg(long = "target", value_name = "NAME=VALUE")]
    pub targets: Vec<String>,
    /// Peculiar velocities of the velocity distributions: about the imposed profile, or about
    /// the cell-wise means of Eq. 17 (cells).
    #[arg(long, default_value = "profile", value_parser = ["profile", "cells"])]
    pub vdf_reference: String,
    /// Statistics cells per side (Fig. 2 PDFs and the Eq. 17 means).
    #[arg(long, default_value_t = 8, allow_hyphen_values = true, value_parser = whole)]
    pub stat_cells: usize,
    /// Bins of the y-profiles (Fig. 3).
    #[arg(long, default_value_t = 15, allow_hyphen_values = true, value_parser = whole)]
    pub profile_bins: usize,
    /// Largest pair distance of g(r) and the velocity correlations, diameters (beyond half
    /// the box, L/2, taken as L/2).
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true, value_parser = number)]
    pub gr_rmax: f64,
    /// Shell width of g(r) and the velocity correlations, diameters: 1/k for a whole k (a
    /// shell starts at contact).
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true, value_parser = number)]
    pub gr_dr: f64,
}

/// Parses a count, a whole number (clap's own parser says "invalid digit found in string" of
/// `-1` and of `2.5`). Its range is the flag's, checked where the flag is used.
fn whole(s: &str) -> Result<usize, String> {
    parse_whole(s, usize::MAX)
}

/// Parses a whole number that may be negative, for flags whose range is checked where they
/// are used (so that `-1` and `0` get the same message).
fn integer(s: &str) -> Result<i64, String> {
    parse_whole(s, i64::MAX)
}

/// A whole number of type `T`, whose largest value is `max`; the error says which was asked.
fn parse_whole<T: std::str::FromStr + std::fmt::Display>(s: &str, max: T) -> Result<T, String> {
    s.parse::<T>().map_err(|_| {
        if s.parse::<u128>().is_ok() {
            format!("expected a whole number of at most {max}, got {s}")
        } else {
            format!("expected a whole number, got {s}")
        }
    })
}

/// Parses a seed: a whole number from 0 to 2^53 (every seed a JSON number holds exactly).
fn seed(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(v) if v <= crate::scene::MAX_SEED => Ok(v),
        _ => Err(format!("expected a whole number from 0 to 2^53, got {s}")),
    }
}

/// Parses a number (a float as Rust reads it, `inf` included; ranges are checked where it is
/// used), with a message a reader of the flag understands.
fn number(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .map_err(|_| format!("expected a number, got {s}"))
}

/// The cell width of `sweep sim --cell-size`: a number of diameters, or the engine's choice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellSize {
    /// `auto`: the engine chooses for the density.
    Auto,
    /// This many diameters.
    Width(f64),
}

impl CellSize {
    /// The scene's `cell_size`: `None` for the engine's choice.
    pub fn width(self) -> Option<f64> {
        match self {
            CellSize::Auto => None,
            CellSize::Width(w) => Some(w),
        }
    }
}

/// Parses `--cell-size`: `auto` (in any case) or a number.
fn cell_size(s: &str) -> Result<CellSize, String> {
    if s.eq_ignore_ascii_case("auto") {
        return Ok(CellSize::Auto);
    }
    s.parse::<f64>()
        .map(CellSize::Width)
        .map_err(|_| format!("expected a number of diameters or auto, got {s}"))
}

/// Parses μ: a number or `inf` ([`is_infinity_word`]); a number too large for a float is
/// refused, not taken as ∞.
fn parse_mu(s: &str) -> Result<f64, String> {
    if is_infinity_word(s) {
        return Ok(f64::INFINITY);
    }
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("expected a number ≥ 0 or inf, got {s}")),
    }
}
