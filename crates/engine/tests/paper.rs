//! A quick reproduction of the qualitative findings of Gayen & Alam (2011) on small systems
//! and short runs (the figures themselves: `sweeps/fig*.json`, `docs/validation.md`):
//!
//! - constant-β model: Λ < 1/3, with the strongest correlation near β ≈ 0 (Fig. 5a);
//! - e = 1, β0 = 0: the distributions become Gaussian as μ → 0 (κ → 3, α → 2; Figs. 11, 12);
//! - β0 > 0: Λ is non-monotonic in μ (Fig. 6);
//! - small μ: Λ is nearly the same for every β0 (Fig. 6, "curves collapse below μ ≈ 0.2").

mod common;

use common::{run, scene, stat};
use granular_engine::{Estimate, ObservableSet, Scene};

fn measure(e: f64, beta0: f64, mu: f64, names: &str) -> granular_engine::Report {
    let mut s: Scene = scene(400, 0.01, e, beta0, mu, 1.0);
    // Weak dissipation (e = 1, small μ) means a long transient (SPEC §2.2).
    let weak = e == 1.0 && mu < 0.1;
    s.collisions = if weak { 4000.0 } else { 1600.0 };
    s.discard = if weak { 2400.0 } else { 400.0 };
    s.observables = ObservableSet::parse_list(names).unwrap();
    let (_, r) = run(&s);
    assert!(r.steady, "e {e} β0 {beta0} μ {mu}: {:?}", r.steady_reason);
    r
}

fn lambda(e: f64, beta0: f64, mu: f64) -> Estimate {
    stat(&measure(e, beta0, mu, "lambda"), "lambda")
}

/// `a < b` by more than three combined standard errors.
fn below(a: Estimate, b: Estimate) -> bool {
    b.mean - a.mean > 3.0 * (a.stderr.powi(2) + b.stderr.powi(2)).sqrt()
}

#[test]
fn constant_beta_correlation_is_strongest_near_beta_zero() {
    let inf = f64::INFINITY;
    let (lm, l0, lp) = (
        lambda(0.8, -0.75, inf),
        lambda(0.8, 0.0, inf),
        lambda(0.8, 0.75, inf),
    );
    let third = Estimate {
        mean: 1.0 / 3.0,
        stderr: 0.0,
        blocks: 0,
    };
    assert!(below(l0, third), "Λ(β = 0) = {l0:?}");
    assert!(
        below(l0, lm) && below(l0, lp),
        "Λ(−0.75) = {lm:?}, Λ(0) = {l0:?}, Λ(0.75) = {lp:?}"
    );
}

#[test]
fn vanishing_friction_makes_elastic_distributions_gaussian() {
    let names = "kurtosis.Cx,kurtosis.Omz,alpha.Cx";
    let small = measure(1.0, 0.0, 0.01, names);
    let sticking = measure(1.0, 0.0, f64::INFINITY, names);
    for k in ["kurtosis.Cx", "kurtosis.Omz"] {
        let (a, b) = (stat(&small, k), stat(&sticking, k));
        let dist = |x: Estimate| Estimate {
            mean: (x.mean - 3.0).abs(),
            ..x
        };
        assert!(below(dist(a), dist(b)), "{k}: μ = 0.01 {a:?}, μ = ∞ {b:?}");
    }
    let (a, b) = (stat(&small, "alpha.Cx"), stat(&sticking, "alpha.Cx"));
    assert!(below(b, a), "α(C_x): μ = 0.01 {a:?}, μ = ∞ {b:?}");
    // And Gaussian itself, as near as μ = 0.01 is to the limit (κ(C_x) = 2.992 at the paper's
    // size, docs/validation.md): κ = 3 and α = 2 (Eqs. 19–21) within 4σ and that much.
    for (k, want, slack) in [
        ("kurtosis.Cx", 3.0, 0.02),
        ("kurtosis.Omz", 3.0, 0.02),
        ("alpha.Cx", 2.0, 0.1),
    ] {
        let x = stat(&small, k);
        assert!(
            (x.mean - want).abs() < 4.0 * x.stderr + slack,
            "{k} at μ = 0.01: {} ± {} against {want}",
            x.mean,
            x.stderr
        );
    }
}

#[test]
fn correlation_is_non_monotonic_in_friction_for_rough_spheres() {
    let (small, mid, inf) = (
        lambda(0.8, 1.0, 0.01),
        lambda(0.8, 1.0, 0.5),
        lambda(0.8, 1.0, f64::INFINITY),
    );
    assert!(
        below(mid, small) && below(mid, inf),
        "β0 = 1: Λ(0.01) = {small:?}, Λ(0.5) = {mid:?}, Λ(∞) = {inf:?}"
    );
}

#[test]
fn small_friction_collapses_the_roughness_dependence() {
    let l: Vec<Estimate> = [-0.5, 0.5, 1.0]
        .iter()
        .map(|&b| lambda(0.8, b, 0.01))
        .collect();
    let big: Vec<Estimate> = [-0.5, 1.0]
        .iter()
        .map(|&b| lambda(0.8, b, f64::INFINITY))
        .collect();
    let spread = |v: &[Estimate]| {
        v.iter().map(|e| e.mean).fold(f64::NEG_INFINITY, f64::max)
            - v.iter().map(|e| e.mean).fold(f64::INFINITY, f64::min)
    };
    // At μ = 0.01 the spread over β0 is a small fraction of the spread at μ = ∞.
    assert!(
        spread(&l) < 0.25 * spread(&big),
        "μ = 0.01: {l:?}; μ = ∞: {big:?}"
    );
}
