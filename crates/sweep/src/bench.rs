//! `sweep bench`: collisions per second of the engine on the benchmark scenes, against N.
//!
//! Each scene is first run for `--warmup` collisions per particle (the initial state is far
//! from the steady one), then timed over `--measure` collisions per particle. Reported per
//! scene and N: collisions/s, events/s, events per collision by kind, and bytes per particle
//! of the engine state and queue.

use std::time::Instant;

use anyhow::Result;
use granular_engine::{CellFrame, Engine, Scene, Status};
use serde_json::json;

use crate::args::BenchArgs;
use crate::error::UsageError;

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

/// Runs the benchmark and prints one JSON line per scene and N (and a table on stderr).
pub fn run(a: &BenchArgs) -> Result<()> {
    let names: Vec<&str> = if a.scene == "all" {
        vec!["reference", "elastic", "dense"]
    } else {
        a.scene.split(',').collect()
    };
    eprintln!(
        "{:<10} {:>8} {:>12} {:>12} {:>8} {:>8} {:>8} {:>8} {:>7} {:>6}",
        "scene",
        "N",
        "coll/s",
        "events/s",
        "cross/c",
        "stale/c",
        "epoch/c",
        "ev/c",
        "B/part",
        "cells"
    );
    for name in names {
        for &n in &a.n {
            let mut s = scene(name, n)?;
            s.seed = a.seed;
            s.collisions = a.warmup + a.measure;
            s.discard = a.warmup;
            s.observables = vec![granular_engine::Observable::T];
            s.validate().map_err(UsageError::scene)?;
            let frame = match a.cells.as_str() {
                "lab" => CellFrame::Lab,
                "comoving" => CellFrame::Comoving,
                _ => CellFrame::Auto,
            };
            let mut e = Engine::new_with_frame(&s, frame).map_err(UsageError::scene)?;
            let warm = (a.warmup * n as f64 / 2.0) as u64;
            while e.advance_to(warm)? == Status::Paused {}
            let c0 = e.counters().clone();
            let start = Instant::now();
            e.run()?;
            let wall = start.elapsed().as_secs_f64();
            let c1 = e.counters();
            let coll = (c1.collisions - c0.collisions) as f64;
            let events = (c1.events - c0.events + c1.epochs - c0.epochs) as f64;
            let per = |a: u64, b: u64| (a - b) as f64 / coll;
            let row = json!({
                "scene": name, "n": n, "phi": s.phi,
                "collisions": coll, "wall_s": wall,
                "collisions_per_s": coll / wall, "events_per_s": events / wall,
                "per_collision": {
                    "events": events / coll,
                    "cell_crossings": per(c1.cell_crossings, c0.cell_crossings),
                    "le_crossings": per(c1.le_crossings, c0.le_crossings),
                    "stale": per(c1.stale, c0.stale),
                    "epochs": per(c1.epochs, c0.epochs),
                },
                "bytes_per_particle": e.memory_bytes() as f64 / n as f64,
                "comoving_cells": e.boundary().comoving(),
                "cells_per_side": e.cells_per_side(),
            });
            eprintln!(
                "{:<10} {:>8} {:>12.0} {:>12.0} {:>8.2} {:>8.3} {:>8.3} {:>8.2} {:>7.0} {:>6}",
                name,
                n,
                coll / wall,
                events / wall,
                per(c1.cell_crossings, c0.cell_crossings),
                per(c1.stale, c0.stale),
                per(c1.epochs, c0.epochs),
                events / coll,
                e.memory_bytes() as f64 / n as f64,
                if e.boundary().comoving() {
                    "moving"
                } else {
                    "fixed"
                }
            );
            println!("{row}");
        }
    }
    Ok(())
}
