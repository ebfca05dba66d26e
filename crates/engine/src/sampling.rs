//! Samples: the instantaneous primitive averages of the requested observables, taken at equal
//! time intervals (see `observables/layout.rs` for what a sample holds).
//!
//! Spheres are not moved to take a sample: positions are read at the sample time from their
//! own clocks. Everything is O(N) per sample except the pair loop of g(r) and the velocity
//! correlations, which visits pairs closer than `gr_rmax` through a grid of that cell size.

use crate::cells::{Cells, NONE};
use crate::observables::layout::{CellGrid, CELL_BINS, PAIR_EVERY, VDF_BINS, VDF_XMAX};
use crate::observables::Comp;
use crate::particles::Kin;
use crate::sim::Engine;
use crate::vec3::{add, dot, norm2, scale, sub, V3};

/// Component `k` of sphere `i` ([`Comp::index`] order): `C_x, C_y, C_z` from `c`, then
/// `Ω_x, Ω_y, Ω_z` from `om`.
#[inline]
fn component(c: &[V3], om: &[V3], i: usize, k: usize) -> f64 {
    if k < 3 {
        c[i][k]
    } else {
        om[i][k - 3]
    }
}

/// Most points kept in the evolution curve; past it every other point is dropped and the
/// recording stride doubles.
const EVOLUTION_MAX: usize = 4096;

impl Engine {
    /// Records one sample (statistics after the transient only; evolution from the start).
    pub(crate) fn take_sample(&mut self) {
        let coll = self.counters.collisions;
        let steady = coll >= self.discard;
        let evolve = self.lay.evolution && self.evo_count.is_multiple_of(self.evo_stride);
        self.evo_count += 1;
        if steady || evolve {
            let mut s = self.sample(steady);
            let lay = &self.lay;
            if evolve {
                let cpp = 2.0 * coll as f64 / self.scene.n as f64;
                self.evolution
                    .push([cpp, self.time(), s[lay.t], s[lay.theta], s[lay.lambda]]);
                if self.evolution.len() >= EVOLUTION_MAX {
                    let kept: Vec<[f64; 5]> = self.evolution.iter().step_by(2).copied().collect();
                    self.evolution = kept;
                    self.evo_stride *= 2;
                }
            }
            if steady {
                let (c, last) = (&self.counters, &self.last_counters);
                s[lay.dt] = self.now - self.last_sample_t;
                s[lay.dcoll] = (c.collisions - last.collisions) as f64;
                s[lay.dslide] = (c.sliding - last.sliding) as f64;
                s[lay.ddiss] = c.dissipated - last.dissipated;
                if let Some(p) = lay.pressure {
                    for k in 0..9 {
                        s[p + 6 + k] = c.virial[k] - last.virial[k];
                    }
                }
                self.blocks.push(&s);
                self.counters.samples += 1;
            }
        }
        // The interval is the mean free time of the last synchronisation interval (`sync`). A
        // gas that cools in between (the homogeneous cooling state of rough spheres loses
        // most of its energy within that interval) makes its collisions ever rarer, and
        // samples at a fixed interval would come to outnumber them without bound. So when an
        // interval brought fewer than an eighth of the N/2 collisions expected, the interval
        // follows the rate just seen, at most doubling at a time. A steady gas never comes
        // near that (it brings N/2 ± √N), so its samples are those of a fixed interval.
        let dc = self.counters.collisions - self.last_counters.collisions;
        let half_n = self.scene.n as f64 / 2.0;
        if (dc as f64) < half_n / 8.0 {
            let seen = (self.now - self.last_sample_t) * half_n / (dc.max(1) as f64);
            self.dt_sample = seen.clamp(self.dt_sample, 2.0 * self.dt_sample);
        }
        self.last_sample_t = self.now;
        self.last_counters = self.counters.clone();
        self.next_sample = self.now + self.dt_sample;
    }

    /// Peculiar velocity `C = v − u_x(y) e_x` of a sphere now.
    #[inline]
    pub(crate) fn peculiar(&self, k: &Kin) -> V3 {
        let y = k.r[1] + k.v[1] * (self.now - k.t);
        [k.v[0] - self.bnd.profile(y), k.v[1], k.v[2]]
    }

    /// The instantaneous primitives; with `full` false only T, θ and Λ (for the evolution).
    pub(crate) fn sample(&self, full: bool) -> Vec<f64> {
        let lay = &self.lay;
        let mut s = vec![0.0; lay.dim];
        let n = self.scene.n;
        let nf = n as f64;
        let l = self.bnd.length();
        let vol = l * l * l;
        let mut wbar = [0.0; 3];
        for w in &self.spin {
            wbar = add(wbar, *w);
        }
        wbar = scale(1.0 / nf, wbar);
        let c: Vec<V3> = self.kin.iter().map(|k| self.peculiar(k)).collect();
        let om: Vec<V3> = self.spin.iter().map(|w| sub(*w, wbar)).collect();
        // Eqs. 14 and 16.
        let (mut c2, mut w2, mut lam) = (0.0, 0.0, 0.0);
        for (ci, oi) in c.iter().zip(&om) {
            let (cc, ww) = (norm2(*ci), norm2(*oi));
            c2 += cc;
            w2 += ww;
            if cc > 0.0 && ww > 0.0 {
                let d = dot(*ci, *oi);
                lam += d * d / (cc * ww);
            }
        }
        let t_inst = c2 / (3.0 * nf);
        let th_inst = self.scene.inertia / 12.0 * w2 / nf;
        s[lay.t] = t_inst;
        s[lay.theta] = th_inst;
        s[lay.lambda] = lam / nf;
        if !full {
            return s;
        }
        let needs_pos = lay.cells.is_some()
            || lay.profile.is_some()
            || lay.needs_pairs()
            || lay.vdf_cell_reference;
        let pos: Vec<V3> = if needs_pos {
            self.kin
                .iter()
                .map(|k| {
                    let mut r = k.pos_at(self.now);
                    for x in &mut r {
                        *x = x.rem_euclid(l);
                    }
                    r
                })
                .collect()
        } else {
            Vec::new()
        };
        // Velocity components of the distributions: about the profile (those above, not
        // copied), or the cell means.
        let referenced;
        let (zc, zo): (&[V3], &[V3]) = if lay.vdf_cell_reference {
            referenced = self.cell_referenced(&pos, &c, &om);
            (&referenced.0, &referenced.1)
        } else {
            (&c, &om)
        };
        let comp = |i: usize, k: usize| component(zc, zo, i, k);
        for cp in Comp::ALL {
            let k = cp.index();
            let Some(mo) = lay.moments[k] else { continue };
            let mut m = [0.0; 4];
            for i in 0..n {
                let x = comp(i, k);
                let x2 = x * x;
                m[0] += x;
                m[1] += x2;
                m[2] += x2 * x;
                m[3] += x2 * x2;
            }
            for q in 0..4 {
                s[mo + q] = m[q] / nf;
            }
            if let Some(h) = lay.hist[k] {
                let sd = (s[mo + 1] - s[mo] * s[mo]).sqrt();
                let width = 2.0 * VDF_XMAX / VDF_BINS as f64;
                for i in 0..n {
                    let b = ((comp(i, k) / sd + VDF_XMAX) / width).floor();
                    if b >= 0.0 && b < VDF_BINS as f64 {
                        s[h + b as usize] += 1.0 / nf;
                    }
                }
            }
        }
        if lay.vdf_cell_reference {
            // The correlations' pair sums take the velocities about the profile and the spins
            // about their mean: so do their deviations.
            for cp in Comp::ALL {
                let k = cp.index();
                let Some(mo) = lay.corr_moments[k] else {
                    continue;
                };
                let (mut m1, mut m2) = (0.0, 0.0);
                for i in 0..n {
                    let x = component(&c, &om, i, k);
                    m1 += x;
                    m2 += x * x;
                }
                s[mo] = m1 / nf;
                s[mo + 1] = m2 / nf;
            }
        }
        if let Some(p) = lay.pressure {
            let mut kin = [0.0; 6];
            for ci in &c {
                kin[0] += ci[0] * ci[0];
                kin[1] += ci[1] * ci[1];
                kin[2] += ci[2] * ci[2];
                kin[3] += ci[0] * ci[1];
                kin[4] += ci[0] * ci[2];
                kin[5] += ci[1] * ci[2];
            }
            for q in 0..6 {
                s[p + q] = kin[q] / vol;
            }
        }
        if let Some(off) = lay.cells {
            self.cell_pdfs(
                &pos,
                &c,
                &om,
                t_inst,
                th_inst,
                &mut s[off..off + 3 * CELL_BINS],
            );
        }
        if let Some(off) = lay.profile {
            let nb = lay.profile_bins;
            for i in 0..n {
                let b = ((pos[i][1] / l * nb as f64) as usize).min(nb - 1);
                let base = off + 4 * b;
                s[base] += 1.0 / nf;
                s[base + 1] += self.kin[i].v[0] / nf;
                s[base + 2] += norm2(c[i]) / nf;
                s[base + 3] += norm2(om[i]) / nf;
            }
        }
        if lay.needs_pairs() && self.counters.samples.is_multiple_of(PAIR_EVERY) {
            s[lay.gr.expect("pairs without g(r)") - 1] = 1.0;
            self.pair_loop(&pos, &c, &om, &mut s);
        }
        s
    }

    /// Statistics cell of a position.
    fn stat_cell(&self, r: V3) -> usize {
        let g = self.lay.stat_cells;
        let l = self.bnd.length();
        let idx = |x: f64| ((x / l * g as f64) as usize).min(g - 1);
        (idx(r[2]) * g + idx(r[1])) * g + idx(r[0])
    }

    /// Velocities and spins about the means of each sphere's statistics cell (Eq. 17), of the
    /// peculiar velocities `c` about the imposed profile and the spins `om` about their mean:
    /// `C = v − ⟨v⟩_k − γ(y − ȳ_k) e_x`. Eq. 17 as printed, `v − ⟨v⟩_k`, keeps the imposed
    /// shear across the cell in `C_x`, a uniform spread of variance `γ²w²/12` (7.3 at the
    /// paper's cells of w = 9.35 d) that is a property of the cells, not of the gas; taking
    /// the means of `c` removes it. The spins differ from `om` by a constant, so their cell
    /// means are the same either way.
    fn cell_referenced(&self, pos: &[V3], c: &[V3], om: &[V3]) -> (Vec<V3>, Vec<V3>) {
        let g = self.lay.stat_cells;
        let mut count = vec![0.0; g * g * g];
        let mut vs = vec![[0.0; 3]; g * g * g];
        let mut ws = vec![[0.0; 3]; g * g * g];
        let cells: Vec<usize> = pos.iter().map(|r| self.stat_cell(*r)).collect();
        for (i, &k) in cells.iter().enumerate() {
            count[k] += 1.0;
            vs[k] = add(vs[k], c[i]);
            ws[k] = add(ws[k], om[i]);
        }
        let zc = cells
            .iter()
            .enumerate()
            .map(|(i, &k)| sub(c[i], scale(1.0 / count[k], vs[k])))
            .collect();
        let zo = cells
            .iter()
            .enumerate()
            .map(|(i, &k)| sub(om[i], scale(1.0 / count[k], ws[k])))
            .collect();
        (zc, zo)
    }

    /// Histograms (fractions of cells per bin) of local φ/⟨φ⟩, T/⟨T⟩ and θ/⟨θ⟩ (Fig. 2), over
    /// cells with at least two spheres. A local temperature is the sample variance of the
    /// cell's peculiar velocities `c` (about the imposed profile, so that the shear across the
    /// cell, `γ²w²/36` in T, is not counted as heat) or spins `om` about their cell mean,
    /// divided by `n_k − 1`: the mean was taken from the same spheres, and dividing by `n_k`
    /// would bias `T_k/T` low by `(n_k − 1)/n_k` (0.93 at the paper's 15 spheres per cell).
    fn cell_pdfs(&self, pos: &[V3], c: &[V3], om: &[V3], t: f64, th: f64, out: &mut [f64]) {
        let g = self.lay.stat_cells;
        let nc = g * g * g;
        let (mut cnt, mut v1, mut v2, mut w1, mut w2) = (
            vec![0.0; nc],
            vec![[0.0; 3]; nc],
            vec![0.0; nc],
            vec![[0.0; 3]; nc],
            vec![0.0; nc],
        );
        for (i, r) in pos.iter().enumerate() {
            let k = self.stat_cell(*r);
            let (v, w) = (c[i], om[i]);
            cnt[k] += 1.0;
            v1[k] = add(v1[k], v);
            v2[k] += norm2(v);
            w1[k] = add(w1[k], w);
            w2[k] += norm2(w);
        }
        let grid = CellGrid::new(self.scene.n, g);
        let mut bin = |q: usize, x: f64| {
            if let Some(b) = grid.bin(x) {
                out[q * CELL_BINS + b] += 1.0 / nc as f64;
            }
        };
        for k in 0..nc {
            bin(0, cnt[k] / grid.mean_count);
            if cnt[k] >= 2.0 {
                let dof = cnt[k] - 1.0;
                let tk = (v2[k] - norm2(v1[k]) / cnt[k]) / (3.0 * dof);
                let thk = self.scene.inertia / 12.0 * (w2[k] - norm2(w1[k]) / cnt[k]) / dof;
                bin(1, tk / t);
                bin(2, thk / th);
            }
        }
    }

    /// Pairs closer than `gr_rmax`, through a grid of cells at least that wide: shell counts
    /// of g(r) and the pair sums of the requested velocity correlations.
    fn pair_loop(&self, pos: &[V3], c: &[V3], om: &[V3], s: &mut [f64]) {
        let lay = &self.lay;
        let n = pos.len();
        let l = self.bnd.length();
        let nb = lay.gr_bins;
        let rmax = nb as f64 * lay.gr_dr;
        let gr = lay.gr.expect("pair loop without g(r)");
        let value = |i: usize, k: Comp| component(c, om, i, k.index());
        let visit = |i: usize, j: usize, s: &mut [f64]| {
            let mut dr = sub(pos[j], pos[i]);
            let mut dv = [0.0; 3];
            self.bnd.nearest_image(&mut dr, &mut dv, self.now);
            let r2 = norm2(dr);
            if r2 < rmax * rmax {
                let b = ((r2.sqrt() / lay.gr_dr) as usize).min(nb - 1);
                s[gr + b] += 1.0;
                for &(a, bc, off) in &lay.corr {
                    s[off + b] += value(i, a) * value(j, bc) + value(j, a) * value(i, bc);
                }
            }
        };
        let m = (l / rmax).floor() as usize;
        if m < 3 {
            for i in 0..n {
                for j in i + 1..n {
                    visit(i, j, s);
                }
            }
            return;
        }
        let mut grid = Cells::new(m, l, n);
        let coords: Vec<[usize; 3]> = pos.iter().map(|r| grid.cell_of(*r)).collect();
        for (i, cc) in coords.iter().enumerate() {
            let idx = grid.index(*cc);
            grid.insert(i as u32, idx);
        }
        let sheared = self.bnd.sheared();
        let mi = m as isize;
        for (i, cc) in coords.iter().enumerate() {
            for dz in -1..=1isize {
                let z = (cc[2] as isize + dz).rem_euclid(mi) as usize;
                for dy in -1..=1isize {
                    let yy = cc[1] as isize + dy;
                    let y = yy.rem_euclid(mi) as usize;
                    // Across a sheared face the facing row slides: visit all of it.
                    let across = sheared && (yy < 0 || yy >= mi);
                    let xs: Vec<usize> = if across {
                        (0..m).collect()
                    } else {
                        (-1..=1isize)
                            .map(|dx| (cc[0] as isize + dx).rem_euclid(mi) as usize)
                            .collect()
                    };
                    for x in xs {
                        let mut p = grid.head(grid.index([x, y, z]));
                        while p != NONE {
                            if (p as usize) > i {
                                visit(i, p as usize, s);
                            }
                            p = grid.next(p);
                        }
                    }
                }
            }
        }
    }
}
