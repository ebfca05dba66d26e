//! Where each primitive average sits in a sample vector, for the observables of a scene.
//!
//! A sample is one flat `Vec<f64>`: the scalars every run records (T, θ, Λ and the time and
//! collision increments), then only the blocks the requested observables need (moments of a
//! component, its histogram, the pressure sums, cell and profile histograms, g(r) shells).
//! An observable that was not asked for has no block and costs nothing.

use super::{Comp, Observable, ObservableSet};
use crate::params::Scene;

/// Number of velocity components.
pub const COMPONENTS: usize = 6;
/// Velocity histograms span `[−VDF_XMAX, VDF_XMAX]` standard deviations.
pub const VDF_XMAX: f64 = 10.0;
/// Bins of a velocity histogram (width 0.1 σ).
pub const VDF_BINS: usize = 200;
/// Cell-statistics histograms span at least `[0, CELL_XMAX)` times the mean.
pub const CELL_XMAX: f64 = 4.0;
/// Bins of a cell-statistics histogram.
pub const CELL_BINS: usize = 80;

/// The bins of the cell histograms of Fig. 2, in units of the mean: each holds `per_bin` whole
/// sphere counts, the fewest that make it at least `CELL_XMAX / CELL_BINS` wide, with edges at
/// `(b · per_bin − ½)/⟨n_k⟩`, so that count `n` falls in bin `⌊n / per_bin⌋` and every bin of
/// `φ_k/φ` holds as many possible counts as the next. (Bins of a fixed 0.05 against counts
/// 1/15.6 apart, the paper's 15.6 spheres per cell, left one bin in five empty and the others
/// 1.28 times too high.) `T_k/T` and `θ_k/θ` take the same bins; as they are never negative,
/// their first bin is filled over `[0, (k − ½)/⟨n_k⟩)` only, and reads low by that share of
/// its width where their density is ~0 anyway.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellGrid {
    /// Sphere counts per bin.
    pub per_bin: f64,
    /// Mean count of a cell, `N / stat_cells³`.
    pub mean_count: f64,
}

impl CellGrid {
    /// The grid for `n` spheres in `stat_cells³` cells.
    pub fn new(n: usize, stat_cells: usize) -> Self {
        let mean_count = n as f64 / (stat_cells as f64).powi(3);
        let per_bin = (CELL_XMAX / CELL_BINS as f64 * mean_count).ceil().max(1.0);
        CellGrid {
            per_bin,
            mean_count,
        }
    }

    /// Width of a bin, in units of the mean.
    pub fn width(&self) -> f64 {
        self.per_bin / self.mean_count
    }

    /// The bin of a value (in units of the mean), if within the histogram.
    pub fn bin(&self, x: f64) -> Option<usize> {
        let b = ((x * self.mean_count + 0.5) / self.per_bin).floor();
        (b >= 0.0 && b < CELL_BINS as f64).then_some(b as usize)
    }

    /// Centre of bin `b`, in units of the mean.
    pub fn centre(&self, b: usize) -> f64 {
        (b as f64 * self.per_bin + 0.5 * (self.per_bin - 1.0)) / self.mean_count
    }
}
/// The pair loop of g(r) and the correlations runs at one sample in this many: structure
/// varies slowly, and the loop costs more than the rest of a sample.
pub const PAIR_EVERY: u64 = 8;

/// Offsets of the primitives of one scene's samples.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Length of a sample.
    pub dim: usize,
    /// Instantaneous T, θ, Λ.
    pub t: usize,
    /// θ.
    pub theta: usize,
    /// Λ.
    pub lambda: usize,
    /// Time since the previous sample.
    pub dt: usize,
    /// Collisions since the previous sample.
    pub dcoll: usize,
    /// Sliding collisions since the previous sample.
    pub dslide: usize,
    /// Energy dissipated since the previous sample.
    pub ddiss: usize,
    /// Raw moments `⟨ζ^n⟩`, n = 1…4, of each component (when needed).
    pub moments: [Option<usize>; COMPONENTS],
    /// Velocity histogram of each component (when needed), fractions of spheres per bin.
    pub hist: [Option<usize>; COMPONENTS],
    /// Kinetic stress `Σ C_a C_b / V` (xx, yy, zz, xy, xz, yz), then the collisional virial
    /// increments `Σ r_ij,a J_b` (9, row-major).
    pub pressure: Option<usize>,
    /// Histograms of local φ/⟨φ⟩, T/⟨T⟩, θ/⟨θ⟩ over the statistics cells.
    pub cells: Option<usize>,
    /// Per y-bin: fraction of spheres, Σ v_x, Σ C², Σ Ω² (all over N).
    pub profile: Option<usize>,
    /// Pair counts per shell of g(r), after a slot counting the samples that ran the pair
    /// loop (one in [`PAIR_EVERY`]).
    pub gr: Option<usize>,
    /// Pair sums of ζ_a ζ_b per shell, one block per pair of `corr`.
    pub corr: Vec<(Comp, Comp, usize)>,
    /// `⟨ζ⟩` and `⟨ζ²⟩` of each component of `corr`, with the reference of its pair sums (the
    /// imposed profile, the mean spin): they normalise the correlations. The first two
    /// moments of `moments`, unless the velocity distributions use the cell means.
    pub corr_moments: [Option<usize>; COMPONENTS],
    /// Statistics cells per side (Fig. 2 and the Eq. 17 reference).
    pub stat_cells: usize,
    /// Bins of the y-profiles.
    pub profile_bins: usize,
    /// Shells of g(r) and their width.
    pub gr_bins: usize,
    /// Shell width of g(r).
    pub gr_dr: f64,
    /// Whether the velocity distributions use the cell-wise means of Eq. 17.
    pub vdf_cell_reference: bool,
    /// Whether the evolution curve is recorded.
    pub evolution: bool,
}

impl Layout {
    /// The layout of a scene's samples.
    pub fn new(set: &ObservableSet, scene: &Scene) -> Layout {
        let mut dim = 0;
        let mut take = |k: usize| {
            let o = dim;
            dim += k;
            o
        };
        let (t, theta, lambda) = (take(1), take(1), take(1));
        let (dt, dcoll, dslide, ddiss) = (take(1), take(1), take(1), take(1));
        // Smooth spheres never change their spins: nothing about the spins' distribution is
        // sampled (their statistics are not measured, and their curves have no spin columns).
        let sampled = |c: Comp| scene.is_rough() || c.index() < 3;
        let needs_hist = |c: Comp| {
            sampled(c)
                && (set.has(Observable::Alpha(c))
                    || set.has(Observable::Delta(c))
                    || set.has(Observable::TailMax(c))
                    || set.has(Observable::Vdf))
        };
        let corr_pairs: Vec<(Comp, Comp)> = set
            .iter()
            .filter_map(|o| match o {
                Observable::Corr(a, b) if sampled(a) && sampled(b) => Some((a, b)),
                _ => None,
            })
            .collect();
        let cell_reference = scene.vdf_reference == crate::params::VdfReference::Cells;
        let in_corr = |c: Comp| corr_pairs.iter().any(|&(a, b)| a == c || b == c);
        let needs_moments = |c: Comp| {
            sampled(c)
                && (set.has(Observable::Kurtosis(c))
                    || needs_hist(c)
                    || (in_corr(c) && !cell_reference))
        };
        let moments = Comp::ALL.map(|c| needs_moments(c).then(|| take(4)));
        let corr_moments = Comp::ALL.map(|c| {
            in_corr(c).then(|| {
                if cell_reference {
                    take(2)
                } else {
                    moments[c.index()].expect("the moments of a correlated component")
                }
            })
        });
        let hist = Comp::ALL.map(|c| needs_hist(c).then(|| take(VDF_BINS)));
        let pressure_obs = set.any(|o| {
            matches!(
                o,
                Observable::Pressure
                    | Observable::Stress(..)
                    | Observable::Viscosity
                    | Observable::N1
                    | Observable::N2
            )
        });
        let pressure = pressure_obs.then(|| take(6 + 9));
        let cells = set.has(Observable::Cells).then(|| take(3 * CELL_BINS));
        let profile_bins = scene.profile_bins;
        let profile = set.has(Observable::Profile).then(|| take(4 * profile_bins));
        let rmax = scene.gr_rmax.min(0.5 * scene.box_length());
        let gr_dr = scene.gr_dr;
        let gr_bins = ((rmax / gr_dr).floor() as usize).max(1);
        let needs_pairs = set.has(Observable::Gr) || !corr_pairs.is_empty();
        let gr = needs_pairs.then(|| take(gr_bins + 1) + 1);
        let corr = corr_pairs
            .into_iter()
            .map(|(a, b)| (a, b, take(gr_bins)))
            .collect();
        Layout {
            dim,
            t,
            theta,
            lambda,
            dt,
            dcoll,
            dslide,
            ddiss,
            moments,
            hist,
            pressure,
            cells,
            profile,
            gr,
            corr,
            corr_moments,
            stat_cells: scene.stat_cells,
            profile_bins,
            gr_bins,
            gr_dr,
            vdf_cell_reference: cell_reference,
            evolution: set.has(Observable::Evolution),
        }
    }

    /// Whether the pair loop of g(r) and the correlations runs.
    pub fn needs_pairs(&self) -> bool {
        self.gr.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every whole count `n` falls in bin `⌊n/k⌋`, each bin holds `k` counts, the centre is
    /// their mean, and the bins reach 4 times the mean: at the paper's 15.6 spheres per cell
    /// (k = 1), at 125 (k = 7) and at 1953 (k = 98, N = 10^6 in 8³ cells).
    #[test]
    fn cell_bins_hold_whole_counts() {
        for (n, cells) in [(8000, 8), (8000, 4), (1_000_000, 8)] {
            let g = CellGrid::new(n, cells);
            let k = g.per_bin as usize;
            assert!(g.width() >= CELL_XMAX / CELL_BINS as f64);
            assert!(CELL_BINS as f64 * g.width() >= CELL_XMAX);
            for count in 0..(CELL_BINS * k) {
                let b = g.bin(count as f64 / g.mean_count);
                assert_eq!(b, Some(count / k), "count {count} of mean {}", g.mean_count);
            }
            assert_eq!(g.bin((CELL_BINS * k) as f64 / g.mean_count), None);
            for b in [0, 1, 37] {
                let mean = (b * k..(b + 1) * k).sum::<usize>() as f64 / k as f64;
                assert!((g.centre(b) * g.mean_count - mean).abs() < 1e-9);
            }
        }
        assert_eq!(CellGrid::new(8000, 8).per_bin, 1.0);
        assert_eq!(CellGrid::new(8000, 4).per_bin, 7.0);
        assert_eq!(CellGrid::new(1_000_000, 8).per_bin, 98.0);
    }
}
