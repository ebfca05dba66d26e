//! `sweep sim`: one scene from flags, no store, JSON on stdout.

use std::collections::BTreeMap;
use std::io::Write;
use std::time::Instant;

use anyhow::Result;

use granular_engine::params::VdfReference;
use granular_engine::{Engine, ObservableSet, Report, Scene, Status};
use serde_json::{json, Map, Value};

use crate::args::{CellSize, SimArgs};
use crate::error::UsageError;

/// Builds the scene of the flags; a bad value is a usage error naming the flag.
pub fn scene_of(a: &SimArgs) -> Result<Scene, UsageError> {
    let observables = match &a.observables {
        Some(list) => {
            let set = ObservableSet::parse_list(list).map_err(|e| UsageError(format!("--{e}")))?;
            // As a grid's empty list: no names is not the default set.
            if set.is_empty() {
                return Err(UsageError(format!(
                    "invalid value '{list}' for --observables: expected observable names or all"
                )));
            }
            set
        }
        None => Vec::new(),
    };
    let mut targets = BTreeMap::new();
    for t in &a.targets {
        let (name, value) = t.split_once('=').ok_or_else(|| {
            UsageError(format!(
                "invalid value '{t}' for --target: expected NAME=VALUE"
            ))
        })?;
        let v: f64 = value.parse().map_err(|_| {
            UsageError(format!(
                "invalid value '{t}' for --target: {value} is not a number"
            ))
        })?;
        if granular_engine::Observable::from_name(name).is_err() {
            return Err(UsageError(format!(
                "invalid value '{t}' for --target: unknown observable \"{name}\" (targets: {})",
                granular_engine::Observable::target_names().join(", ")
            )));
        }
        if targets.insert(name.to_string(), v).is_some() {
            // As a grid file refuses a repeated key: which one was meant is not ours to pick.
            return Err(UsageError(format!(
                "invalid value '{t}' for --target: {name} has a target already"
            )));
        }
    }
    let vdf_reference = if a.vdf_reference == "cells" {
        VdfReference::Cells
    } else {
        VdfReference::Profile
    };
    let scene = Scene {
        n: a.n,
        phi: a.phi,
        e: a.e,
        beta0: a.beta0,
        mu: a.mu,
        shear: a.shear,
        inertia: a.inertia,
        collisions: a.collisions,
        discard: a.discard.unwrap_or(a.collisions / 4.0),
        seed: a.seed,
        tc: a.tc,
        cell_size: a.cell_size.and_then(CellSize::width),
        observables,
        targets,
        vdf_reference,
        stat_cells: a.stat_cells,
        profile_bins: a.profile_bins,
        gr_rmax: a.gr_rmax,
        gr_dr: a.gr_dr,
        // No `..` default: a new scene field does not compile here until it has a flag.
    };
    scene.validate_new().map_err(UsageError::scene)?;
    Ok(scene)
}

/// Every scalar estimate of a report as `{name: {mean, stderr, blocks}}`.
pub fn stats_json(r: &Report) -> Value {
    let mut stats = Map::new();
    for (name, est) in &r.stats {
        stats.insert(
            name.clone(),
            json!({"mean": est.mean, "stderr": est.stderr, "blocks": est.blocks}),
        );
    }
    Value::Object(stats)
}

/// Runs the scene and prints its JSON report.
pub fn run(a: &SimArgs) -> Result<()> {
    let mut scene = scene_of(a)?;
    // The observables echoed as a stored job spells them (the default set named, a target's
    // observable added): the same set the engine measures.
    crate::scene::canonicalise(&mut scene);
    if let Some(why) = crate::worker::too_large_here(&scene) {
        anyhow::bail!("the scene cannot run here: {why}");
    }
    let start = Instant::now();
    let mut engine = Engine::new(&scene).map_err(UsageError::scene)?;
    // The error-against-run-time series: every estimate at every synchronisation point, and
    // at the end (as `sweep run` stores it).
    let mut series = Vec::new();
    loop {
        let status = engine.advance()?;
        let r = engine.report();
        series.push(json!({
            "collisions_per_particle": r.collisions_per_particle,
            "wall_s": start.elapsed().as_secs_f64(),
            "stats": stats_json(&r),
            "conservation": conservation_json(&r),
        }));
        if status != Status::Paused {
            break;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let mut out = report_json(&scene, &engine.report(), wall);
    out["series"] = Value::Array(series);
    // A closed pipe ends the command quietly (`main`), as for the other commands.
    writeln!(std::io::stdout(), "{}", serde_json::to_string_pretty(&out)?)?;
    Ok(())
}

/// The JSON of a run: scene, run, stats, conservation.
pub fn report_json(scene: &Scene, r: &Report, wall_s: f64) -> Value {
    let stats = stats_json(r);
    json!({
        "scene": scene,
        "run": {
            "collisions_per_particle": r.collisions_per_particle,
            "collisions": r.collisions,
            "events": r.events,
            "wall_s": wall_s,
            "collisions_per_s": r.collisions as f64 / wall_s.max(1e-9),
            "steady": r.steady,
            "steady_reason": r.steady_reason,
            "drift_z": r.drift_z,
            "tc_collisions": r.counters.tc_collisions,
            "time": r.time,
            "cells_per_side": r.cells_per_side,
            "counters": r.counters,
            "stopped_by_target": r.stopped_by_target,
        },
        "stats": stats,
        "curves": r.curves,
        "conservation": conservation_json(r),
    })
}

/// The conservation checks of a report.
fn conservation_json(r: &Report) -> Value {
    json!({"energy_drift": r.energy_drift, "momentum_drift": r.momentum_drift})
}
