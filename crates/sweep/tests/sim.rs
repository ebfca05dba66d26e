//! `sweep sim`: the JSON interface of one scene from flags, its errors, and reproducibility.

use std::process::Command;

use serde_json::Value;

fn sim(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sweep"))
        .arg("sim")
        .args(args)
        .output()
        .expect("run sweep sim");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const SMALL: &[&str] = &[
    "--n",
    "60",
    "--phi",
    "0.02",
    "--e",
    "0.9",
    "--beta0",
    "0",
    "--mu",
    "0.1",
    "--collisions",
    "300",
    "--discard",
    "100",
    "--seed",
    "7",
];

/// Everything but the wall-clock fields.
fn without_wall(mut v: Value) -> Value {
    let run = v["run"].as_object_mut().unwrap();
    run.remove("wall_s");
    run.remove("collisions_per_s");
    for p in v["series"].as_array_mut().unwrap() {
        p.as_object_mut().unwrap().remove("wall_s");
    }
    v
}

#[test]
fn prints_the_documented_json_and_repeats_itself() {
    let (code, out, err) = sim(SMALL);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    for key in ["scene", "run", "stats", "conservation", "curves", "series"] {
        assert!(v.get(key).is_some(), "no {key}");
    }
    for key in [
        "collisions_per_particle",
        "collisions",
        "events",
        "wall_s",
        "collisions_per_s",
        "steady",
        "tc_collisions",
    ] {
        assert!(v["run"].get(key).is_some(), "no run.{key}");
    }
    assert_eq!(v["run"]["collisions"], 60 * 300 / 2);
    for stat in [
        "T",
        "theta",
        "ratio",
        "lambda",
        "kurtosis.Cx",
        "kurtosis.Omz",
        "collision_frequency",
    ] {
        let s = &v["stats"][stat];
        assert!(
            s["mean"].is_f64() && s["stderr"].is_f64() && s["blocks"].is_u64(),
            "{stat}: {s}"
        );
    }
    assert_eq!(v["scene"]["mu"], 0.1);
    // The scene echoes the set it measured, the default one spelled out.
    let echoed: Vec<&str> = v["scene"]["observables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o.as_str().unwrap())
        .collect();
    let mut measured: Vec<&str> = v["stats"]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    measured.sort();
    let mut sorted = echoed.clone();
    sorted.sort();
    assert_eq!(sorted, measured, "{}", v["scene"]);
    let (_, again, _) = sim(SMALL);
    assert_eq!(
        without_wall(v),
        without_wall(serde_json::from_str(&again).unwrap())
    );
}

#[test]
fn infinite_friction_and_all_observables() {
    let mut args = SMALL.to_vec();
    args[9] = "inf";
    args.extend(["--observables", "all"]);
    let (code, out, err) = sim(&args);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["scene"]["mu"], "inf");
    for curve in [
        "vdf",
        "dev",
        "tail",
        "cells",
        "profile",
        "gr",
        "corr.CxCx",
        "corr.OmzOmz",
        "evolution",
    ] {
        let c = &v["curves"][curve];
        assert!(
            c["x"].as_array().is_some_and(|x| !x.is_empty()),
            "curve {curve}"
        );
    }
    for stat in [
        "alpha.Cx",
        "delta.Omz",
        "pressure.xy",
        "viscosity",
        "N1",
        "dissipation_rate",
        "sliding_fraction",
    ] {
        assert!(v["stats"].get(stat).is_some(), "no {stat}");
    }
    assert!(v["series"].as_array().is_some_and(|s| s.len() >= 2));
    // The series ends at the end of the run, with the run's own estimates (as `sweep run`
    // stores it).
    let last = v["series"].as_array().unwrap().last().unwrap();
    assert_eq!(
        last["collisions_per_particle"],
        v["run"]["collisions_per_particle"]
    );
    assert_eq!(last["stats"], v["stats"]);
}

#[test]
fn bad_flags_name_the_flag_and_exit_2() {
    for (args, needle) in [
        (vec!["--e", "1.1"], "--e"),
        (vec!["--beta0", "-1.5"], "--beta0"),
        (vec!["--phi", "0.74"], "--phi"),
        (vec!["--n", "1"], "--n"),
        (vec!["--mu", "-1"], "--mu"),
        (vec!["--mu", "abc"], "--mu"),
        (vec!["--mu", "1e999"], "--mu"),
        (vec!["--observables", "foo"], "--observables"),
        (vec!["--target", "lambda"], "--target"),
        (vec!["--n", "-5"], "expected a whole number, got -5"),
        (
            vec!["--stat-cells", "2.5"],
            "expected a whole number, got 2.5",
        ),
        (
            vec!["--seed", "-1"],
            "expected a whole number from 0 to 2^53, got -1",
        ),
        // A discard given is checked against the run length; left out, it is a quarter of it.
        (vec!["--collisions", "20", "--discard", "30"], "--discard"),
    ] {
        let (code, out, err) = sim(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?} printed {out}");
        let first = err.lines().next().unwrap_or("");
        assert!(
            first.starts_with("error:") && first.contains(needle),
            "{args:?}: {err}"
        );
    }
}

/// Every scene field has a flag, and a flag left out is the engine's default: the scene
/// `sim` runs, with only what the engine requires given, is the engine's default scene.
#[test]
fn every_scene_field_has_a_flag_whose_default_is_the_engines() {
    let (code, out, err) = sim(&["--collisions", "20", "--discard", "5"]);
    assert_eq!(code, 0, "{err}");
    let ran: Value = serde_json::from_str::<Value>(&out).unwrap()["scene"].clone();
    let mut engine = granular_engine::Scene::new(1000, 0.01, 0.9, 0.0, f64::INFINITY);
    engine.collisions = 20.0;
    engine.discard = 5.0;
    // Echoed with its default observables spelled out, as a stored job's scene.
    engine.observables = granular_engine::Observable::DEFAULT.to_vec();
    let engine = serde_json::to_value(&engine).unwrap();
    assert_eq!(ran, engine);
    // Without --discard, a quarter of the run is discarded, whatever its length.
    for (collisions, discard) in [("20", 5.0), ("2000", 500.0)] {
        let (code, out, err) = sim(&["--n", "100", "--collisions", collisions]);
        assert_eq!(code, 0, "{err}");
        let scene: Value = serde_json::from_str::<Value>(&out).unwrap()["scene"].clone();
        assert_eq!(scene["discard"].as_f64(), Some(discard), "{collisions}");
    }
    for (flag, field, value) in [
        ("--profile-bins", "profile_bins", "7"),
        ("--gr-rmax", "gr_rmax", "3"),
        ("--gr-dr", "gr_dr", "0.1"),
        ("--stat-cells", "stat_cells", "4"),
    ] {
        let (code, out, err) = sim(&["--collisions", "20", "--discard", "5", flag, value]);
        assert_eq!(code, 0, "{flag}: {err}");
        let scene: Value = serde_json::from_str::<Value>(&out).unwrap()["scene"].clone();
        assert_eq!(
            scene[field].to_string().trim_end_matches(".0"),
            value,
            "{flag}"
        );
    }
}

/// The energy drift against run time (the series' `conservation`): without shear, an elastic
/// gas of smooth or perfectly rough spheres keeps its kinetic energy to rounding at every
/// synchronisation point, and an inelastic one only ever loses energy, so its drift falls at
/// every point (towards about −1/2 for smooth spheres, whose spins keep what they start
/// with, about half). The total momentum is conserved by every collision, dissipative or not.
#[test]
fn the_series_give_the_energy_and_momentum_drift_against_run_time() {
    let base = [
        "--n",
        "200",
        "--phi",
        "0.05",
        "--shear",
        "0",
        "--collisions",
        "400",
        "--seed",
        "3",
    ];
    let drifts = |extra: &[&str]| -> Vec<(f64, f64)> {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let (code, out, err) = sim(&args);
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        let pair = |c: &Value| {
            (
                c["energy_drift"].as_f64().unwrap(),
                c["momentum_drift"].as_f64().unwrap(),
            )
        };
        // One point every 100 collisions per particle, the last the end's report.
        let points: Vec<(f64, f64)> = v["series"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| pair(&p["conservation"]))
            .collect();
        assert_eq!(points.len(), 4, "{out}");
        assert_eq!(points[3], pair(&v["conservation"]), "{out}");
        points
    };
    // Smooth, and perfectly rough (whose collisions trade energy between translation and
    // spin but lose none).
    for extra in [&["--beta0", "-1"][..], &["--beta0", "1", "--mu", "inf"]] {
        let args: Vec<&str> = ["--e", "1"].iter().chain(extra).copied().collect();
        for (energy, momentum) in drifts(&args) {
            assert!(
                energy.abs() < 1e-12,
                "{extra:?}: elastic energy drift {energy}"
            );
            assert!(momentum < 1e-12, "{extra:?}: momentum drift {momentum}");
        }
    }
    let cooling = drifts(&["--e", "0.99", "--beta0", "-1"]);
    let mut last = 0.0;
    for &(energy, momentum) in &cooling {
        assert!(
            energy < last && energy > -1.0,
            "energy drift {energy} after {last}"
        );
        assert!(momentum < 1e-12, "momentum drift {momentum}");
        last = energy;
    }
    assert!(last < -0.3, "the gas lost only {last} of its energy");
}

#[test]
fn cell_size_auto_is_the_engines_choice() {
    let run = |extra: &[&str]| {
        let mut args = SMALL.to_vec();
        args.extend_from_slice(extra);
        let (code, out, err) = sim(&args);
        assert_eq!(code, 0, "{err}");
        without_wall(serde_json::from_str(&out).unwrap())
    };
    let chosen = run(&[]);
    assert_eq!(run(&["--cell-size", "auto"]), chosen);
    assert_eq!(run(&["--cell-size", "Auto"]), chosen);
    // A width of its own is another grid (L = 11.62 here: 3 cells of 3.87).
    let given = run(&["--cell-size", "3.5"]);
    assert_eq!(given["run"]["cells_per_side"], 3);
    assert_ne!(chosen["run"]["cells_per_side"], 3);
}
