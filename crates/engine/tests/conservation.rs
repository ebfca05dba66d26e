//! Conservation laws of the whole event loop (not just of one collision): an elastic gas
//! without shear keeps its kinetic energy and momentum to rounding.

mod common;

use common::{run, scene};

/// e = 1, β0 = −1 (smooth), no shear: 10⁶ collisions, energy to 1e-10 relative.
#[test]
fn elastic_smooth_gas_conserves_energy_over_a_million_collisions() {
    let mut s = scene(1000, 0.1, 1.0, -1.0, 0.0, 0.0);
    s.collisions = 2000.0;
    s.discard = 100.0;
    let (e, r) = run(&s);
    assert_eq!(r.collisions, 1_000_000);
    assert!(
        r.energy_drift.abs() < 1e-10,
        "energy drift {}",
        r.energy_drift
    );
    assert!(
        r.momentum_drift < 1e-10,
        "momentum drift {}",
        r.momentum_drift
    );
    assert_eq!(r.counters.tc_collisions, 0);
    assert!(common::min_pair_distance(&e) > 1.0 - 1e-9);
}

/// Perfectly rough (β0 = 1, μ = ∞) elastic spheres exchange spin and translation but
/// conserve their total kinetic energy.
#[test]
fn elastic_perfectly_rough_gas_conserves_energy() {
    let mut s = scene(500, 0.05, 1.0, 1.0, f64::INFINITY, 0.0);
    s.collisions = 400.0;
    s.discard = 100.0;
    let (_, r) = run(&s);
    assert!(
        r.energy_drift.abs() < 1e-10,
        "energy drift {}",
        r.energy_drift
    );
    // And it equipartitions: θ = T (both from the same initial temperature).
    let t = common::stat(&r, "T");
    let th = common::stat(&r, "theta");
    assert!(
        (th.mean / t.mean - 1.0).abs() < 0.05,
        "θ/T = {}",
        th.mean / t.mean
    );
}
