//! Every observable of the paper against theory nobody here wrote: the Maxwell–Boltzmann
//! equilibrium (Gaussian velocity and spin distributions, g(r) of hard spheres, the
//! Carnahan–Starling equation of state), an honest standard error, and the Lees–Edwards
//! profiles.

mod common;

use common::{close, run, scene, stat};
use granular_engine::sim::carnahan_starling_g;
use granular_engine::{Engine, Observable, Report, Scene};

fn with(mut s: Scene, names: &str) -> Scene {
    s.observables = granular_engine::ObservableSet::parse_list(names).unwrap();
    s
}

fn curve<'a>(r: &'a Report, name: &str) -> &'a granular_engine::observables::Curve {
    r.curves
        .get(name)
        .unwrap_or_else(|| panic!("no curve {name}"))
}

/// Elastic, perfectly rough spheres (e = 1, β0 = 1, μ = ∞) without shear conserve energy and
/// reach the Maxwellian in velocity and spin: κ = 3, α = 2, δ = 1/2, D(x) = 0.
#[test]
fn equilibrium_velocity_and_spin_distributions_are_gaussian() {
    let mut s = scene(1000, 0.05, 1.0, 1.0, f64::INFINITY, 0.0);
    s.collisions = 1500.0;
    s.discard = 300.0;
    let s = with(s, "kurtosis.Cx,kurtosis.Cy,kurtosis.Cz,kurtosis.Omx,kurtosis.Omy,kurtosis.Omz,alpha.Cx,alpha.Omz,delta.Cx,vdf");
    let (_, r) = run(&s);
    for c in ["Cx", "Cy", "Cz", "Omx", "Omy", "Omz"] {
        let k = stat(&r, &format!("kurtosis.{c}"));
        assert!(
            close(k.mean, 3.0, k.stderr, 4.0, 0.01),
            "κ {c} = {} ± {}",
            k.mean,
            k.stderr
        );
    }
    for c in ["Cx", "Omz"] {
        let a = stat(&r, &format!("alpha.{c}"));
        assert!(
            close(a.mean, 2.0, a.stderr, 4.0, 0.03),
            "α {c} = {} ± {}",
            a.mean,
            a.stderr
        );
    }
    let d = stat(&r, "delta.Cx");
    assert!(
        close(d.mean, 0.5, d.stderr, 4.0, 0.05),
        "δ = {} ± {}",
        d.mean,
        d.stderr
    );
    let dev = curve(&r, "dev");
    for (k, x) in dev.x.iter().enumerate() {
        if x.abs() <= 2.5 {
            let (y, e) = (dev.y["Cx"][k], dev.err["Cx"][k]);
            assert!(y.abs() <= 4.0 * e + 0.03, "D({x}) = {y} ± {e}");
        }
    }
    // The histogram is a normalised density.
    let vdf = curve(&r, "vdf");
    let w = vdf.x[1] - vdf.x[0];
    let total: f64 = vdf.y["Cx"].iter().sum::<f64>() * w;
    assert!((total - 1.0).abs() < 1e-6, "∫P = {total}");
}

/// At equilibrium every cell holds a Maxwellian sample of the global temperatures, so the
/// local temperatures of Fig. 2 (sample variances about the cell's own means, `n_k − 1`
/// degrees of freedom per component) average to the global ones: `⟨T_k/T⟩ = ⟨θ_k/θ⟩ = 1`.
/// Dividing by `n_k` instead would give `⟨(n_k − 1)/n_k⟩ ≈ 0.94` at these ~16 spheres per cell.
#[test]
fn equilibrium_cell_temperatures_average_to_the_global_ones() {
    let mut s = scene(1000, 0.05, 1.0, 1.0, f64::INFINITY, 0.0);
    s.collisions = 500.0;
    s.discard = 100.0;
    s.stat_cells = 4;
    let s = with(s, "T,cells");
    let (_, r) = run(&s);
    let c = curve(&r, "cells");
    let w = c.x[1] - c.x[0];
    for name in ["phi", "T", "theta"] {
        let mean: f64 = c.x.iter().zip(&c.y[name]).map(|(x, p)| x * p * w).sum();
        assert!((mean - 1.0).abs() < 0.015, "⟨{name}_k⟩/{name} = {mean}");
    }
}

/// In a dilute gas at equilibrium the positions are nearly independent and uniform, so a
/// cell's count is binomial, B(N, 1/stat_cells³) (hard-sphere exclusion narrows its variance
/// by the compressibility factor (1 − φ)⁴/(1 + 2φ)², 0.992 at φ = 0.001). Each count has its
/// own bin of the histogram of φ_k/φ (Fig. 2), which must hold the binomial's probability.
#[test]
fn cell_counts_of_a_dilute_gas_are_binomial() {
    let mut s = scene(1000, 0.001, 1.0, -1.0, 0.0, 0.0);
    s.collisions = 300.0;
    s.discard = 20.0;
    s.stat_cells = 4;
    let s = with(s, "T,cells");
    let (_, r) = run(&s);
    let c = curve(&r, "cells");
    let (n, p) = (1000.0, 1.0 / 64.0);
    let mean = n * p;
    let w = c.x[1] - c.x[0];
    assert!(
        (w * mean - 1.0).abs() < 1e-12,
        "a bin is {w}, not one count"
    );
    let mut pmf = (1.0 - p).powf(n);
    let mut checked = 0.0;
    for (b, x) in c.x.iter().enumerate() {
        let count = b as f64;
        assert!((x * mean - count).abs() < 1e-9, "bin {b} at {x}");
        let (y, e) = (c.y["phi"][b] * w, c.err["phi"][b] * w);
        assert!(
            (y - pmf).abs() < 4.0 * e + 0.003,
            "P(n = {count}) = {y} ± {e}, binomial {pmf}"
        );
        checked += pmf;
        pmf *= (n - count) / (count + 1.0) * p / (1.0 - p);
    }
    assert!(checked > 0.999, "bins cover {checked} of the binomial");
}

/// Elastic smooth spheres at φ = 0.1: g(r) → 1 beyond contact, g(1⁺) near Carnahan–Starling,
/// no velocity correlation, and the pressure of the Carnahan–Starling equation of state
/// P/(nT) = (1 + φ + φ² − φ³)/(1 − φ)³.
#[test]
fn equilibrium_structure_and_pressure_are_those_of_hard_spheres() {
    let phi = 0.1;
    let mut s = scene(1500, phi, 1.0, -1.0, 0.0, 0.0);
    s.collisions = 800.0;
    s.discard = 100.0;
    let s = with(s, "T,pressure,pressure.xy,gr,corr.CxCx");
    let (_, r) = run(&s);
    let gr = curve(&r, "gr");
    let g = &gr.y["g"];
    for (k, &x) in gr.x.iter().enumerate() {
        if x < 1.0 {
            assert_eq!(g[k], 0.0, "overlap at r = {x}");
        }
    }
    let far: Vec<f64> =
        gr.x.iter()
            .zip(g)
            .filter(|(x, _)| **x > 2.5 && **x < 4.5)
            .map(|(_, g)| *g)
            .collect();
    let mean_far = far.iter().sum::<f64>() / far.len() as f64;
    assert!((mean_far - 1.0).abs() < 0.02, "g(r > 2.5) = {mean_far}");
    // The first shell's mean over [d, d + gr_dr) lies below the contact value by about
    // gr_dr |g'(d)| / 2, ~1% here; Carnahan–Starling is good to well under 1% at φ = 0.1.
    let first = gr.x.iter().position(|&x| x > 1.0).unwrap();
    let (contact, err) = (g[first], gr.err["g"][first]);
    let cs = carnahan_starling_g(phi);
    assert!(
        close(contact, cs, err, 3.0, 0.02),
        "g(1+) = {contact} ± {err} vs CS {cs}"
    );
    let n = 6.0 * phi / std::f64::consts::PI;
    let t = stat(&r, "T").mean;
    let p = stat(&r, "pressure");
    let eos = n * t * (1.0 + phi + phi * phi - phi.powi(3)) / (1.0 - phi).powi(3);
    assert!(
        close(p.mean, eos, p.stderr, 3.0, 0.02),
        "P = {} ± {} vs CS {eos}",
        p.mean,
        p.stderr
    );
    let pxy = stat(&r, "pressure.xy");
    assert!(
        pxy.mean.abs() < 4.0 * pxy.stderr + 1e-3 * eos,
        "P_xy = {} ± {}",
        pxy.mean,
        pxy.stderr
    );
    let corr = curve(&r, "corr.CxCx");
    for (k, &x) in corr.x.iter().enumerate() {
        if x > 1.2 {
            let (y, e) = (corr.y["G"][k], corr.err["G"][k]);
            assert!(y.abs() <= 4.0 * e + 0.02, "G(r = {x}) = {y} ± {e}");
        }
    }
}

/// Hard spheres in equilibrium have Maxwell's velocities at any density, and a sheared gas
/// stays near them while the shear has acted for less than ~1/γ: at φ = 0.3 the mean free time
/// is ~0.1/γ, so 4 collisions per particle from the Maxwellian start take ~0.4/γ. By then the
/// shear has moved κ by less than 0.1 (T rises to ~1.28, ~1.14 on average over the run; four seeds gave κ = 3.05–3.09 in C_x
/// and C_y, 2.97–3.02 without shear). About the means of their cells (Eq. 17) the velocities
/// stay as near Gaussian as about the imposed profile, however much that profile varies across
/// a cell: here the cells are w = 6.0 d wide and T0 = (γd)² = 1, so the flow across a cell, a
/// uniform spread of variance γ²w²/12 = 3.0 in v_x, would bring κ(C_x) to
/// (3 + 6·3 + 1.8·3²)/(1 + 3)² = 2.33 if it were left in C_x (as in Eq. 17 as printed,
/// `v − ⟨v⟩_k`).
#[test]
fn cell_means_leave_a_sheared_maxwellian_gas_gaussian() {
    let mut s = scene(64_000, 0.3, 1.0, -1.0, 0.0, 1.0);
    s.collisions = 4.0;
    s.discard = 0.0;
    s.stat_cells = 8;
    let profile = with(s, "T,kurtosis.Cx,kurtosis.Cy");
    let mut cells = profile.clone();
    cells.vdf_reference = granular_engine::params::VdfReference::Cells;
    let ((_, a), (_, b)) = (run(&profile), run(&cells));
    let t = stat(&b, "T");
    assert!(t.mean < 1.2, "T = {} ± {}", t.mean, t.stderr);
    for name in ["kurtosis.Cx", "kurtosis.Cy"] {
        let (ka, kb) = (stat(&a, name), stat(&b, name));
        assert!(
            (kb.mean - 3.0).abs() < 0.15,
            "{name} = {} ± {} about the cell means",
            kb.mean,
            kb.stderr
        );
        // 125 spheres a cell: their means take ~1/125 of each velocity, and barely change κ.
        assert!(
            (ka.mean - kb.mean).abs() < 0.01,
            "{name} = {} about the profile, {} about the cell means",
            ka.mean,
            kb.mean
        );
    }
}

/// The velocity correlations (Eq. 23) are of the velocities about the imposed profile and the
/// spins about their mean, normalised by the deviations of the same velocities, whichever
/// reference the velocity distributions take: with the cell means of Eq. 17 for the
/// distributions (which changes their moments, below), the same trajectory gives the same
/// correlations to rounding.
#[test]
fn correlations_do_not_depend_on_the_reference_of_the_distributions() {
    let mut s = scene(1000, 0.05, 0.7, 0.0, 0.5, 1.0);
    s.collisions = 60.0;
    s.discard = 20.0;
    s.stat_cells = 4;
    let s = with(s, "kurtosis.Cx,corr.CxCx,corr.CxCy,corr.OmzOmz");
    let mut cells = s.clone();
    cells.vdf_reference = granular_engine::params::VdfReference::Cells;
    let (_, a) = run(&s);
    let (_, b) = run(&cells);
    // The distributions do see the other reference: each cell's mean takes away a share of
    // every sphere's own velocity, and the cells' mean flows.
    let (ka, kb) = (stat(&a, "kurtosis.Cx").mean, stat(&b, "kurtosis.Cx").mean);
    assert!((ka - kb).abs() > 1e-3, "kurtosis {ka} and {kb}");
    for name in ["corr.CxCx", "corr.CxCy", "corr.OmzOmz"] {
        let (ga, gb) = (&curve(&a, name).y["G"], &curve(&b, name).y["G"]);
        assert_eq!(ga.len(), gb.len());
        for (k, (x, y)) in ga.iter().zip(gb).enumerate() {
            // Shells inside contact hold no pairs: no value either way.
            assert!(
                (x.is_nan() && y.is_nan()) || (x - y).abs() <= 1e-9 * (1.0 + x.abs()),
                "{name} shell {k}: {x} with the profile, {y} with the cell means"
            );
        }
    }
}

/// Over independent replicas, the spread of the means matches the reported errors: the
/// standard deviation of the means over the root-mean-square error is ≈ 1, for a
/// time-correlated average (T of a sheared inelastic gas), a ratio of averages (θ/T, Λ) and
/// the estimates of the distributions' shape (the kurtosis from pooled moments, the tail
/// exponent from a fit to the pooled histogram), each with its own jackknife and blocking.
/// (Not Σ z²/(R−1): each error comes from ~8–16 batches, so each z is Student-t distributed
/// with few degrees of freedom, and one replica with a low error estimate dominates the sum
/// even when the errors are right on average.) With R = 32 the ratio itself scatters by
/// 1/√(2(R−1)) ≈ 13%; the bounds are about 3 of those.
#[test]
fn standard_errors_are_honest_over_replicas() {
    const NAMES: [&str; 5] = ["T", "ratio", "lambda", "kurtosis.Cx", "alpha.Cx"];
    let replicas = 32;
    let mut means = vec![Vec::new(); NAMES.len()];
    let mut errs = vec![Vec::new(); NAMES.len()];
    for seed in 0..replicas {
        let mut s = scene(200, 0.02, 0.8, 0.0, 0.3, 1.0);
        s.collisions = 700.0;
        s.discard = 200.0;
        s.seed = 1000 + seed;
        let s = with(s, &NAMES.join(","));
        let (_, r) = run(&s);
        for (k, name) in NAMES.iter().enumerate() {
            let t = stat(&r, name);
            means[k].push(t.mean);
            errs[k].push(t.stderr);
        }
    }
    let r = replicas as f64;
    let mut found = Vec::new();
    for (k, name) in NAMES.iter().enumerate() {
        let (means, errs) = (&means[k], &errs[k]);
        let grand = means.iter().sum::<f64>() / r;
        let spread = (means.iter().map(|m| (m - grand).powi(2)).sum::<f64>() / (r - 1.0)).sqrt();
        let rms_err = (errs.iter().map(|e| e * e).sum::<f64>() / r).sqrt();
        let within = means
            .iter()
            .zip(errs)
            .filter(|(m, e)| (*m - grand).abs() < **e)
            .count();
        found.push(format!("{name}: {:.2}, {within} within", spread / rms_err));
        assert!(
            (0.65..=1.45).contains(&(spread / rms_err)),
            "{name}: spread of the means / rms error = {spread} / {rms_err} (means {means:?}, \
             errors {errs:?})"
        );
        // About 68% of 32 (≈ 22 ± 2.6) should fall within one error of the grand mean.
        assert!(
            (14..=29).contains(&within),
            "{name}: {within} of {replicas} within one error"
        );
    }
    println!("{}", found.join("; "));
}

/// A sheared run's profiles: u_x linear with slope γ, φ, T and θ flat within their errors.
#[test]
fn sheared_profiles_are_uniform_shear() {
    let gamma = 1.0;
    let mut s = scene(1000, 0.02, 0.7, 0.0, 0.5, gamma);
    s.collisions = 1200.0;
    s.discard = 300.0;
    let s = with(s, "T,profile,cells");
    let (e, r) = run(&s);
    let l = e.box_length();
    let p = curve(&r, "profile");
    let (ys, ux) = (&p.x, &p.y["ux"]);
    let nb = ys.len() as f64;
    let ym = ys.iter().sum::<f64>() / nb;
    let um = ux.iter().sum::<f64>() / nb;
    let slope = ys
        .iter()
        .zip(ux)
        .map(|(y, u)| (y - ym) * (u - um))
        .sum::<f64>()
        / ys.iter().map(|y| (y - ym).powi(2)).sum::<f64>();
    assert!((slope / gamma - 1.0).abs() < 0.05, "slope {slope}");
    assert!((ym - l / 2.0).abs() < 1e-9);
    for name in ["phi", "T", "theta"] {
        let (y, err) = (&p.y[name], &p.err[name]);
        let w: Vec<f64> = err.iter().map(|e| 1.0 / (e * e)).collect();
        let mean = y.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>() / w.iter().sum::<f64>();
        let chi2 = y
            .iter()
            .zip(err)
            .map(|(a, e)| ((a - mean) / e).powi(2))
            .sum::<f64>()
            / (nb - 1.0);
        assert!(
            chi2 < 3.0,
            "{name} not flat: χ²/dof = {chi2}, {y:?} ± {err:?}"
        );
    }
    // Fig. 2: the local volume fraction has mean 1 in units of φ.
    let c = curve(&r, "cells");
    let w = c.x[1] - c.x[0];
    let mean: f64 = c.x.iter().zip(&c.y["phi"]).map(|(x, p)| x * p * w).sum();
    assert!((mean - 1.0).abs() < 0.03, "⟨φ_k⟩/φ = {mean}");
}

/// An observable not asked for is not computed: no statistic, no curve, no sample space.
#[test]
fn unrequested_observables_are_absent() {
    let mut s = scene(200, 0.02, 0.9, 0.0, 1.0, 1.0);
    s.collisions = 300.0;
    let s = with(s, "lambda");
    let e = Engine::new(&s).unwrap();
    let names: Vec<String> = e.report().stats.into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, vec!["lambda".to_string()]);
    assert!(e.report().curves.is_empty());
    let full = with(s.clone(), "all");
    let small = granular_engine::observables::Layout::new(&s.observable_set(), &s);
    let big = granular_engine::observables::Layout::new(&full.observable_set(), &full);
    assert!(
        small.dim < 10 && big.dim > 1000,
        "{} vs {}",
        small.dim,
        big.dim
    );
    assert!(
        small.gr.is_none() && small.hist.iter().all(Option::is_none) && small.pressure.is_none()
    );
}

/// A target error ends the run at the first synchronisation point where it is met.
#[test]
fn target_error_stops_the_run_early() {
    let mut s = scene(300, 0.02, 0.8, 0.0, 0.5, 1.0);
    s.collisions = 5000.0;
    s.discard = 200.0;
    s.targets.insert("lambda".into(), 2e-3);
    let (e, r) = run(&s);
    assert!(r.stopped_by_target);
    assert!(e.collisions_per_particle() < 5000.0);
    assert!(stat(&r, "lambda").stderr <= 2e-3);
    // And it stops at the same point every time.
    let (_, again) = run(&s);
    assert_eq!(r.collisions, again.collisions);
    assert!(Observable::from_name("lambda").is_ok());
}

/// A run stops on a target only when the error comes from a confirmed blocking plateau (at
/// least 16 batches at the chosen level). θ at μ = 0.01 decorrelates slowly: at the first
/// synchronisation point after the transient (50 samples) this seed's θ error came from the
/// coarsest level, 8 batches, which may read low; a target any error meets then ran on until
/// the plateau was confirmed, here at 700 collisions per particle.
#[test]
fn a_target_is_met_only_by_an_error_from_a_confirmed_plateau() {
    let mut s = scene(300, 0.01, 0.9, 0.0, 0.01, 1.0);
    s.seed = 3;
    s.collisions = 3000.0;
    s.discard = 150.0;
    s.targets.insert("theta".into(), 1e9);
    let (e, r) = run(&s);
    assert!(r.stopped_by_target);
    assert!(e.collisions_per_particle() < 3000.0);
    let theta = stat(&r, "theta");
    assert!(theta.plateau_confirmed(), "{theta:?}");
    assert!(theta.blocks >= 16, "{theta:?}");
}
