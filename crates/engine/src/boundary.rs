//! Lees–Edwards boundary conditions for uniform shear (Lees & Edwards 1972, paper Ref. 52).
//!
//! Streamwise x, gradient y, vorticity z; the box `[0, L)³` is periodic in x and z. The image
//! of the box above (y + L) slides with velocity `+γL` in x: its offset is
//!
//! ```text
//! δ(t) = δ0 + γ L t        (mod L)
//! ```
//!
//! so a sphere leaving through the top face (y = L) re-enters at `y − L`, `x − δ`, with
//! `v_x − γL`, and one leaving through the bottom the other way. The imposed profile is
//! `u_x(y) = γ (y − L/2)`. Four operations live here: the offset at a time, the wrap of a
//! sphere crossing a y face, the nearest image of a pair, and the rebase of the clock.
//!
//! The offset also sets which cells face each other (see `cells.rs`). With cells fixed in the
//! box (the lab frame), only the y faces slide: the integer `epoch` counts how many cell widths
//! `w` the offset has advanced. With cells that move with the mean flow (the co-moving frame:
//! row `cy` of cells moves at `u_x` of its centre, `(cy + ½ − M/2) γ w`), every pair of
//! adjacent rows slides by `D(t) = δ_total(t)/M`, the sheared face included. A sphere reaches
//! `d` beyond its cell, `ρ = d/w ≤ 1` cell widths (the reach), so a column of the row above
//! comes within reach of a column of this row when `D/w + ρ` passes an integer: `epoch` counts
//! those, `epoch = ⌊δ_total/L + ρ⌋`, and the fraction `F = δ_total/L + ρ − epoch` says which of
//! the columns in reach are still there ([`Slide`]). Either way `epoch` is changed only by the
//! engine's epoch events, never recomputed from `δ`, so that the neighbour windows and the
//! events agree exactly.

use serde::{Deserialize, Serialize};

use crate::vec3::V3;

/// Fewest cells per side for cells that move with the mean flow: the neighbour windows of a
/// cell then never reach the same column twice, and the nearest x image of a pair in them is
/// unique (they span less than `L/2`). Smaller grids keep their cells fixed in the box.
pub const COMOVING_MIN_CELLS: usize = 7;

/// How far a row of cells has slid against the row below it, as the neighbour windows need it
/// (see `cells.rs`): the row above is seen from column `cx` through columns
/// `cx − k − 1 … cx − k + near`, the row below through `cx + k − near … cx + k + 1` (mod M).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slide {
    /// Columns slid: `epoch mod M` (co-moving), or one more than `k()`, the cells the sheared
    /// face has passed (lab frame, `1 ≤ k ≤ M`).
    pub k: usize,
    /// Columns in reach on the near side: 2 in the lab frame and for cells of one diameter;
    /// 0, 1 or 2 in the co-moving frame, by the fraction of a column slid.
    pub near: usize,
}

/// Lees–Edwards state: box edge, shear, and the image offset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Boundary {
    l: f64,
    /// `γ L`: the velocity jump across a y face.
    gl: f64,
    /// Cell width `w = L/M` of the neighbour grid.
    w: f64,
    /// Cells per side `M`.
    m: usize,
    /// Offset at clock time 0 (since the last rebase), in `[0, L)` right after a rebase.
    delta0: f64,
    /// Lab frame: cell widths the offset has passed, `epoch · w ≤ δ(t) < (epoch + 1) w`.
    /// Co-moving frame: `epoch ≤ δ_total(t)/L + reach < epoch + 1`.
    epoch: u64,
    /// Co-moving frame: how far a sphere reaches beyond its cell, in cell widths, `d/w` with a
    /// margin for rounding, at most 1 (see the module documentation). 1 in the lab frame.
    reach: f64,
    /// `epoch mod M`, and the box lengths `δ_eff` takes off the offset (`⌊epoch/M⌋` in the lab
    /// frame, `epoch` co-moving): kept with `epoch`, so that the event loop never divides.
    k: usize,
    wraps: f64,
    /// Cells move with the mean flow (see the module documentation).
    comoving: bool,
    /// `1/L`, for wraps without a division.
    inv_l: f64,
    /// `1/M`, for the row offsets and velocities without a division.
    inv_m: f64,
}

impl Boundary {
    /// Cells per side of the grid it was made for.
    pub(crate) fn cells_per_side(&self) -> usize {
        self.m
    }

    /// A boundary for box edge `l`, shear rate `gamma` and a grid of `m` cells per side.
    pub fn new(l: f64, gamma: f64, m: usize) -> Self {
        Boundary {
            l,
            gl: gamma * l,
            w: l / m as f64,
            m,
            delta0: 0.0,
            epoch: 0,
            reach: 1.0,
            k: 0,
            wraps: 0.0,
            comoving: false,
            inv_l: 1.0 / l,
            inv_m: 1.0 / m as f64,
        }
    }

    /// The same boundary for cells that move with the mean flow (needs shear and
    /// [`COMOVING_MIN_CELLS`] cells per side).
    pub fn new_comoving(l: f64, gamma: f64, m: usize) -> Self {
        assert!(
            gamma != 0.0 && m >= COMOVING_MIN_CELLS,
            "co-moving cells need shear and m ≥ {COMOVING_MIN_CELLS}"
        );
        let lab = Boundary::new(l, gamma, m);
        // The diameter is 1. The margin (10^-6 of a cell) is far above the rounding of
        // positions and times, so a sphere a rounding error outside its cell is still seen.
        let reach = (1.0 / lab.w + 1e-6).min(1.0);
        let mut b = Boundary {
            comoving: true,
            reach,
            ..lab
        };
        // `⌊δ_total/L + reach⌋` at δ_total = 0.
        b.set_epoch(reach.floor() as u64);
        b
    }

    /// Sets the epoch count and what follows from it.
    fn set_epoch(&mut self, epoch: u64) {
        let m = self.m as u64;
        self.epoch = epoch;
        self.k = (epoch % m) as usize;
        self.wraps = if self.comoving { epoch } else { epoch / m } as f64;
    }

    /// True when the cells move with the mean flow.
    #[inline(always)]
    pub fn comoving(&self) -> bool {
        self.comoving
    }

    /// The same boundary (shear rate `gamma`) at clock time 0 on the other grid (fixed cells
    /// for `comoving` false): the same image offset `δ` modulo L, and the epoch count of the
    /// new grid for it. Only at a synchronisation point, when the cells are built again.
    pub fn with_grid(&self, comoving: bool, gamma: f64) -> Boundary {
        let delta = self.reduce(self.delta_eff(0.0));
        let mut b = if comoving {
            Boundary::new_comoving(self.l, gamma, self.m)
        } else {
            Boundary::new(self.l, gamma, self.m)
        };
        b.delta0 = delta;
        let epoch = if comoving {
            (delta * b.inv_l + b.reach).floor()
        } else {
            (delta / b.w).floor().min((b.m - 1) as f64)
        };
        b.set_epoch(epoch as u64);
        b
    }

    /// The x offset of row `cy` of co-moving cells at time `t`, in `[0, L)`: its column `cx`
    /// covers `[s + cx w, s + (cx + 1) w)` (mod L) of the box.
    #[inline(always)]
    pub fn row_shift(&self, cy: usize, t: f64) -> f64 {
        self.reduce(self.row_offset(cy, t))
    }

    /// [`Boundary::row_shift`] before the reduction modulo L.
    #[inline(always)]
    pub fn row_offset(&self, cy: usize, t: f64) -> f64 {
        let m = self.m as f64;
        let a = cy as f64 + 0.5 - 0.5 * m;
        a * (self.delta0 + self.gl * t) * self.inv_m
    }

    /// The nearest periodic image of an x separation `d`, without a branch or a conversion:
    /// `d − L n` with `n` the integer nearest to `d/L`, rounded by adding and taking off
    /// `1.5 · 2^52` (exact for `|d/L| < 2^51`; floating-point arithmetic is never reassociated).
    #[inline(always)]
    pub fn nearest_x(&self, d: f64) -> f64 {
        const ROUND: f64 = 6_755_399_441_055_744.0;
        let n = (d * self.inv_l + ROUND) - ROUND;
        d - n * self.l
    }

    /// `x` modulo L, in `[0, L)`, without the library remainder (or a division).
    #[inline(always)]
    pub fn reduce(&self, x: f64) -> f64 {
        let l = self.l;
        let mut r = x - (x * self.inv_l) as i64 as f64 * l;
        if r < 0.0 {
            r += l;
        }
        if r >= l {
            r -= l;
        }
        r
    }

    /// The x velocity of row `cy` of co-moving cells: the imposed profile at the row centre.
    #[inline(always)]
    pub fn row_velocity(&self, cy: usize) -> f64 {
        let m = self.m as f64;
        self.gl * self.inv_m * (cy as f64 + 0.5 - 0.5 * m)
    }

    /// True when the box is sheared.
    #[inline(always)]
    pub fn sheared(&self) -> bool {
        self.gl != 0.0
    }

    /// `γL`.
    #[inline(always)]
    pub fn gl(&self) -> f64 {
        self.gl
    }

    /// The cell shift `k = epoch mod M` of the cells across the y faces.
    #[inline(always)]
    pub fn k(&self) -> usize {
        self.k
    }

    /// How far a row has slid against the row below at time `t`, for the neighbour windows.
    /// Lab frame: the four columns across the sheared face, as `k()` gives them. Co-moving:
    /// the columns in reach, which the fraction `F = δ_total/L + reach − epoch` of a column
    /// slid since the last epoch sets. The row above, slid by `D = (epoch + F − reach) w`,
    /// holds the columns `x'` of `|gap| < reach` from `cx`, that is
    /// `cx − epoch − 1 ≤ x' < cx − epoch + 1 + 2·reach − F`: `near = [F < 2 reach] + [F < 2
    /// reach − 1]` (2 for cells of one diameter, and 1 or 0 for wide cells once the near
    /// columns have slid out of reach; they never come back).
    #[inline(always)]
    pub fn slide(&self, t: f64) -> Slide {
        if !self.comoving {
            // Not reduced mod M: the unwrapped columns give the image (`qx`) through which
            // the lab frame's walks see the cells across the face.
            return Slide {
                k: self.k() + 1,
                near: 2,
            };
        }
        let f = self.delta_eff(t) * self.inv_l + self.reach;
        let two = 2.0 * self.reach;
        Slide {
            k: self.k(),
            near: usize::from(f < two) + usize::from(f < two - 1.0),
        }
    }

    /// The offset at time `t`, reduced by the whole box lengths the epoch count has passed, so
    /// that `k w ≤ δ_eff(t) ≤ (k + 1) w` (lab frame) or `−reach L ≤ δ_eff(t) ≤ (1 − reach) L`
    /// (co-moving) up to rounding.
    #[inline(always)]
    pub fn delta_eff(&self, t: f64) -> f64 {
        self.delta0 + self.gl * t - self.wraps * self.l
    }

    /// Time of the next epoch event, when the offset reaches the next multiple of `w` (lab
    /// frame), or `δ_total/L + reach` the next integer (co-moving).
    pub fn next_epoch_time(&self) -> f64 {
        if !self.sheared() {
            return f64::INFINITY;
        }
        let next = if self.comoving {
            ((self.epoch + 1) as f64 - self.reach) * self.l
        } else {
            (self.epoch + 1) as f64 * self.w
        };
        (next - self.delta0) / self.gl
    }

    /// Advances the epoch count by one (at an epoch event).
    pub fn advance_epoch(&mut self) {
        self.set_epoch(self.epoch + 1);
    }

    /// Wraps a sphere at time `t` that leaves through a y face in direction `dir` (+1 top, −1
    /// bottom): shifts y by ∓L, x by ∓δ(t) (then back into `[0, L)`), and `v_x` by ∓γL.
    pub fn wrap_y(&self, r: &mut V3, v: &mut V3, t: f64, dir: i8) {
        let s = -f64::from(dir);
        r[1] += s * self.l;
        r[0] += s * self.delta_eff(t);
        v[0] += s * self.gl;
        r[0] = r[0].rem_euclid(self.l);
        if r[0] >= self.l {
            r[0] = 0.0;
        }
    }

    /// Turns `dr = r_j − r_i`, `dv = v_j − v_i` (both at time `t`) into those of the nearest
    /// image of j. Both spheres must lie in the box `[0, L)³` (up to rounding).
    #[inline]
    pub fn nearest_image(&self, dr: &mut V3, dv: &mut V3, t: f64) {
        let h = 0.5 * self.l;
        if dr[1] > h {
            dr[1] -= self.l;
            dr[0] -= self.delta_eff(t);
            dv[0] -= self.gl;
        } else if dr[1] < -h {
            dr[1] += self.l;
            dr[0] += self.delta_eff(t);
            dv[0] += self.gl;
        }
        // Both spheres lie within the box (up to rounding), so z needs at most one shift and
        // x, which the sheared image may have moved by up to another L, at most two.
        while dr[0] > h {
            dr[0] -= self.l;
        }
        while dr[0] < -h {
            dr[0] += self.l;
        }
        if dr[2] > h {
            dr[2] -= self.l;
        } else if dr[2] < -h {
            dr[2] += self.l;
        }
    }

    /// Moves the clock origin to `t`: afterwards time `t` is time 0. Keeps `δ0` in `[0, L)`
    /// (lab frame) or in `[−L, 2ML)` (co-moving: the row offsets `(cy + ½ − M/2) δ_total / M`
    /// repeat, modulo L, when `δ_total` grows by `2ML`), and the epoch count consistent with it.
    pub fn rebase(&mut self, t: f64) {
        let m = self.m as u64;
        // Epochs per period of the offsets, and box lengths per period.
        let (period, lengths) = if self.comoving {
            (2 * m, 2 * m)
        } else {
            (m, 1)
        };
        let wraps = self.epoch / period;
        self.delta0 = self.delta0 + self.gl * t - (wraps * lengths) as f64 * self.l;
        self.set_epoch(self.epoch - wraps * period);
    }

    /// Imposed streamwise velocity `u_x(y) = γ (y − L/2)`.
    #[inline(always)]
    pub fn profile(&self, y: f64) -> f64 {
        self.gl / self.l * (y - 0.5 * self.l)
    }

    /// Box edge `L`.
    pub fn length(&self) -> f64 {
        self.l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_the_top_face_keeps_the_peculiar_velocity() {
        let b = Boundary::new(10.0, 0.5, 5);
        let mut r = [3.0, 10.0, 1.0];
        let mut v = [2.0, 1.0, 0.0];
        let c_before = v[0] - b.profile(r[1]);
        b.wrap_y(&mut r, &mut v, 1.3, 1);
        let c_after = v[0] - b.profile(r[1]);
        assert!((c_before - c_after).abs() < 1e-12);
        assert!((r[1] - 0.0).abs() < 1e-12);
        // x moved by −δ(1.3) = −6.5, modulo L.
        assert!((r[0] - (3.0 - 6.5f64).rem_euclid(10.0)).abs() < 1e-12);
    }

    /// Down through the bottom face, the sphere comes in at the top, at x + δ, its x velocity
    /// raised by γL: its peculiar velocity, and the round trip, unchanged.
    #[test]
    fn crossing_the_bottom_face_keeps_the_peculiar_velocity() {
        let b = Boundary::new(10.0, 0.5, 5);
        let mut r = [8.0, 0.0, 1.0];
        let mut v = [2.0, -1.0, 0.0];
        let c_before = v[0] - b.profile(r[1]);
        b.wrap_y(&mut r, &mut v, 1.3, -1);
        let c_after = v[0] - b.profile(r[1]);
        assert!((c_before - c_after).abs() < 1e-12, "{c_before} {c_after}");
        assert!((r[1] - 10.0).abs() < 1e-12);
        // x moved by +δ(1.3) = +6.5, modulo L; v_x by +γL = 5.
        assert!((r[0] - (8.0 + 6.5f64).rem_euclid(10.0)).abs() < 1e-12);
        assert!((v[0] - 7.0).abs() < 1e-12);
        // And back up through the top: where it started.
        b.wrap_y(&mut r, &mut v, 1.3, 1);
        assert!((r[0] - 8.0).abs() < 1e-12 && r[1].abs() < 1e-12 && (v[0] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn nearest_image_across_the_sheared_face() {
        let b = Boundary::new(10.0, 1.0, 5);
        let t = 0.25; // δ = 2.5
                      // i near the top, j near the bottom: j's image sits at y + L, x + δ.
        let ri = [4.0, 9.6, 0.0];
        let rj = [1.7, 0.3, 0.0];
        let mut dr = [rj[0] - ri[0], rj[1] - ri[1], 0.0];
        let mut dv = [0.0; 3];
        b.nearest_image(&mut dr, &mut dv, t);
        assert!((dr[1] - 0.7).abs() < 1e-12);
        assert!((dr[0] - 0.2).abs() < 1e-12);
        assert!((dv[0] - 10.0).abs() < 1e-12);
    }

    /// The sheared image can move x by almost a box length, on top of the periodic wrap: a
    /// single shift (or a wrong one) would give a pair two boxes apart.
    #[test]
    fn nearest_image_with_a_large_offset() {
        let mut b = Boundary::new(10.0, 1.0, 5);
        for _ in 0..4 {
            b.advance_epoch(); // k = 4: δ ≈ 8..10 at t ≈ 0.8..1
        }
        let t = 0.95; // δ = 9.5
        let ri = [9.9, 0.2, 5.0];
        let rj = [0.3, 9.7, 5.0];
        let mut dr = [rj[0] - ri[0], rj[1] - ri[1], rj[2] - ri[2]];
        let mut dv = [0.0; 3];
        b.nearest_image(&mut dr, &mut dv, t);
        // j's image below: y − L, x − 9.5 → (0.3 − 9.5 + 10) − 9.9 = −9.1 → +10 = 0.9.
        assert!((dr[0] - 0.9).abs() < 1e-12, "{dr:?}");
        assert!((dr[1] + 0.5).abs() < 1e-12);
        assert!((dv[0] + 10.0).abs() < 1e-12);
    }

    /// The nearest x image is within half a box and a whole number of boxes away, for
    /// separations of up to three boxes either way.
    #[test]
    fn nearest_x_image_is_within_half_a_box() {
        let b = Boundary::new_comoving(10.0, 1.0, 7);
        for j in -3000..=3000 {
            let d = j as f64 * 0.01 + 0.003;
            let x = b.nearest_x(d);
            assert!(x.abs() <= 5.0 + 1e-12, "{d} -> {x}");
            let boxes = (d - x) / 10.0;
            assert!((boxes - boxes.round()).abs() < 1e-12, "{d} -> {x}");
        }
        assert_eq!(b.nearest_x(-0.0), 0.0);
        assert_eq!(b.nearest_x(4.9), 4.9);
        assert_eq!(b.nearest_x(-5.1), 4.9);
    }

    #[test]
    fn rebase_preserves_the_offset() {
        let mut b = Boundary::new(10.0, 1.0, 5);
        let t = 37.3;
        while b.next_epoch_time() <= t {
            b.advance_epoch();
        }
        let before = b.delta_eff(t).rem_euclid(10.0);
        let k = b.k();
        b.rebase(t);
        assert!((b.delta_eff(0.0) - before).abs() < 1e-10);
        assert_eq!(b.k(), k);
        assert!(
            b.delta_eff(0.0) >= k as f64 * 2.0 - 1e-9
                && b.delta_eff(0.0) <= (k + 1) as f64 * 2.0 + 1e-9
        );
    }
}
