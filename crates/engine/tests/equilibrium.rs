//! Elastic smooth spheres without shear are an equilibrium hard-sphere gas: the collision
//! frequency is Enskog's `ν = 4 n d² g(d) √(πT/m)` (exact in equilibrium given the contact
//! value, here Carnahan–Starling's), and the velocity distribution is Maxwell's (kurtosis 3).
//! The cell crossings follow from both: a sphere crosses the planes normal to each axis at the
//! Maxwellian flux `⟨|v_a|⟩/w = √(2T/π)/w`, so with two spheres per collision there are
//! `6 √(2T/π) / (w ν)` crossings per collision, free of `T`.

mod common;

use common::{close, run, scene, stat};
use granular_engine::sim::enskog_collision_frequency;

fn check(phi: f64, n: usize) {
    let mut s = scene(n, phi, 1.0, -1.0, 0.0, 0.0);
    s.collisions = 1200.0;
    s.discard = 200.0;
    let (e, r) = run(&s);
    let t = stat(&r, "T").mean;
    let nu = stat(&r, "collision_frequency");
    let nu_theory = enskog_collision_frequency(phi, t);
    // Within 3σ plus 2% (the Carnahan–Starling contact value is good to ~1% at φ = 0.1).
    assert!(
        close(nu.mean, nu_theory, nu.stderr, 3.0, 0.02),
        "phi {phi}: ν = {} ± {} vs Enskog {nu_theory}",
        nu.mean,
        nu.stderr
    );
    let k = stat(&r, "kurtosis.Cx");
    assert!(
        close(k.mean, 3.0, k.stderr, 4.0, 0.005),
        "phi {phi}: κ = {} ± {}",
        k.mean,
        k.stderr
    );
    assert!(r.steady, "{:?}", r.steady_reason);
    let w = s.box_length() / e.cells_per_side() as f64;
    let c = e.counters();
    let crossings = c.cell_crossings as f64 / c.collisions as f64;
    let theory = 6.0 * (2.0 * t / std::f64::consts::PI).sqrt() / (w * nu_theory);
    assert!(
        (crossings / theory - 1.0).abs() < 0.03,
        "phi {phi}: {crossings} crossings per collision (cells of {w}), kinetic theory {theory}"
    );
}

#[test]
fn collision_frequency_is_enskogs_at_phi_0_01() {
    check(0.01, 1000);
}

/// Ten times more dilute than the paper's gas: the cells are no longer a quarter of the mean
/// free path (that would put 48 spheres in each), but as full as at φ = 0.01.
#[test]
fn collision_frequency_is_enskogs_at_phi_0_001() {
    check(0.001, 1000);
}

#[test]
fn collision_frequency_is_enskogs_at_phi_0_1() {
    check(0.1, 1000);
}
