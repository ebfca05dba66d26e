//! The homogeneous cooling state (no shear, e < 1). Smooth spheres follow Haff's law,
//! `T(t) = T0 / (1 + t/τ)²` with `1/τ = (1 − e²) ν0 / 6` and `ν0 = 4 n d² g(d) √(π T0/m)` the
//! Enskog collision frequency at the initial temperature (Haff 1983; Brilliantov & Pöschel,
//! Kinetic Theory of Granular Gases, ch. 5, to first order in the Sonine correction).
//! Perfectly rough ones follow the cooling of translations and spins of Huthmann & Zippelius
//! (below).

mod common;

use common::{run, scene};
use granular_engine::sim::enskog_collision_frequency;
use granular_engine::ObservableSet;

#[test]
fn homogeneous_cooling_follows_haffs_law() {
    let (e, phi) = (0.95, 0.05);
    let mut s = scene(2000, phi, e, -1.0, 0.0, 0.0);
    s.collisions = 60.0;
    s.discard = 0.0;
    s.observables = ObservableSet::parse_list("T,evolution").unwrap();
    let (_, r) = run(&s);
    let evo = &r.curves["evolution"];
    let (time, temp) = (&evo.y["time"], &evo.y["T"]);
    // Haff's law is self-similar: start it at the first sample (t1, T1).
    let (t1, t0) = (time[0], temp[0]);
    let nu0 = enskog_collision_frequency(phi, t0);
    let tau = 6.0 / ((1.0 - e * e) * nu0);
    // By the end T has fallen to about a third of T0; compare all along the way.
    assert!(
        temp.last().unwrap() / t0 < 0.5,
        "cooled only to {}",
        temp.last().unwrap() / t0
    );
    for (t, tk) in time.iter().zip(temp) {
        let haff = t0 / (1.0 + (t - t1) / tau).powi(2);
        assert!(
            (tk / haff - 1.0).abs() < 0.04,
            "t = {t}: T = {tk}, Haff {haff}"
        );
    }
}

/// Haff's law as a rate: `1/√T` grows linearly in time with slope `(1 − e²) ν0 / (6 √T0)`.
/// The slope of a least-squares line through each run's `evolution`, over four seeds, against
/// that within 3 standard errors of the seeds' mean and 0.5% (the first Sonine correction,
/// `1 + 3a₂/16` with `a₂ ≈ −0.01` at e = 0.95, moves it by 0.2%, and Carnahan–Starling's
/// contact value at φ = 0.05 is good to ~0.1%).
#[test]
fn the_cooling_rate_is_haffs() {
    let (e, phi) = (0.95, 0.05);
    let ratios: Vec<f64> = (0..4)
        .map(|seed| {
            let mut s = scene(2000, phi, e, -1.0, 0.0, 0.0);
            s.collisions = 60.0;
            s.discard = 0.0;
            s.seed = 20 + seed;
            s.observables = ObservableSet::parse_list("T,evolution").unwrap();
            let (_, r) = run(&s);
            let evo = &r.curves["evolution"];
            let (time, temp) = (&evo.y["time"], &evo.y["T"]);
            let y: Vec<f64> = temp.iter().map(|t| 1.0 / t.sqrt()).collect();
            let k = time.len() as f64;
            let (mt, my) = (time.iter().sum::<f64>() / k, y.iter().sum::<f64>() / k);
            let sxy: f64 = time.iter().zip(&y).map(|(t, y)| (t - mt) * (y - my)).sum();
            let sxx: f64 = time.iter().map(|t| (t - mt).powi(2)).sum();
            // The line's value at the first sample is 1/√T0 of the law started there.
            let t0_fit = 1.0 / (my + sxy / sxx * (time[0] - mt)).powi(2);
            let nu0 = enskog_collision_frequency(phi, t0_fit);
            (sxy / sxx) / ((1.0 - e * e) * nu0 / (6.0 * t0_fit.sqrt()))
        })
        .collect();
    let m = ratios.iter().sum::<f64>() / 4.0;
    let se = (ratios.iter().map(|r| (r - m).powi(2)).sum::<f64>() / 3.0 / 4.0).sqrt();
    assert!(
        (m - 1.0).abs() < 3.0 * se + 0.005,
        "slope over Haff's: {m} ± {se} ({ratios:?})"
    );
}

/// Rough spheres cool much faster: at e = 0.97, β0 = 0 the temperature falls by ~10^8 within
/// 300 collisions per particle, so the mean free time grows by ~10^4 between two
/// synchronisation points. The sampling interval follows it: at most a few samples per
/// collision per particle, where an interval fixed between synchronisation points took
/// 380 000 samples over 200 collisions per particle (and the run never ended at 1000).
#[test]
fn samples_keep_pace_with_a_rough_gas_that_cools() {
    let mut s = scene(300, 0.01, 0.97, 0.0, f64::INFINITY, 0.0);
    s.collisions = 300.0;
    s.discard = 100.0;
    let (eng, r) = run(&s);
    let t_end = r.stats.iter().find(|(n, _)| n == "T").unwrap().1.mean;
    assert!(t_end < 1e-4, "the gas cooled to T = {t_end}");
    let samples = eng.counters().samples;
    let steady_cpp = s.collisions - s.discard;
    assert!(
        samples as f64 <= 8.0 * steady_cpp,
        "{samples} samples over {steady_cpp} collisions per particle"
    );
}

/// Perfectly rough spheres (β = 1, μ = ∞) cool with their spins. Averaged over Maxwellian
/// velocities and spins (Huthmann & Zippelius, Phys. Rev. E 56, R6275, 1997; Luding, Huthmann,
/// McNamara & Zippelius, Phys. Rev. E 58, 3416, 1998), per collision per particle `n`:
/// `dT/dn = −(4/3)(A T − B θ)` and `dθ/dn = (4/3)(B T − C θ)`, with `η = q(1+β)/(2(1+q))`,
/// `A = (1−e²)/4 + η(1−η)`, `B = η²/q`, `C = (η/q)(1 − η/q)` and `q = 4I/(md²)`. After a few
/// collisions per particle θ/T settles at the positive root `r` of `B r² + (C − A) r − B = 0`,
/// and both temperatures fall as `exp(−(4/3)(A − B r) n)`. At β = 1 the Boltzmann equation's
/// own values lie within ~0.3% of these (Santos, Kremer & dos Santos, Phys. Fluids 23,
/// 030604, 2011); at β = 0 they lie 3–8% below, and docs/validation.md compares that case with
/// a direct simulation of the Boltzmann equation instead. The cases differ in e and in q, so
/// that the normal, tangential and rotational shares of each collision all enter.
#[test]
fn rough_gas_cools_as_kinetic_theory_says() {
    let beta = 1.0;
    for (e, q, seed) in [(0.9_f64, 0.4_f64, 3), (0.7, 0.1, 4)] {
        let eta = q * (1.0 + beta) / (2.0 * (1.0 + q));
        let a = (1.0 - e * e) / 4.0 + eta * (1.0 - eta);
        let b = eta * eta / q;
        let c = eta / q * (1.0 - eta / q);
        let ratio = ((a - c) + ((a - c).powi(2) + 4.0 * b * b).sqrt()) / (2.0 * b);
        let rate = 4.0 / 3.0 * (a - b * ratio);

        let mut s = scene(2000, 0.01, e, beta, f64::INFINITY, 0.0);
        s.inertia = q;
        s.seed = seed;
        s.collisions = 150.0;
        s.discard = 50.0;
        s.observables = ObservableSet::parse_list("T,theta,evolution").unwrap();
        let (_, r) = run(&s);
        let evo = &r.curves["evolution"];
        // From 30 collisions per particle on: the ratio relaxes at ~0.5 per collision per
        // particle here, 20 times faster than the gas cools.
        let points: Vec<(f64, f64, f64)> = evo
            .x
            .iter()
            .zip(&evo.y["T"])
            .zip(&evo.y["theta"])
            .map(|((&n, &t), &th)| (n, t, th))
            .filter(|p| p.0 >= 30.0)
            .collect();
        assert!(points.len() > 100, "{} points", points.len());
        let k = points.len() as f64;
        let measured_ratio = points.iter().map(|p| p.2 / p.1).sum::<f64>() / k;
        // The least-squares slope of ln T against n.
        let (nm, lm) = (
            points.iter().map(|p| p.0).sum::<f64>() / k,
            points.iter().map(|p| p.1.ln()).sum::<f64>() / k,
        );
        let slope = points
            .iter()
            .map(|p| (p.0 - nm) * (p.1.ln() - lm))
            .sum::<f64>()
            / points.iter().map(|p| (p.0 - nm).powi(2)).sum::<f64>();
        // Measured within 1% of both over four seeds (single runs of N = 2000 scatter by
        // ~0.5%: docs/validation.md).
        assert!(
            (measured_ratio / ratio - 1.0).abs() < 0.025,
            "e {e}, q {q}: θ/T = {measured_ratio}, theory {ratio}"
        );
        assert!(
            (-slope / rate - 1.0).abs() < 0.02,
            "e {e}, q {q}: d ln T/dn = {slope}, theory {}",
            -rate
        );
    }
}
