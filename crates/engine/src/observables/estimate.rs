//! Estimators: every reported number as a function of the mean primitives of the samples,
//! with the jackknife error of `stats.rs`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::layout::{CellGrid, Layout, CELL_BINS, VDF_BINS};
use super::vdf::{
    bin_centre, bin_width, deviation, folded, kurtosis, tail_fit, tail_mask, tail_xmax,
};
use super::{Comp, Observable};
use crate::params::Scene;
use crate::stats::{Blocks, Estimate};

/// A curve: abscissae and named columns, each with its standard error (NaN where unknown).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Name of the abscissa.
    pub x_name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Columns by name.
    pub y: BTreeMap<String, Vec<f64>>,
    /// Standard errors of the columns.
    pub err: BTreeMap<String, Vec<f64>>,
}

impl Curve {
    fn new(x_name: &str, x: Vec<f64>) -> Self {
        Curve {
            x_name: x_name.into(),
            x,
            ..Curve::default()
        }
    }

    fn column(&mut self, name: &str, est: &[Estimate]) {
        self.y
            .insert(name.into(), est.iter().map(|e| e.mean).collect());
        self.err
            .insert(name.into(), est.iter().map(|e| e.stderr).collect());
    }
}

/// All curves of a run, by name (`vdf`, `dev`, `tail`, `cells`, `profile`, `gr`,
/// `corr.CxCx`, …, `evolution`).
pub type Curves = BTreeMap<String, Curve>;

/// The estimate of one scalar observable.
pub fn scalar(o: Observable, lay: &Layout, blocks: &Blocks, scene: &Scene) -> Estimate {
    let n = scene.n as f64;
    let vol = scene.box_length().powi(3);
    let nan = Estimate {
        mean: f64::NAN,
        stderr: f64::NAN,
        blocks: blocks.len(),
    };
    let l = lay.clone();
    // Smooth spheres never change their spins: θ is that of the initial state for ever, no
    // property of the gas's steady state (which, for rough spheres as they turn smooth, has
    // θ/(θ+T) → 0 by Eq. 15). Not measured, rather than the initial value with a zero error
    // bar; nor is the spins' distribution (the layout samples none of it).
    if matches!(o, Observable::Theta | Observable::Ratio) && !scene.is_rough() {
        return nan;
    }
    match o {
        Observable::T => blocks.estimate(|m| m[l.t]),
        Observable::Theta => blocks.estimate(|m| m[l.theta]),
        Observable::Ratio => blocks.estimate(|m| m[l.theta] / (m[l.theta] + m[l.t])),
        Observable::Lambda => blocks.estimate(|m| m[l.lambda]),
        Observable::Kurtosis(c) => match l.moments[c.index()] {
            Some(k) => blocks.estimate(|m| kurtosis(&m[k..k + 4])),
            None => nan,
        },
        Observable::Alpha(c) | Observable::Delta(c) => match l.hist[c.index()] {
            Some(h) if !blocks.is_empty() => {
                // The bins of the fit are chosen once, from all samples, and kept fixed in the
                // jackknife replicas.
                let mask = fit_bins(h, blocks, n);
                let want_alpha = matches!(o, Observable::Alpha(_));
                blocks.estimate(|m| {
                    let (a, d) = tail_fit(&folded(&m[h..h + VDF_BINS]), &mask);
                    if want_alpha {
                        a
                    } else {
                        d
                    }
                })
            }
            _ => nan,
        },
        Observable::TailMax(c) => match l.hist[c.index()] {
            Some(h) if !blocks.is_empty() => Estimate {
                mean: tail_xmax(&fit_bins(h, blocks, n)),
                ..nan
            },
            _ => nan,
        },
        Observable::CollisionFrequency => blocks.estimate(|m| 2.0 * m[l.dcoll] / (n * m[l.dt])),
        Observable::DissipationRate => blocks.estimate(|m| m[l.ddiss] / (vol * m[l.dt])),
        Observable::SlidingFraction => blocks.estimate(|m| m[l.dslide] / m[l.dcoll]),
        Observable::Pressure
        | Observable::Stress(..)
        | Observable::Viscosity
        | Observable::N1
        | Observable::N2 => match l.pressure {
            Some(p) => {
                let gamma = scene.shear;
                blocks.estimate(|m| {
                    let t = pressure_tensor(&m[p..p + 15], m[l.dt], vol);
                    match o {
                        Observable::Pressure => (t[0][0] + t[1][1] + t[2][2]) / 3.0,
                        Observable::Stress(a, b) => t[a as usize][b as usize],
                        Observable::Viscosity if gamma > 0.0 => -t[0][1] / gamma,
                        Observable::N1 => t[0][0] - t[1][1],
                        Observable::N2 => t[1][1] - t[2][2],
                        _ => f64::NAN,
                    }
                })
            }
            None => nan,
        },
        _ => nan,
    }
}

/// The bins of the tail fit of the histogram at `h` (`vdf::tail_mask`), from the mean of all
/// samples.
fn fit_bins(h: usize, blocks: &Blocks, n: f64) -> Vec<bool> {
    let mean = blocks.mean();
    let p = folded(&mean[h..h + VDF_BINS]);
    let samples = blocks.samples() as f64;
    let counts: Vec<f64> = p
        .iter()
        .map(|v| 2.0 * v * bin_width() * n * samples)
        .collect();
    tail_mask(&p, &counts)
}

/// The symmetrised pressure tensor from the kinetic sums `Σ C_a C_b / V` (xx, yy, zz, xy, xz,
/// yz) and the mean collisional virial increment `Σ r_ij,a J_b` per sample interval `dt`:
/// `P_ab = Σ C_a C_b / V − Σ r_ij,a J_b / (V dt)`, with `r_ij` from i to j and `J` the impulse on
/// i (Allen & Tildesley, Eq. 2.62 for impulsive forces).
pub fn pressure_tensor(p: &[f64], dt: f64, vol: f64) -> [[f64; 3]; 3] {
    let kin = [[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]];
    let vir = &p[6..15];
    let mut t = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            let v = 0.5 * (vir[3 * a + b] + vir[3 * b + a]);
            t[a][b] = kin[a][b] - v / (vol * dt);
        }
    }
    t
}

/// Every curve of the run: velocity distributions, D(x), tail data, cell statistics,
/// profiles, g(r), correlations and the evolution.
pub fn curves(lay: &Layout, blocks: &Blocks, scene: &Scene, evolution: &[[f64; 5]]) -> Curves {
    let mut out = Curves::new();
    let n = scene.n as f64;
    let l = scene.box_length();
    let vol = l * l * l;
    let w = bin_width();
    if lay.hist.iter().any(Option::is_some) {
        let x: Vec<f64> = (0..VDF_BINS).map(bin_centre).collect();
        let low: Vec<usize> = (0..VDF_BINS)
            .filter(|&b| bin_centre(b).abs() <= 4.0)
            .collect();
        let mut vdf_c = Curve::new("x", x);
        let mut dev = Curve::new("x", low.iter().map(|&b| bin_centre(b)).collect());
        let half = VDF_BINS / 2;
        let mut tail = Curve::new(
            "ln_x",
            (0..half).map(|k| ((k as f64 + 0.5) * w).ln()).collect(),
        );
        for c in Comp::ALL {
            let Some(h) = lay.hist[c.index()] else {
                continue;
            };
            let p = blocks.estimate_many(VDF_BINS, |m, o| {
                for (b, v) in o.iter_mut().enumerate() {
                    *v = m[h + b] / w;
                }
            });
            vdf_c.column(c.name(), &p);
            // Eq. 18: the histogram's mean density over each bin against the Gaussian's mean
            // over the same bin.
            let d = blocks.estimate_many(low.len(), |m, o| {
                for (k, &b) in low.iter().enumerate() {
                    o[k] = deviation(m[h + b], bin_centre(b), w);
                }
            });
            dev.column(c.name(), &d);
            // The inset of Fig. 7: ln(−ln(P/P(0))), a line of slope +α in ln x for
            // P ∝ exp(−δ x^α) (Eq. 21; the paper's label carries a leading minus that its
            // stated slope does not: docs/observables.md).
            let t = blocks.estimate_many(half, |m, o| {
                let f = folded(&m[h..h + VDF_BINS]);
                for (k, v) in o.iter_mut().enumerate() {
                    *v = (-(f[k] / f[0]).ln()).ln();
                }
            });
            tail.column(c.name(), &t);
        }
        out.insert("vdf".into(), vdf_c);
        out.insert("dev".into(), dev);
        out.insert("tail".into(), tail);
    }
    if let Some(cells) = lay.cells {
        let grid = CellGrid::new(scene.n, lay.stat_cells);
        let cw = grid.width();
        let x = (0..CELL_BINS).map(|b| grid.centre(b)).collect();
        let mut c = Curve::new("value/mean", x);
        for (q, name) in ["phi", "T", "theta"].iter().enumerate() {
            let off = cells + q * CELL_BINS;
            let est = blocks.estimate_many(CELL_BINS, |m, o| {
                let total: f64 = m[off..off + CELL_BINS].iter().sum();
                for (b, v) in o.iter_mut().enumerate() {
                    *v = m[off + b] / (total * cw);
                }
            });
            c.column(name, &est);
        }
        out.insert("cells".into(), c);
    }
    if let Some(pr) = lay.profile {
        let nb = lay.profile_bins;
        let bw = l / nb as f64;
        let mut c = Curve::new("y", (0..nb).map(|b| (b as f64 + 0.5) * bw).collect());
        let inertia = scene.inertia;
        let sphere = std::f64::consts::PI / 6.0;
        let names = ["phi", "ux", "T", "theta"];
        for (q, name) in names.iter().enumerate() {
            let est = blocks.estimate_many(nb, |m, o| {
                for (b, v) in o.iter_mut().enumerate() {
                    let base = pr + 4 * b;
                    let frac = m[base];
                    *v = match q {
                        0 => frac * n * sphere / (l * l * bw),
                        1 => m[base + 1] / frac,
                        2 => m[base + 2] / (3.0 * frac),
                        _ => inertia / 12.0 * m[base + 3] / frac,
                    };
                }
            });
            c.column(name, &est);
        }
        out.insert("profile".into(), c);
    }
    if let Some(gr) = lay.gr {
        let nb = lay.gr_bins;
        let dr = lay.gr_dr;
        let shell = |b: usize| {
            let (r0, r1) = (b as f64 * dr, (b + 1) as f64 * dr);
            4.0 / 3.0 * std::f64::consts::PI * (r1.powi(3) - r0.powi(3))
        };
        let x: Vec<f64> = (0..nb).map(|b| (b as f64 + 0.5) * dr).collect();
        let mut c = Curve::new("r", x.clone());
        let est = blocks.estimate_many(nb, |m, o| {
            for (b, v) in o.iter_mut().enumerate() {
                // Eq. 22: pairs per shell over the ideal-gas expectation N(N−1)/(2V) × shell,
                // per sample that counted pairs (slot gr − 1).
                *v = m[gr + b] / m[gr - 1] * 2.0 * vol / (n * (n - 1.0) * shell(b));
            }
        });
        c.column("g", &est);
        out.insert("gr".into(), c);
        for &(a, bcomp, off) in &lay.corr {
            // Normalised by the deviations about the reference of the pair sums (Eq. 23 over
            // σ_a σ_b), whatever the reference of the velocity distributions.
            let (ma, mb) = (lay.corr_moments[a.index()], lay.corr_moments[bcomp.index()]);
            let mut c = Curve::new("r", x.clone());
            let est = blocks.estimate_many(nb, |m, o| {
                let sd = |k: Option<usize>| k.map_or(f64::NAN, |k| (m[k + 1] - m[k] * m[k]).sqrt());
                let norm = sd(ma) * sd(mb);
                for (b, v) in o.iter_mut().enumerate() {
                    // Each pair adds ζ_a(i)ζ_b(j) + ζ_a(j)ζ_b(i): two products.
                    *v = m[off + b] / (2.0 * m[gr + b]) / norm;
                }
            });
            c.column("G", &est);
            out.insert(format!("corr.{}{}", a.name(), bcomp.name()), c);
        }
    }
    if lay.evolution && !evolution.is_empty() {
        let mut c = Curve::new(
            "collisions_per_particle",
            evolution.iter().map(|e| e[0]).collect(),
        );
        for (q, name) in ["time", "T", "theta", "lambda"].iter().enumerate() {
            c.y.insert((*name).into(), evolution.iter().map(|e| e[q + 1]).collect());
        }
        out.insert("evolution".into(), c);
    }
    out
}
