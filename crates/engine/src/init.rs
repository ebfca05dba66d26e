//! The initial state (SPEC §2.1): random non-overlapping positions, Gaussian velocities about
//! the shear profile, Gaussian spins, all from the scene's seed.
//!
//! Positions: random sequential insertion, checked against the spheres already placed in the
//! neighbour grid, up to φ ≈ 0.35 (well below its jamming limit ≈ 0.38); denser scenes start
//! from the sites of an FCC lattice taken in random order, which melts at any fluid density.

use rand::seq::SliceRandom;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::boundary::Boundary;
use crate::cells::{Cells, Scan, NONE};
use crate::error::SceneError;
use crate::vec3::{norm2, sub, V3};

/// Volume fraction above which the lattice start is used.
const RANDOM_INSERTION_MAX_PHI: f64 = 0.35;

/// The densest start of `n` spheres: the FCC lattice of the smallest `k` with `4k³ ≥ n` sites
/// has spacing `a = L/k` and fits when its nearest sites, `a/√2` apart, are a diameter apart:
/// `φ ≤ nπ/(12√2 k³)` (0.7405, close packing, when `n = 4k³`).
pub fn densest_start(n: usize) -> f64 {
    let k = lattice_side(n) as f64;
    n as f64 * std::f64::consts::PI / (12.0 * std::f64::consts::SQRT_2 * k * k * k)
}

/// Whether an initial state of `n` spheres at `phi` can be built, decided without building
/// it: random insertion up to `RANDOM_INSERTION_MAX_PHI` (falling back on the lattice,
/// which fits there for all but the smallest `n`), the lattice above.
pub fn check_start(n: usize, phi: f64) -> Result<(), SceneError> {
    if phi > RANDOM_INSERTION_MAX_PHI && phi > densest_start(n) * (1.0 - 1e-6) {
        return Err(SceneError::NoInitialState {
            n,
            phi,
            max: densest_start(n),
        });
    }
    Ok(())
}

/// Sites per side of the FCC start: the smallest `k` with `4k³ ≥ n`.
fn lattice_side(n: usize) -> usize {
    let mut k = 1usize;
    while 4 * k * k * k < n {
        k += 1;
    }
    k
}

/// Random non-overlapping positions of `n` unit spheres in the box of edge `l`.
pub fn positions(
    n: usize,
    l: f64,
    phi: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> Result<Vec<V3>, SceneError> {
    if phi <= RANDOM_INSERTION_MAX_PHI {
        // Cells at least one diameter wide, so that an overlap lies in the 27 cells around; and
        // no more of them than about 2n, so that the grid grows with n rather than with the
        // volume (at φ = 0.01 unit cells would be 50 per sphere, 2.5 times the engine's
        // memory). The test is exact whatever the width: the positions do not depend on it.
        let m = (l.floor() as usize).min(insertion_cells_per_side(n)).max(1);
        if let Some(p) = random_insertion(n, l, m, rng) {
            return Ok(p);
        }
    }
    lattice(n, l, rng).ok_or(SceneError::NoInitialState {
        n,
        phi,
        max: densest_start(n),
    })
}

/// Random sequential insertion over a grid of `m³` cells (of width `l/m ≥ 1`).
fn random_insertion(n: usize, l: f64, m: usize, rng: &mut Xoshiro256PlusPlus) -> Option<Vec<V3>> {
    let mut cells = Cells::new(m, l, n);
    let bnd = Boundary::new(l, 0.0, m);
    let mut pos: Vec<V3> = Vec::with_capacity(n);
    let max_tries = 1000 * n + 10_000;
    let mut tries = 0;
    while pos.len() < n {
        tries += 1;
        if tries > max_tries {
            return None;
        }
        let r = [
            rng.gen_range(0.0..l),
            rng.gen_range(0.0..l),
            rng.gen_range(0.0..l),
        ];
        let c = cells.cell_of(r);
        let mut free = true;
        cells.for_each_neighbour(c, Scan::Full, &bnd, 0.0, |cell, shift, _| {
            let mut p = cells.head(cell);
            while free && p != NONE {
                let q = pos[p as usize];
                let d = sub([q[0] + shift[0], q[1] + shift[1], q[2] + shift[2]], r);
                // A small margin keeps the first predictions away from rounding.
                if norm2(d) < 1.0 + 1e-9 {
                    free = false;
                }
                p = cells.next(p);
            }
        });
        if free {
            let idx = cells.index(c);
            cells.insert(pos.len() as u32, idx);
            pos.push(r);
        }
    }
    Some(pos)
}

/// Cells per side of the insertion grid for `n` spheres: the cube root of `2n`, rounded up.
fn insertion_cells_per_side(n: usize) -> usize {
    let mut m = (2.0 * n as f64).cbrt().ceil() as usize;
    while m > 1 && (m - 1).pow(3) >= 2 * n {
        m -= 1;
    }
    while m.pow(3) < 2 * n {
        m += 1;
    }
    m
}

/// FCC sites of the smallest lattice with at least `n` sites, in random order.
fn lattice(n: usize, l: f64, rng: &mut Xoshiro256PlusPlus) -> Option<Vec<V3>> {
    let k = lattice_side(n);
    let a = l / k as f64;
    if a / std::f64::consts::SQRT_2 < 1.0 + 1e-9 {
        return None;
    }
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let mut sites = Vec::with_capacity(4 * k * k * k);
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                for b in &basis {
                    sites.push([
                        (x as f64 + b[0] + 0.25) * a,
                        (y as f64 + b[1] + 0.25) * a,
                        (z as f64 + b[2] + 0.25) * a,
                    ]);
                }
            }
        }
    }
    sites.shuffle(rng);
    sites.truncate(n);
    Some(sites)
}

/// Gaussian vectors of variance `var` per component, with their mean removed.
pub fn gaussian_vectors(n: usize, var: f64, rng: &mut Xoshiro256PlusPlus) -> Vec<V3> {
    let s = var.sqrt();
    let mut out: Vec<V3> = (0..n)
        .map(|_| {
            let g: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(rng));
            [s * g[0], s * g[1], s * g[2]]
        })
        .collect();
    let mut mean = [0.0; 3];
    for v in &out {
        for a in 0..3 {
            mean[a] += v[a] / n as f64;
        }
    }
    for v in &mut out {
        for a in 0..3 {
            v[a] -= mean[a];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn min_distance(p: &[V3], l: f64) -> f64 {
        let mut best = f64::INFINITY;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let mut d = sub(p[j], p[i]);
                for x in &mut d {
                    *x -= l * (*x / l).round();
                }
                best = best.min(norm2(d).sqrt());
            }
        }
        best
    }

    #[test]
    fn insertion_positions_do_not_depend_on_the_grid() {
        // Unit cells (what the grid was) and the grid of about 2n cells, at φ = 0.01 and 0.05.
        for &(n, phi) in &[(400usize, 0.01), (400, 0.05)] {
            let l = (n as f64 * std::f64::consts::PI / (6.0 * phi)).cbrt();
            let m = insertion_cells_per_side(n).min(l.floor() as usize);
            let start = |m| {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
                random_insertion(n, l, m, &mut rng).unwrap()
            };
            assert_ne!(
                m,
                l.floor() as usize,
                "n {n} phi {phi}: the two grids differ"
            );
            assert_eq!(start(l.floor() as usize), start(m), "n {n} phi {phi}");
        }
        for n in [1usize, 2, 3, 4, 5, 1000, 123_457, 1_000_000] {
            let m = insertion_cells_per_side(n);
            assert!(m.pow(3) >= 2 * n && (m - 1).pow(3) < 2 * n, "n {n}: m {m}");
        }
    }

    #[test]
    fn random_and_lattice_starts_do_not_overlap() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        for &(n, phi) in &[(500usize, 0.01), (500, 0.3), (500, 0.5)] {
            let l = (n as f64 * std::f64::consts::PI / (6.0 * phi)).cbrt();
            let p = positions(n, l, phi, &mut rng).unwrap();
            assert_eq!(p.len(), n);
            assert!(min_distance(&p, l) >= 1.0, "n {n} phi {phi}");
            assert!(p.iter().all(|r| r.iter().all(|&x| (0.0..l).contains(&x))));
        }
    }

    /// The check made when a scene is validated agrees with the start itself: just below the
    /// densest start of `n` spheres the lattice is built (without overlaps), just above it
    /// is refused; at `n = 4k³` that density is close packing, `π/(3√2)`.
    #[test]
    fn the_densest_start_is_where_the_lattice_stops_fitting() {
        let close_packing = std::f64::consts::PI / (3.0 * std::f64::consts::SQRT_2);
        assert!((densest_start(4 * 27) - close_packing).abs() < 1e-12);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        for n in [20usize, 32, 100, 108, 250, 500] {
            let max = densest_start(n);
            for (phi, fits) in [(max * (1.0 - 1e-4), true), (max * (1.0 + 1e-4), false)] {
                if phi >= crate::params::PHI_MAX || phi <= RANDOM_INSERTION_MAX_PHI {
                    continue;
                }
                let l = (n as f64 * std::f64::consts::PI / (6.0 * phi)).cbrt();
                let built = positions(n, l, phi, &mut rng);
                assert_eq!(check_start(n, phi).is_ok(), fits, "n {n} phi {phi}");
                assert_eq!(built.is_ok(), fits, "n {n} phi {phi}");
                if let Ok(p) = built {
                    assert!(min_distance(&p, l) >= 1.0, "n {n} phi {phi}");
                }
            }
        }
    }
}
