//! The homogeneous cooling state (no shear, e < 1, smooth spheres) follows Haff's law,
//! `T(t) = T0 / (1 + t/τ)²` with `1/τ = (1 − e²) ν0 / 6` and `ν0 = 4 n d² g(d) √(π T0/m)` the
//! Enskog collision frequency at the initial temperature (Haff 1983; Brilliantov & Pöschel,
//! Kinetic Theory of Granular Gases, ch. 5, to first order in the Sonine correction).

mod common;

use common::scene;
use granular_engine::sim::enskog_collision_frequency;
use granular_engine::{Engine, ObservableSet};

#[test]
fn homogeneous_cooling_follows_haffs_law() {
    let (e, phi) = (0.95, 0.05);
    let mut s = scene(2000, phi, e, -1.0, 0.0, 0.0);
    s.collisions = 60.0;
    s.discard = 0.0;
    s.observables = ObservableSet::parse_list("T,evolution").unwrap();
    let mut eng = Engine::new(&s).unwrap();
    eng.run().unwrap();
    let r = eng.report();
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
    let mut eng = Engine::new(&s).unwrap();
    eng.run().unwrap();
    let r = eng.report();
    let t_end = r.stats.iter().find(|(n, _)| n == "T").unwrap().1.mean;
    assert!(t_end < 1e-4, "the gas cooled to T = {t_end}");
    let samples = eng.counters().samples;
    let steady_cpp = s.collisions - s.discard;
    assert!(
        samples as f64 <= 8.0 * steady_cpp,
        "{samples} samples over {steady_cpp} collisions per particle"
    );
}
