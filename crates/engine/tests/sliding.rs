//! Walton's sliding branch in the many-body engine, against its exact rate in a Maxwellian gas.
//!
//! A collision slides when its impact is more grazing than the critical angle of Eq. 11,
//! `|g_n|/|g_t| < c = cot Φ0 = 𝓘(1+β0)/(μ(1+e)(1+𝓘))` (Eqs. 9–12), `g` the relative velocity
//! of the contact point (Eq. 1). In a gas whose velocities and spins are Maxwellian at
//! temperatures T and θ, the collisions sample pairs at the rate `|g_n|`, so that among them
//! `g_n²` is exponential with mean `4T`, and `g_t` is the Gaussian tangential part of the
//! relative velocity plus the spins' `(d/2)(ω_i+ω_j) × k`, so that `g_t²` (two components)
//! is exponential with mean `4(T + θ/𝓘)`, independent of `g_n`. The fraction of collisions
//! that slide is then `P(g_t² > g_n²/c²) = c² b / (c² b + a)` with `a = 4T` and
//! `b = 4(T + θ/𝓘)`; with `θ = T`, as the engine starts, `c²(1+1/𝓘) / (1 + c²(1+1/𝓘))`.
//!
//! The first collisions of a started gas are such a sample: the velocities and spins are
//! drawn from the Maxwellian at `T = θ = 1`, and over the first 0.02 collisions per sphere
//! only ~4% of the collisions involve a sphere that has collided before. The test counts the
//! sliding collisions there (the engine's `sliding` counter) for three frictions on both
//! sides of the half-and-half point and a fourth at another inertia, and asks for agreement within 4 binomial standard
//! errors plus 0.01 for that small bias. A wrong friction factor in Eq. 9 (say `1+𝓘` for
//! `1+𝓘⁻¹`, or a missing `1+e`), the contact velocity without the spins, or the branch
//! taken the wrong way round each move the fraction by 0.1 or more.

use granular_engine::{Engine, Scene};

/// Spheres per run, runs per friction, and the collisions counted in each (0.02 per sphere).
const N: usize = 200_000;
const SEEDS: u64 = 4;
const COUNTED: u64 = 2_000;

fn expected(e: f64, beta0: f64, mu: f64, inertia: f64) -> f64 {
    let c = inertia * (1.0 + beta0) / (mu * (1.0 + e) * (1.0 + inertia));
    let x = c * c * (1.0 + 1.0 / inertia);
    x / (1.0 + x)
}

fn measured(e: f64, beta0: f64, mu: f64, inertia: f64) -> (f64, u64) {
    let (mut sliding, mut collisions) = (0, 0);
    for seed in 0..SEEDS {
        let mut s = Scene::new(N, 0.01, e, beta0, mu);
        s.shear = 0.0;
        s.inertia = inertia;
        s.seed = 100 + seed;
        let mut engine = Engine::new(&s).expect("valid scene");
        engine.advance_to(COUNTED).expect("runs");
        let c = engine.counters();
        assert_eq!(c.collisions, COUNTED, "stopped at the limit");
        assert_eq!(c.tc_collisions, 0, "no collision of the TC model so early");
        sliding += c.sliding;
        collisions += c.collisions;
    }
    (sliding as f64 / collisions as f64, collisions)
}

#[test]
fn the_first_collisions_of_a_maxwellian_gas_slide_at_the_rate_of_eq_11() {
    let (e, beta0) = (0.9, 0.4);
    for (mu, inertia) in [(0.2, 0.4), (0.4, 0.4), (1.0, 0.4), (0.3, 0.1)] {
        let p = expected(e, beta0, mu, inertia);
        let (f, k) = measured(e, beta0, mu, inertia);
        let sigma = (p * (1.0 - p) / k as f64).sqrt();
        assert!(
            (f - p).abs() <= 4.0 * sigma + 0.01,
            "mu {mu} inertia {inertia}: {f} of {k} collisions slide, Eq. 11 gives {p} ± {sigma}"
        );
    }
}
