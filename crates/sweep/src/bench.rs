//! `sweep bench`: collisions per second of the engine on the benchmark scenes, against N.
//!
//! Each scene is first run for `--warmup` collisions per particle (the initial state is far
//! from the steady one), then timed in `--rounds` windows of `--measure` collisions per
//! particle. The windows are taken in turn over every scene and N (one window of each, then the
//! next), so that a slow spell of a shared machine falls on one window of several scenes rather
//! than on every window of one; the figures are the medians over the windows, with their
//! lowest and highest. Reported per scene and N: collisions/s, events/s, events per collision
//! by kind, and bytes per particle of the engine state and queue.

use std::io::Write;
use std::time::Instant;

use anyhow::Result;
use granular_engine::counters::Counters;
use granular_engine::{CellFrame, Engine, Scene, Status};
use serde_json::json;

use crate::args::BenchArgs;
use crate::error::UsageError;
use crate::progress::Steps;

/// The benchmark scenes, in the order of `--scene all`.
const SCENES: [&str; 3] = ["reference", "elastic", "dense"];

/// A benchmark scene by name.
pub fn scene(name: &str, n: usize) -> Result<Scene, UsageError> {
    let s = match name {
        // The reference scene of the paper's figures: sheared, inelastic, rough, frictional.
        "reference" => {
            let mut s = Scene::new(n, 0.01, 0.9, 0.0, 0.1);
            s.shear = 1.0;
            s
        }
        // Elastic smooth spheres without shear: the plain hard-sphere gas.
        "elastic" => {
            let mut s = Scene::new(n, 0.01, 1.0, -1.0, 0.0);
            s.shear = 0.0;
            s
        }
        // The same at a liquid-like density.
        "dense" => {
            let mut s = Scene::new(n, 0.3, 1.0, -1.0, 0.0);
            s.shear = 0.0;
            s
        }
        other => {
            return Err(UsageError(format!(
                "invalid value '{other}' for --scene: expected reference, elastic or dense"
            )))
        }
    };
    Ok(s)
}

/// One scene at one N: its engine, and what its timed windows measured.
struct Case {
    name: &'static str,
    n: usize,
    phi: f64,
    engine: Engine,
    /// Collisions/s and events/s of each window.
    rates: Vec<(f64, f64)>,
    /// The counters at the start of the timed windows, and the windows' summed wall time.
    first: Counters,
    wall: f64,
}

/// Collisions and events (epochs included) from counters `a` to counters `b`.
fn done(a: &Counters, b: &Counters) -> (f64, f64) {
    let collisions = (b.collisions - a.collisions) as f64;
    (
        collisions,
        (b.events - a.events + b.epochs - a.epochs) as f64,
    )
}

/// Checks every flag before anything runs, naming the flag and its value; returns each case
/// with the scene it runs, validated.
fn check(a: &BenchArgs) -> Result<Vec<(&'static str, Scene)>, UsageError> {
    let names: Vec<&'static str> = if a.scene == "all" {
        SCENES.to_vec()
    } else {
        a.scene
            .split(',')
            .map(|w| {
                SCENES.iter().copied().find(|&s| s == w).ok_or_else(|| {
                    UsageError(format!(
                        "invalid value '{w}' for --scene: expected reference, elastic, dense \
                         or all"
                    ))
                })
            })
            .collect::<Result<_, _>>()?
    };
    if let Some(n) = a.n.iter().find(|&&n| n < 2) {
        return Err(UsageError(format!(
            "invalid value '{n}' for --n: expected integers ≥ 2"
        )));
    }
    if !(a.warmup.is_finite() && a.warmup >= 0.0) {
        return Err(UsageError(format!(
            "invalid value '{}' for --warmup: expected a finite number ≥ 0",
            a.warmup
        )));
    }
    if !(a.measure.is_finite() && a.measure > 0.0) {
        return Err(UsageError(format!(
            "invalid value '{}' for --measure: expected a finite number > 0",
            a.measure
        )));
    }
    if a.rounds == 0 {
        return Err(UsageError(
            "invalid value '0' for --rounds: expected an integer ≥ 1".into(),
        ));
    }
    let mut cases = Vec::new();
    for &name in &names {
        for &n in &a.n {
            // A size the scene cannot take (a box under two diameters, more than 10^8
            // spheres, more than the dense start holds) is refused here, before any case runs.
            let mut s = scene(name, n)?;
            s.seed = a.seed;
            s.collisions = a.warmup + a.rounds as f64 * a.measure;
            s.discard = a.warmup;
            s.observables = vec![granular_engine::Observable::T];
            s.validate().map_err(|e| {
                UsageError(format!("invalid value '{n}' for --n (scene {name}): {e}"))
            })?;
            // Nor one beyond the memory left, whose allocation would abort the bench.
            if let Some(why) = crate::worker::too_large_here(&s) {
                return Err(UsageError(format!(
                    "--n {n} (scene {name}) cannot run here: {why}"
                )));
            }
            cases.push((name, s));
        }
    }
    Ok(cases)
}

/// Runs `e` until `cpp` collisions per particle (or the end of its run).
fn run_to(e: &mut Engine, n: usize, cpp: f64) -> Result<()> {
    let limit = (cpp * n as f64 / 2.0).round() as u64;
    while e.advance_to(limit)? == Status::Paused {}
    Ok(())
}

/// The median of `v` (sorted in place).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = v.len() / 2;
    if v.len() % 2 == 1 {
        v[k]
    } else {
        0.5 * (v[k - 1] + v[k])
    }
}

/// Runs the benchmark and prints one JSON line per scene and N (and a table on stderr).
pub fn run(a: &BenchArgs) -> Result<()> {
    let plan = check(a)?;
    let frame = match a.cells.as_str() {
        "lab" => CellFrame::Lab,
        "comoving" => CellFrame::Comoving,
        _ => CellFrame::Auto,
    };
    let steps = Steps::new((plan.len() * (1 + a.rounds)) as u64);
    let mut cases = Vec::new();
    for (name, s) in plan {
        let n = s.n;
        steps.start(format!("{name} N = {n}: warm-up"));
        let mut engine = Engine::new_with_frame(&s, frame).map_err(UsageError::scene)?;
        run_to(&mut engine, n, a.warmup)?;
        cases.push(Case {
            name,
            n,
            phi: s.phi,
            first: engine.counters().clone(),
            engine,
            rates: Vec::new(),
            wall: 0.0,
        });
        steps.done();
    }
    for round in 0..a.rounds {
        for c in &mut cases {
            steps.start(format!(
                "{} N = {}: round {}/{}",
                c.name,
                c.n,
                round + 1,
                a.rounds
            ));
            let before = c.engine.counters().clone();
            let end = a.warmup + (round + 1) as f64 * a.measure;
            let start = Instant::now();
            run_to(&mut c.engine, c.n, end)?;
            let wall = start.elapsed().as_secs_f64();
            let (coll, events) = done(&before, c.engine.counters());
            c.rates.push((coll / wall, events / wall));
            c.wall += wall;
            steps.done();
        }
    }
    steps.finish();
    let peak = peak_resident_bytes();
    eprintln!(
        "{:<10} {:>8} {:>12} {:>12} {:>8} {:>8} {:>8} {:>8} {:>7} {:>6} {:>13}",
        "scene",
        "N",
        "coll/s",
        "events/s",
        "cross/c",
        "stale/c",
        "epoch/c",
        "ev/c",
        "B/part",
        "cells",
        "lowest–highest"
    );
    for c in &cases {
        let (c0, c1) = (&c.first, c.engine.counters());
        let (coll, events) = done(c0, c1);
        let per = |a: u64, b: u64| (a - b) as f64 / coll;
        let mut coll_rates: Vec<f64> = c.rates.iter().map(|r| r.0).collect();
        let mut event_rates: Vec<f64> = c.rates.iter().map(|r| r.1).collect();
        let per_round = coll_rates.clone();
        let rate = median(&mut coll_rates);
        let event_rate = median(&mut event_rates);
        let (lowest, highest) = (coll_rates[0], coll_rates[coll_rates.len() - 1]);
        let bytes = c.engine.memory_bytes() as f64 / c.n as f64;
        let moving = c.engine.boundary().comoving();
        let row = json!({
            "scene": c.name, "n": c.n, "phi": c.phi,
            "collisions": coll, "wall_s": c.wall, "rounds": c.rates.len(),
            "collisions_per_s": rate,
            "collisions_per_s_lowest": lowest, "collisions_per_s_highest": highest,
            "collisions_per_s_rounds": per_round,
            "events_per_s": event_rate,
            "per_collision": {
                "events": events / coll,
                "cell_crossings": per(c1.cell_crossings, c0.cell_crossings),
                "le_crossings": per(c1.le_crossings, c0.le_crossings),
                "stale": per(c1.stale, c0.stale),
                "epochs": per(c1.epochs, c0.epochs),
            },
            "bytes_per_particle": bytes,
            "process_peak_bytes": peak,
            "comoving_cells": moving,
            "cells_per_side": c.engine.cells_per_side(),
        });
        eprintln!(
            "{:<10} {:>8} {:>12.0} {:>12.0} {:>8.2} {:>8.3} {:>8.3} {:>8.2} {:>7.0} {:>6} {:>13}",
            c.name,
            c.n,
            rate,
            event_rate,
            per(c1.cell_crossings, c0.cell_crossings),
            per(c1.stale, c0.stale),
            per(c1.epochs, c0.epochs),
            events / coll,
            bytes,
            if moving { "moving" } else { "fixed" },
            format!("{:.0}–{:.0}", lowest, highest)
        );
        writeln!(std::io::stdout(), "{row}")?;
    }
    if let Some(peak) = peak {
        // The engine's own count (B/part) is what it holds while it runs; the process also
        // held the initial states while building them, and copies for the statistics.
        let per = match cases.as_slice() {
            [one] => format!(
                ", {:.0} bytes per particle (of which the engine holds {:.0} while it runs)",
                peak as f64 / one.n as f64,
                one.engine.memory_bytes() as f64 / one.n as f64
            ),
            _ => String::new(),
        };
        eprintln!(
            "peak resident memory of this process, all scenes and N together: {:.0} MiB{per}",
            peak as f64 / 1048576.0
        );
    }
    Ok(())
}

/// The process's peak resident memory (`VmHWM` of `/proc/self/status`), where the system
/// tells it (Linux).
fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
