//! Uniform shear flow: the temperature ratio against kinetic theory (paper Eq. 15), the
//! Lees–Edwards profile, no lost or overlapping spheres, and independence of the cell size.

mod common;

use common::{
    assert_agree, close, min_pair_distance, min_pair_distance_own_image, run, scene, stat,
};
use granular_engine::observables::theory::temperature_ratio_eq15 as eq15;
use granular_engine::observables::Observable;
use granular_engine::{Engine, Status};

#[test]
fn temperature_ratio_follows_eq15_at_e_1() {
    for beta in [-0.5, 0.0, 0.5] {
        let mut s = scene(500, 0.01, 1.0, beta, f64::INFINITY, 1.0);
        s.collisions = 1500.0;
        s.discard = 500.0;
        let (_, r) = run(&s);
        let ratio = stat(&r, "ratio");
        let theory = eq15(beta, 0.4);
        assert!(
            close(ratio.mean, theory, ratio.stderr, 3.0, 0.04),
            "β {beta}: {} ± {} vs Eq. 15 {theory}",
            ratio.mean,
            ratio.stderr
        );
        assert!(r.steady, "β {beta}: {:?}", r.steady_reason);
    }
}

/// Energy balance of the steady shear flow: the work of the shear on the peculiar motion,
/// `−γ P_xy` per unit volume and time, is what the collisions dissipate. The two come from
/// separate measurements (the kinetic and collisional stress, and the loss of each collision),
/// so a wrong factor or sign in either, or energy gained or lost at the Lees–Edwards faces,
/// breaks it; at φ = 0.1 the collisional stress is a large part of `P_xy`. What a run's
/// window leaves unbalanced is the change of the gas's energy over it, a few per cent of the
/// energy against ~10² times the energy dissipated: measured within 0.1%, where 10% less
/// collisional stress is 2.4% off at φ = 0.1 (docs/observables.md).
#[test]
fn shear_work_is_dissipated_by_the_collisions() {
    for (phi, e, beta0, mu, gamma) in [
        (0.01, 0.9, 0.0, 0.1, 1.0),
        (0.1, 0.7, -1.0, 0.0, 0.5),
        (0.05, 0.5, 0.5, f64::INFINITY, 2.0),
    ] {
        let mut s = scene(500, phi, e, beta0, mu, gamma);
        s.collisions = 800.0;
        s.discard = 300.0;
        s.observables =
            granular_engine::ObservableSet::parse_list("T,pressure.xy,dissipation_rate").unwrap();
        let (_, r) = run(&s);
        let (pxy, loss) = (stat(&r, "pressure.xy"), stat(&r, "dissipation_rate"));
        let work = -gamma * pxy.mean;
        assert!(
            (work / loss.mean - 1.0).abs() < 0.005,
            "φ {phi}, e {e}, β0 {beta0}, μ {mu}, γ {gamma}: −γ P_xy = {work}, dissipation {} ± {}",
            loss.mean,
            loss.stderr
        );
    }
}

/// The mean streamwise velocity, binned in y over many snapshots, is γ(y − L/2).
#[test]
fn streamwise_profile_is_linear_with_the_shear_rate() {
    let gamma = 0.7;
    let mut s = scene(1000, 0.02, 0.8, 0.0, 0.5, gamma);
    s.collisions = 1500.0;
    let mut e = Engine::new(&s).unwrap();
    let bins = 10;
    let l = e.box_length();
    let (mut sum, mut cnt) = (vec![0.0; bins], vec![0usize; bins]);
    while e.advance().unwrap() == Status::Paused {
        if e.collisions_per_particle() < 300.0 {
            continue;
        }
        for (r, v) in e.positions().iter().zip(e.velocities()) {
            let b = ((r[1] / l * bins as f64) as usize).min(bins - 1);
            sum[b] += v[0];
            cnt[b] += 1;
        }
    }
    // Least-squares slope of u_x(y).
    let ys: Vec<f64> = (0..bins)
        .map(|b| (b as f64 + 0.5) * l / bins as f64)
        .collect();
    let us: Vec<f64> = (0..bins).map(|b| sum[b] / cnt[b] as f64).collect();
    let ym = ys.iter().sum::<f64>() / bins as f64;
    let um = us.iter().sum::<f64>() / bins as f64;
    let slope = ys
        .iter()
        .zip(&us)
        .map(|(y, u)| (y - ym) * (u - um))
        .sum::<f64>()
        / ys.iter().map(|y| (y - ym).powi(2)).sum::<f64>();
    assert!(
        (slope / gamma - 1.0).abs() < 0.05,
        "slope {slope} vs γ {gamma}"
    );
    assert!(um.abs() < 0.05 * gamma * l, "mean flow {um}");
}

/// A long sheared run keeps every sphere inside the box and none overlapping, checked at
/// every synchronisation point, for the automatic cells and for unit cells (more spheres in the
/// rows next to the sheared faces, more epoch events).
#[test]
fn long_sheared_run_loses_and_overlaps_nothing() {
    for cell_size in [None, Some(1.0)] {
        let mut s = scene(400, 0.2, 0.7, 0.4, 0.3, 1.0);
        s.collisions = 3000.0;
        s.cell_size = cell_size;
        let mut e = Engine::new(&s).unwrap();
        let l = e.box_length();
        loop {
            let status = e.advance().unwrap();
            for p in e.positions() {
                assert!(
                    p.iter().all(|&x| x > -1e-9 && x < l + 1e-9),
                    "{p:?} outside [0, {l}]"
                );
            }
            let d = min_pair_distance(&e);
            assert!(
                d > 1.0 - 1e-9,
                "closest pair at {d} after {} collisions per particle",
                e.collisions_per_particle()
            );
            // The same closest pair with the sheared images worked out from the clock alone
            // (a wrong offset in the engine would hide an overlap from the check above).
            let own = min_pair_distance_own_image(&e);
            assert!(
                (own - d).abs() < 1e-9,
                "{own} against the engine's images' {d}"
            );
            if status == Status::Finished {
                break;
            }
        }
        let r = e.report();
        assert_eq!(e.positions().len(), 400);
        assert!(r.counters.le_crossings > 1000 && r.counters.epochs > 100);
    }
}

/// The neighbour grid is bookkeeping: unit cells and cells three diameters wide give the
/// same physics within the errors.
#[test]
fn results_do_not_depend_on_the_cell_size() {
    let base = {
        let mut s = scene(800, 0.01, 0.9, 0.0, 0.1, 1.0);
        s.collisions = 1200.0;
        s.discard = 400.0;
        s.cell_size = Some(3.0);
        s
    };
    // Another seed: two independent samples, whose errors add as assumed below (one start for
    // both would correlate them).
    let mut unit = base.clone();
    unit.cell_size = Some(1.0);
    unit.seed += 1;
    let (ea, a) = run(&base);
    let (eb, b) = run(&unit);
    assert!(eb.cells_per_side() > 2 * ea.cells_per_side());
    let names = ["T", "ratio", "lambda", "collision_frequency"];
    assert_agree(&a, &b, &names, ("with cells of 3 d", "of 1 d"));
}

/// Hard spheres have no time scale of their own, so the shear rate is only the unit of time:
/// a scene at γ is the scene at γ = 1 with every time divided by γ and every speed multiplied
/// by it (dimensional analysis; the initial temperatures are (γd)² and `tc` is in units of
/// 1/γ). At rates that are powers of two every such scaling is exact in binary floating point,
/// so the runs must agree bit for bit: the same events, and T/γ², θ/γ², θ/(θ+T), Λ, −P_xy/γ²
/// and the collision frequency over γ the same to the last bit. At γ = 3 rounding makes the
/// trajectory part, and the steady state must agree within its errors.
#[test]
fn the_shear_rate_is_only_the_unit_of_time() {
    let at = |gamma: f64| {
        let mut s = scene(300, 0.02, 0.7, 0.3, 0.5, gamma);
        s.collisions = 600.0;
        s.discard = 200.0;
        s.observables = [
            "T",
            "theta",
            "ratio",
            "lambda",
            "pressure.xy",
            "collision_frequency",
        ]
        .iter()
        .map(|n| Observable::from_name(n).unwrap())
        .collect();
        let (e, r) = run(&s);
        let c = e.counters();
        let events = (c.collisions, c.events, c.cell_crossings, c.stale, c.sliding);
        // Each statistic in the units of γ = 1: its scaling with γ, by its dimension.
        let scaled: Vec<(f64, f64)> = [
            ("T", 2),
            ("theta", 2),
            ("ratio", 0),
            ("lambda", 0),
            ("pressure.xy", 2),
            ("collision_frequency", 1),
        ]
        .iter()
        .map(|&(name, power)| {
            let x = stat(&r, name);
            let unit = gamma.powi(power);
            (x.mean / unit, x.stderr / unit)
        })
        .collect();
        (events, scaled, r.steady)
    };
    let (events, unit, steady) = at(1.0);
    assert!(steady);
    for gamma in [1024.0, 1.0 / 1024.0] {
        let (ev, scaled, _) = at(gamma);
        assert_eq!(ev, events, "γ {gamma}: other events");
        for (a, b) in scaled.iter().zip(&unit) {
            assert_eq!(
                a.0.to_bits(),
                b.0.to_bits(),
                "γ {gamma}: {} against {}",
                a.0,
                b.0
            );
        }
    }
    let (_, scaled, steady) = at(3.0);
    assert!(steady);
    for (i, (a, b)) in scaled.iter().zip(&unit).enumerate() {
        let sigma = (a.1 * a.1 + b.1 * b.1).sqrt();
        assert!(
            close(a.0, b.0, sigma, 4.0, 1e-9),
            "statistic {i}: {} ± {} at γ = 3 against {} ± {} at γ = 1",
            a.0,
            a.1,
            b.0,
            b.1
        );
    }
}
