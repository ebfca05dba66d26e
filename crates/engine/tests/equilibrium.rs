//! Elastic smooth spheres without shear are an equilibrium hard-sphere gas: the collision
//! frequency is Enskog's `ν = 4 n d² g(d) √(πT/m)` (exact in equilibrium given the contact
//! value, here Carnahan–Starling's), and the velocity distribution is Maxwell's (kurtosis 3).

mod common;

use common::{close, run, scene, stat};
use granular_engine::sim::enskog_collision_frequency;

fn check(phi: f64, n: usize) {
    let mut s = scene(n, phi, 1.0, -1.0, 0.0, 0.0);
    s.collisions = 1200.0;
    s.discard = 200.0;
    let (_, r) = run(&s);
    let t = stat(&r, "T").mean;
    let nu = stat(&r, "collision_frequency");
    let theory = enskog_collision_frequency(phi, t);
    // Within 3σ plus 2% (the Carnahan–Starling contact value is good to ~1% at φ = 0.1).
    assert!(
        close(nu.mean, theory, nu.stderr, 3.0, 0.02),
        "phi {phi}: ν = {} ± {} vs Enskog {theory}",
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
}

#[test]
fn collision_frequency_is_enskogs_at_phi_0_01() {
    check(0.01, 1000);
}

#[test]
fn collision_frequency_is_enskogs_at_phi_0_1() {
    check(0.1, 1000);
}
