//! `sweep bench`: its JSON lines (medians of rounds, events per collision by kind) checked
//! against kinetic theory, and its errors.

mod util;

use serde_json::Value;
use util::Dir;

/// `sweep bench ARGS` in a fresh directory of its own (`dir`): exit status, stdout, stderr.
fn bench(dir: &str, args: &[&str]) -> (i32, String, String) {
    let args: Vec<&str> = std::iter::once("bench")
        .chain(args.iter().copied())
        .collect();
    let run = Dir::new(dir).sweep(&args);
    (run.code.unwrap_or(-1), run.stdout, run.stderr)
}

/// Cell crossings per collision of an elastic hard-sphere gas in equilibrium, from kinetic
/// theory: a sphere crosses the planes normal to each axis at the Maxwellian flux
/// `⟨|v_a|⟩/w = √(2T/π)/w`, three axes, and collides at the Enskog frequency
/// `ν = 4 n d² g(d) √(πT)` (exact for hard spheres given the contact value, here the
/// Carnahan–Starling one); two spheres per collision give `6 √(2T/π) / (w ν)`, free of `T`.
fn crossings_per_collision(phi: f64, n_spheres: usize, cells_per_side: usize) -> f64 {
    let pi = std::f64::consts::PI;
    let n = 6.0 * phi / pi;
    let g = (1.0 - 0.5 * phi) / (1.0 - phi).powi(3);
    let box_length = (n_spheres as f64 / n).cbrt();
    let w = box_length / cells_per_side as f64;
    6.0 * (2.0 / pi).sqrt() / (w * 4.0 * n * g * pi.sqrt())
}

#[test]
fn reports_medians_of_its_rounds_and_the_crossings_of_kinetic_theory() {
    let (code, out, err) = bench(
        "bench-rounds",
        &[
            "--scene",
            "elastic,dense",
            "--n",
            "1000",
            "--warmup",
            "5",
            "--measure",
            "10",
            "--rounds",
            "3",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let rows: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2, "{out}");
    let engines: f64 = rows
        .iter()
        .map(|r| r["bytes_per_particle"].as_f64().unwrap() * 1000.0)
        .sum();
    for (row, (scene, phi)) in rows.iter().zip([("elastic", 0.01), ("dense", 0.3)]) {
        assert_eq!(row["scene"], scene);
        assert_eq!(row["rounds"], 3);
        // Three windows of 10 collisions per particle after the warm-up: 3 · 10 · 1000 / 2.
        assert_eq!(row["collisions"], 15_000.0);
        let rounds: Vec<f64> = row["collisions_per_s_rounds"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_f64().unwrap())
            .collect();
        assert_eq!(rounds.len(), 3);
        let mut sorted = rounds.clone();
        sorted.sort_by(f64::total_cmp);
        let f = |k: &str| row[k].as_f64().unwrap();
        assert_eq!(f("collisions_per_s"), sorted[1], "the median of {rounds:?}");
        assert_eq!(f("collisions_per_s_lowest"), sorted[0]);
        assert_eq!(f("collisions_per_s_highest"), sorted[2]);
        assert!(sorted[0] > 0.0 && sorted[2].is_finite());
        // No shear: no epochs, no crossings of a sheared face; every event is a collision, a
        // crossing or a stale prediction.
        let per = &row["per_collision"];
        let p = |k: &str| per[k].as_f64().unwrap();
        assert_eq!(p("epochs"), 0.0);
        assert_eq!(p("le_crossings"), 0.0);
        let events = 1.0 + p("cell_crossings") + p("stale");
        assert!((p("events") - events).abs() < 1e-9, "{per}");
        let cells = row["cells_per_side"].as_u64().unwrap() as usize;
        let theory = crossings_per_collision(phi, 1000, cells);
        let got = p("cell_crossings");
        assert!(
            (got / theory - 1.0).abs() < 0.04,
            "{scene}: {got} crossings per collision, kinetic theory {theory}"
        );
        // The process held both engines at once, and more (the program, the initial states).
        if cfg!(target_os = "linux") {
            let peak = f("process_peak_bytes");
            assert!(
                peak > engines && peak < 1e9,
                "peak {peak} bytes, engines {engines}"
            );
        }
    }
    assert!(
        !cfg!(target_os = "linux") || err.contains("peak resident memory of this process"),
        "{err}"
    );
}

#[test]
fn bad_flags_exit_2_naming_the_flag_before_anything_runs() {
    for (args, flag) in [
        (vec!["--measure", "0"], "--measure"),
        (vec!["--measure", "nan"], "--measure"),
        (vec!["--warmup", "inf"], "--warmup"),
        (vec!["--rounds", "0"], "--rounds"),
        (vec!["--n", "1000,1"], "--n"),
        // A size the scene cannot take (a box under two diameters at φ = 0.3).
        (
            vec!["--scene", "elastic,dense", "--n", "1000,2"],
            "--n (scene dense)",
        ),
        (vec!["--scene", "elastic,foo"], "--scene"),
    ] {
        let (code, out, err) = bench("bench-bad-flags", &args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_eq!(out, "", "{args:?}: no row before the error");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
    }
}
