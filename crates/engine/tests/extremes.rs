//! Stiff and extreme scenes run to completion with finite numbers, or say why not.

mod common;

use common::{assert_agree, min_pair_distance, run, scene, stat};

fn all_finite(r: &granular_engine::Report) -> bool {
    r.stats.iter().all(|(_, e)| e.mean.is_finite()) && r.energy_drift.is_finite()
}

/// e = 0.05 at φ = 0.3 collapses without the TC model; with it the run ends, counts how
/// often it fired, and keeps spheres apart.
#[test]
fn strongly_inelastic_dense_gas_runs_through_collapse() {
    let mut s = scene(300, 0.3, 0.05, 0.0, 0.5, 1.0);
    s.collisions = 300.0;
    s.discard = 100.0;
    s.tc = 1e-4;
    let (e, r) = run(&s);
    assert!(all_finite(&r));
    assert!(r.counters.tc_collisions > 0, "the TC model never fired");
    assert!(min_pair_distance(&e) > 1.0 - 1e-6);
    // It fired so often that the numbers are the model's: flagged, with the share.
    let fired = r.counters.tc_collisions as f64 / r.collisions as f64;
    assert!(fired > granular_engine::report::TC_FRACTION_MAX, "{fired}");
    let reason = r.steady_reason.clone().unwrap_or_default();
    assert!(
        !r.steady && reason.contains("the TC model made"),
        "{reason}"
    );
    // Without shear the gas also cools for ever: both reasons are given.
    s.shear = 0.0;
    let (_, r) = run(&s);
    let reason = r.steady_reason.clone().unwrap_or_default();
    assert!(
        reason.starts_with("no shear to feed a dissipative gas")
            && reason.contains("; and the TC model made"),
        "{reason}"
    );
}

/// The same gas without the TC model collapses (McNamara & Young): collisions come ever
/// faster among a few spheres until the clock stops, to rounding, within a synchronisation
/// interval of 50 N collisions. The run stops there with an error that names the collapse
/// and the remedy, rather than spending the rest of its collisions at one instant.
#[test]
fn inelastic_collapse_without_the_tc_model_is_named() {
    let mut s = scene(300, 0.3, 0.05, 0.0, 0.5, 1.0);
    s.collisions = 300.0;
    s.discard = 100.0;
    s.tc = 0.0;
    s.seed = 1;
    let mut e = granular_engine::Engine::new(&s).unwrap();
    let said = e.run().unwrap_err().to_string();
    assert!(
        said.contains("inelastic collapse") && said.contains("set tc > 0"),
        "{said}"
    );
    assert_eq!(e.counters().tc_collisions, 0);
    assert!(e.collisions_per_particle() < 300.0);
    // A healthy run too short for the test (it heats from T0 = 1 and samples sparsely until
    // its first synchronisation point) is told only that it has too few samples.
    let mut short = scene(200, 0.01, 0.9, 0.0, f64::INFINITY, 1.0);
    short.collisions = 60.0;
    short.discard = 15.0;
    let (_, r) = run(&short);
    let reason = r.steady_reason.as_deref().unwrap_or("");
    assert!(
        reason.contains("too few samples") && !reason.contains("collapse"),
        "reason: {reason}"
    );
}

/// At e = 0 a collision leaves its pair at rest against each other to rounding, and they
/// collide again at the same instant without end (the TC model, which makes a collision
/// elastic only within `tc` of the sphere's last one, cannot undo it). The run stops with an
/// error naming that, rather than counting ~2 × 10^6 collisions that take no time.
#[test]
fn a_collapse_that_stops_the_clock_stops_the_run_with_its_reason() {
    let mut s = scene(200, 0.01, 0.0, -1.0, 0.0, 1.0);
    s.collisions = 2000.0;
    s.discard = 100.0;
    let mut e = granular_engine::Engine::new(&s).unwrap();
    let err = e.run().unwrap_err();
    let said = err.to_string();
    assert!(
        matches!(err, granular_engine::EngineError::NoProgress { .. })
            && said.contains("took no time")
            && said.contains("use e > 0"),
        "{said}"
    );
    assert!(e.collisions_per_particle() < 2000.0);
}

/// A gas whose collisions are rare at the initial temperature (φ = 10^-4: its first sample
/// interval, one mean free time at T = 1, is ~10^3 collisions per particle of the gas once it
/// has heated) samples at its own pace from the first synchronisation point on: about one
/// sample a collision per particle after the transient, as every other gas.
#[test]
fn a_very_dilute_gas_that_heats_samples_from_the_first_synchronisation_point() {
    let mut s = scene(100, 1e-4, 0.9, 0.0, 0.1, 1.0);
    s.collisions = 400.0;
    s.discard = 100.0;
    let (_, r) = run(&s);
    let kept = r.collisions_per_particle - s.discard;
    let samples = r.counters.samples as f64;
    assert!(
        (0.7 * kept..1.3 * kept).contains(&samples),
        "{samples} samples over {kept} collisions per particle"
    );
    assert!(r.steady, "{:?}", r.steady_reason);
}

/// Nearly frictionless (μ = 1e-6): almost every collision slides, spins barely change.
#[test]
fn tiny_friction_is_nearly_smooth() {
    let mut s = scene(500, 0.01, 0.9, 0.5, 1e-6, 1.0);
    s.collisions = 600.0;
    let (_, r) = run(&s);
    assert!(all_finite(&r));
    let sliding = r.counters.sliding as f64 / r.collisions as f64;
    assert!(sliding > 0.99, "sliding fraction {sliding}");
    // The spins stay near their start (θ0 = (γd)² = 1: 1.04 here) while the sheared gas heats
    // several hundredfold (T ≈ 630), where sticking spheres share a fifth of the energy with
    // their spins (θ/(θ+T) ≈ 0.19).
    let (t, theta) = (stat(&r, "T").mean, stat(&r, "theta").mean);
    assert!(
        t > 300.0 && (theta - 1.0).abs() < 0.1,
        "T = {t}, θ = {theta}"
    );
}

/// e = 1 with β0 = ±1 under shear dissipates nothing: T grows without bound, and the run is
/// flagged not steady, with that reason, while its dimensionless statistics stay right. For
/// perfectly rough spheres (β0 = 1, μ = ∞) the collisions conserve energy and share it
/// equally between translations and spins, θ = T, so θ/(θ + T) = 1/2 (Eq. 15 at β = 1);
/// smooth spheres (β0 = −1, or μ = 0 exactly at any β0) keep their spins, and θ is not
/// measured.
#[test]
fn conservative_sheared_gas_is_flagged_not_steady() {
    for (beta0, mu) in [(1.0, f64::INFINITY), (-1.0, f64::INFINITY), (1.0, 0.0)] {
        let mut s = scene(300, 0.01, 1.0, beta0, mu, 1.0);
        s.collisions = 600.0;
        let (_, r) = run(&s);
        assert!(!r.steady, "β0 = {beta0}, μ = {mu}");
        assert!(r.energy_drift.is_finite());
        // The peculiar momentum is conserved under shear too: by the collisions, by the
        // Lees–Edwards wraps (which change v_x by γL and C not at all) and by free flight
        // (d/dt Σ C_x = −γ Σ v_y = 0), only rounding moves it.
        assert!(
            r.momentum_drift < 1e-10,
            "momentum drift {}",
            r.momentum_drift
        );
        let reason = r.steady_reason.as_deref().unwrap_or("");
        assert!(reason.contains("grows without bound"), "reason: {reason}");
        let t = stat(&r, "T").mean;
        assert!(
            t.is_finite() && t > 100.0,
            "β0 = {beta0}, μ = {mu}: T = {t}"
        );
        let lambda = stat(&r, "lambda").mean;
        assert!(lambda > 0.0 && lambda < 1.0, "Λ = {lambda}");
        let ratio = stat(&r, "ratio");
        if beta0 == 1.0 && mu == f64::INFINITY {
            assert!(
                (ratio.mean - 0.5).abs() < 3.0 * ratio.stderr + 0.01,
                "θ/(θ+T) = {} ± {}, against 1/2",
                ratio.mean,
                ratio.stderr
            );
        } else {
            assert!(ratio.mean.is_nan(), "smooth spheres' ratio {}", ratio.mean);
        }
    }
}

/// Without shear a dissipative gas cools for ever (Haff's law): however slowly its
/// temperature falls, the run is flagged not steady. This scene's T falls about fourfold over
/// the measured window, yet the half-run test alone passes it (|z| < 4: its errors come from
/// the same drifting batches).
#[test]
fn homogeneous_cooling_is_flagged_not_steady() {
    let mut s = scene(500, 0.05, 0.9, -1.0, f64::INFINITY, 0.0);
    s.collisions = 600.0;
    s.discard = 100.0;
    s.seed = 3;
    let (_, r) = run(&s);
    assert!(!r.steady);
    let reason = r.steady_reason.as_deref().unwrap_or("");
    assert!(reason.contains("cools"), "reason: {reason}");
    assert!(stat(&r, "T").mean.is_finite());
}

/// A rough, strongly dissipative gas without shear cools exponentially in its collisions
/// (here ~10^−9 per 100 collisions per particle) until its thermal speeds reach the mean
/// velocity that rounding leaves in its zero total momentum (~10^−17): from there it moves as
/// a rigid body, hardly colliding, and a run of 2000 collisions per particle would not end. It
/// stops with an error that says so, at a synchronisation point, the same from a resumption.
#[test]
fn a_gas_cooled_to_a_rigid_drift_stops_with_an_error() {
    let mut s = scene(600, 0.05, 0.8, 0.3, 0.5, 0.0);
    s.collisions = 2000.0;
    s.discard = 100.0;
    s.seed = 5;
    let mut e = granular_engine::Engine::new(&s).unwrap();
    let mut snapshots = Vec::new();
    let err = loop {
        match e.advance() {
            Ok(granular_engine::Status::Paused) => snapshots.push(e.snapshot()),
            Ok(st) => panic!("ended with {st:?} at {} cpp", e.collisions_per_particle()),
            Err(err) => break err,
        }
    };
    let text = err.to_string();
    assert!(
        matches!(err, granular_engine::EngineError::Frozen { temperature, .. } if temperature < 1e-20),
        "{text}"
    );
    assert!(text.contains("rigid body"), "{text}");
    // Well before the run's end, and where every resumption stops too.
    let at = e.collisions_per_particle();
    assert!(at <= 500.0, "{at}");
    let mut again = granular_engine::Engine::restore(snapshots[1].clone(), None).unwrap();
    let err2 = loop {
        if let Err(err) = again.advance() {
            break err;
        }
    };
    assert_eq!(err2.to_string(), text);
}

/// The end of a run is checked like a synchronisation point: smooth spheres at e = 0.5 cool
/// by Haff's law to the rounding drift between the points at 200 and 300 collisions per
/// particle, and a run asked to end at 280 stops there with the error, not with results whose
/// temperature is partly the drift. The same gas asked to end at 200 finishes.
#[test]
fn a_run_that_ends_frozen_between_synchronisation_points_stops_with_the_error() {
    let mut s = scene(1000, 0.01, 0.5, -1.0, f64::INFINITY, 0.0);
    s.discard = 100.0;
    s.seed = 21;
    s.collisions = 200.0;
    let mut e = granular_engine::Engine::new(&s).unwrap();
    e.run()
        .expect("not frozen yet at 200 collisions per particle");
    s.collisions = 280.0;
    let mut e = granular_engine::Engine::new(&s).unwrap();
    let err = e.run().expect_err("frozen by 280 collisions per particle");
    let text = err.to_string();
    assert!(
        matches!(err, granular_engine::EngineError::Frozen { collisions_per_particle, .. }
            if collisions_per_particle == 280.0),
        "{text}"
    );
}

/// μ = 0 exactly is smooth: spins never change, so nothing about them is a property of the
/// steady state (θ would be the initial θ0 with a zero error bar). θ, θ/(θ+T) and the spins'
/// distribution statistics are not measured; the translational ones are, and Λ, with spins
/// uncorrelated with the velocities, is 1/3 (Eq. 16).
#[test]
fn smooth_spheres_measure_no_spin_statistics() {
    let mut s = scene(500, 0.01, 0.9, 0.5, 0.0, 1.0);
    s.collisions = 400.0;
    s.discard = 100.0;
    s.observables = granular_engine::ObservableSet::parse_list(
        "T,theta,ratio,lambda,kurtosis.Cx,kurtosis.Omz,alpha.Omz,vdf,corr.OmzOmz,corr.CxCx",
    )
    .unwrap();
    let (_, r) = run(&s);
    for name in ["theta", "ratio", "kurtosis.Omz", "alpha.Omz"] {
        assert!(stat(&r, name).mean.is_nan(), "{name}: {:?}", stat(&r, name));
    }
    // Nor are the spins' distributions and correlations sampled.
    let vdf: Vec<&String> = r.curves["vdf"].y.keys().collect();
    assert_eq!(vdf, ["Cx", "Cy", "Cz"]);
    assert!(r.curves.contains_key("corr.CxCx") && !r.curves.contains_key("corr.OmzOmz"));
    for name in ["T", "kurtosis.Cx"] {
        assert!(
            stat(&r, name).mean.is_finite(),
            "{name}: {:?}",
            stat(&r, name)
        );
    }
    let lambda = stat(&r, "lambda");
    assert!(
        (lambda.mean - 1.0 / 3.0).abs() < 4.0 * lambda.stderr + 0.01,
        "Λ = {lambda:?}"
    );
}

/// Two spheres in a box: the smallest system runs.
#[test]
fn two_spheres_run() {
    let mut s = scene(2, 0.01, 0.9, 0.0, f64::INFINITY, 1.0);
    s.collisions = 2000.0;
    s.discard = 100.0;
    let (_, r) = run(&s);
    assert_eq!(r.collisions, 2000);
    assert!(all_finite(&r));
}

/// Out-of-range scenes are refused with the field named, never run.
#[test]
fn invalid_scenes_are_refused() {
    let mut s = scene(100, 0.01, 0.9, 0.0, 1.0, 1.0);
    s.phi = 0.8;
    let msg = granular_engine::Engine::new(&s).err().unwrap().to_string();
    assert!(msg.starts_with("phi"), "{msg}");
    let mut s = scene(2, 0.5, 0.9, 0.0, 1.0, 1.0);
    s.phi = 0.5;
    let msg = granular_engine::Engine::new(&s).err().unwrap().to_string();
    assert!(msg.contains("box"), "{msg}");
    let mut s = scene(100, 0.01, 0.9, 0.0, 1.0, 1.0);
    s.inertia = 1e-7;
    let msg = granular_engine::Engine::new(&s).err().unwrap().to_string();
    assert!(
        msg.starts_with("inertia") && msg.contains("[1e-6, 2/3]"),
        "{msg}"
    );
}

/// At the smallest inertia allowed (10^-6, where the spins are 400 times faster than a solid
/// sphere's at the same θ) a perfectly rough elastic gas (e = 1, β0 = 1: every collision
/// conserves energy) still keeps its energy to rounding.
#[test]
fn the_smallest_inertia_conserves_energy() {
    let mut s = scene(300, 0.01, 1.0, 1.0, f64::INFINITY, 0.0);
    s.inertia = granular_engine::params::MIN_INERTIA;
    s.collisions = 200.0;
    s.discard = 50.0;
    let (_, r) = run(&s);
    assert!(
        r.energy_drift.abs() < 1e-11,
        "energy drift {}",
        r.energy_drift
    );
}

/// The TC model at its default (`tc` = 10^-6) leaves the paper's numbers alone: at the most
/// dissipative point of its grids (e = 0.5, φ = 0.01, perfectly rough β0 = 1 at μ = ∞, where
/// the spins take the most), it makes fewer than 10^-4 of the collisions elastic, and T, θ
/// and Λ agree within their errors with a run whose `tc` is a thousand times smaller.
#[test]
fn the_default_tc_model_leaves_the_papers_numbers_alone() {
    let mut s = scene(1000, 0.01, 0.5, 1.0, f64::INFINITY, 1.0);
    s.collisions = 1000.0;
    s.discard = 200.0;
    assert_eq!(
        s.tc,
        granular_engine::Scene::new(2, 0.01, 1.0, -1.0, 0.0).tc
    );
    let (_, by_default) = run(&s);
    let fired = by_default.counters.tc_collisions as f64 / by_default.collisions as f64;
    assert!(
        fired < 1e-4,
        "the TC model fired on {fired} of the collisions"
    );
    let reason = by_default.steady_reason.clone().unwrap_or_default();
    assert!(!reason.contains("TC model"), "{reason}");
    s.tc *= 1e-3;
    s.seed += 1;
    let (_, smaller) = run(&s);
    let names = ["T", "theta", "lambda"];
    assert_agree(&by_default, &smaller, &names, ("at tc = 1e-6", "at 1e-9"));
}
