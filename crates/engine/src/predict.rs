//! Event prediction: when two spheres touch, and when a sphere leaves its cell. These functions
//! only return times; they never change a particle (execution lives in `collision.rs`).

use crate::vec3::{dot, norm2, V3};

/// Time until two spheres of diameter 1 with relative position `r = r_j − r_i` and relative
/// velocity `v = v_j − v_i` touch, or `None` if they never do.
///
/// Solves `|r + v t|² = d²` for its smaller root with the numerically stable form
///
/// ```text
/// b = r·v < 0,  c = |r|² − d²,  Δ = b² − |v|² c,   t = c / (−b + √Δ)
/// ```
///
/// which avoids the cancellation of `(−b − √Δ)/|v|²` when `c` is small. A pair that approaches
/// (`b < 0`) while overlapping by rounding (`c ≤ 0`) collides now (`t = 0`): it never tunnels.
#[inline(always)]
pub fn pair_time(r: V3, v: V3) -> Option<f64> {
    let b = dot(r, v);
    if b >= 0.0 {
        return None;
    }
    let c = norm2(r) - 1.0;
    if c <= 0.0 {
        return Some(0.0);
    }
    let disc = b * b - norm2(v) * c;
    if disc <= 0.0 {
        return None;
    }
    Some(c / (-b + disc.sqrt()))
}

/// [`pair_time`] as one expression, `∞` for a pair that never touches: every case is
/// computed and the answer selected, so the event loop's pair checks do not branch on the
/// data (half the pairs scanned recede). The same value as `pair_time` wherever that is `Some`.
#[inline(always)]
pub fn pair_time_or_inf(r: V3, v: V3) -> f64 {
    let b = dot(r, v);
    let c = norm2(r) - 1.0;
    let disc = b * b - norm2(v) * c;
    // For an overlapping approaching pair (c ≤ 0 < −b) the quotient is ≤ 0: time 0.
    let tau = (c / (-b + disc.max(0.0).sqrt())).max(0.0);
    let hit = (b < 0.0) & ((c <= 0.0) | (disc > 0.0));
    if hit {
        tau
    } else {
        f64::INFINITY
    }
}

/// [`pair_time_or_inf`] of two pairs at once (`r[axis][pair]`, `v[axis][pair]`) in one vector
/// computation, or `None` when neither pair touches. The test of a touch (`b < 0` and an
/// overlap or a positive discriminant) is made first in both lanes, and the root and the
/// quotient only when a lane passes it: in a dilute gas few pairs of a scan touch (~5%), so
/// the one branch (on both lanes at once) is well predicted and most pairs skip the square
/// root and the division. The same operations in the same order as `pair_time_or_inf`, so bit
/// for bit the same values (`None` standing for two `∞`). (The maxima are the processor's,
/// which return their second operand for a NaN or two zeros: neither changes a time of a
/// touching pair, whose `b < 0` makes the root's argument and the quotient finite.)
#[inline(always)]
pub fn pair_time_or_inf2(r: [[f64; 2]; 3], v: [[f64; 2]; 3]) -> Option<[f64; 2]> {
    use wide::f64x2;
    let zero = f64x2::splat(0.0);
    let [rx, ry, rz] = r.map(f64x2::new);
    let [vx, vy, vz] = v.map(f64x2::new);
    let b = rx * vx + ry * vy + rz * vz;
    let c = (rx * rx + ry * ry + rz * rz) - f64x2::splat(1.0);
    let disc = b * b - (vx * vx + vy * vy + vz * vz) * c;
    let hit = b.simd_lt(zero) & (c.simd_le(zero) | disc.simd_gt(zero));
    if !hit.any() {
        return None;
    }
    // −b + √Δ as √Δ − b: the same sum.
    let tau = (c / (disc.fast_max(zero).sqrt() - b)).fast_max(zero);
    Some(hit.bitselect(tau, f64x2::splat(f64::INFINITY)).to_array())
}

/// Time until a coordinate `x` moving at speed `v` leaves the interval `[lo, hi]`, and the
/// direction (+1 up, −1 down) in which it leaves; `None` when `v = 0`. Rounding that puts `x`
/// just outside gives time 0.
#[inline(always)]
pub fn exit_time(x: f64, v: f64, lo: f64, hi: f64) -> Option<(f64, i8)> {
    if v > 0.0 {
        Some((((hi - x) / v).max(0.0), 1))
    } else if v < 0.0 {
        Some((((lo - x) / v).max(0.0), -1))
    } else {
        None
    }
}

/// [`exit_time`] as one expression: `(∞, 0)` when `v = 0`, the same time and direction
/// otherwise.
#[inline(always)]
pub fn exit_time_or_inf(x: f64, v: f64, lo: f64, hi: f64) -> (f64, i8) {
    // An index, not a branch: the compiler would branch on `if up { hi } else { lo }`.
    exit_time_to(x, v, [lo, hi][usize::from(v > 0.0)])
}

/// [`exit_time_or_inf`] with the bound already chosen: `hi` when `v > 0`, `lo` otherwise.
#[inline(always)]
pub fn exit_time_to(x: f64, v: f64, bound: f64) -> (f64, i8) {
    let tau = ((bound - x) / v).max(0.0);
    if v == 0.0 {
        (f64::INFINITY, 0)
    } else {
        (tau, if v > 0.0 { 1 } else { -1 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_pair_touches_when_gap_closes() {
        // Centres 3 apart, closing at speed 2: the gap of 2 closes at t = 1.
        let t = pair_time([3.0, 0.0, 0.0], [-2.0, 0.0, 0.0]).unwrap();
        assert!((t - 1.0).abs() < 1e-15);
    }

    #[test]
    fn receding_or_missing_pairs_never_touch() {
        assert!(pair_time([3.0, 0.0, 0.0], [1.0, 0.0, 0.0]).is_none());
        // Impact parameter 1.5 > d: a miss.
        assert!(pair_time([3.0, 1.5, 0.0], [-1.0, 0.0, 0.0]).is_none());
    }

    #[test]
    fn grazing_pair_root_is_accurate() {
        // Impact parameter b: touching when x = sqrt(1 − b²).
        let bpar: f64 = 0.999_999;
        let t = pair_time([10.0, bpar, 0.0], [-1.0, 0.0, 0.0]).unwrap();
        let exact = 10.0 - (1.0 - bpar * bpar).sqrt();
        assert!((t - exact).abs() < 1e-12, "{t} vs {exact}");
        // A pair a hair's breadth apart: the contact point is right to ~1e-16 d, the rounding
        // of |r|² − d², whatever the relative error of the (tiny) time.
        let x = 1.0 + 1e-12;
        let t = pair_time([x, 0.0, 0.0], [-1e-3, 0.0, 0.0]).unwrap();
        let exact = (x - 1.0) / 1e-3;
        assert!((t - exact).abs() * 1e-3 < 1e-15, "{t} vs {exact}");
    }

    #[test]
    fn approaching_overlap_collides_now() {
        assert_eq!(
            pair_time([0.999_999_999, 0.0, 0.0], [-1.0, 0.0, 0.0]),
            Some(0.0)
        );
        // A receding overlap is left alone.
        assert_eq!(pair_time([0.999_999_999, 0.0, 0.0], [1.0, 0.0, 0.0]), None);
    }

    /// The branch-free form gives exactly `pair_time`'s answers, over pairs that miss, graze,
    /// recede, touch, overlap, or stand still.
    #[test]
    fn branch_free_pair_time_is_pair_time() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        for k in 0..200_000 {
            let scale = if k % 3 == 0 { 1.2 } else { 6.0 };
            let r = [(); 3].map(|_| rng.gen_range(-scale..scale));
            let mut v = [(); 3].map(|_| rng.gen_range(-2.0..2.0));
            if k % 97 == 0 {
                v = [0.0; 3];
            }
            let exact = pair_time(r, v).unwrap_or(f64::INFINITY);
            assert_eq!(pair_time_or_inf(r, v), exact, "r {r:?} v {v:?}");
        }
        assert_eq!(
            pair_time_or_inf([0.999_999_999, 0.0, 0.0], [-1.0, 0.0, 0.0]),
            0.0
        );
        assert_eq!(
            pair_time_or_inf([10.0, 0.5, 0.0], [-1.0, 0.0, 0.0]),
            pair_time([10.0, 0.5, 0.0], [-1.0, 0.0, 0.0]).unwrap()
        );
    }

    #[test]
    fn two_lane_pair_time_is_pair_time_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut pairs: Vec<(V3, V3)> = (0..200_000)
            .map(|_| {
                let s = [0.3, 1.0, 3.0][rng.gen_range(0..3)];
                let r: V3 = std::array::from_fn(|_| rng.gen_range(-s..s));
                let v: V3 = std::array::from_fn(|_| rng.gen_range(-2.0..2.0));
                (r, v)
            })
            .collect();
        // Edge cases: touching, overlapping, grazing, at rest, receding, zero separation.
        pairs.extend([
            ([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
            ([0.5, 0.0, 0.0], [-1.0, 0.0, 0.0]),
            ([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]),
            ([2.0, 1.0, 0.0], [-1.0, 0.0, 0.0]),
            ([2.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            ([-0.0, 0.0, 0.0], [1.0, -0.0, 0.0]),
        ]);
        let (mut hits, mut misses) = (0, 0);
        for w in pairs.windows(2) {
            let ((r0, v0), (r1, v1)) = (w[0], w[1]);
            let r = std::array::from_fn(|a| [r0[a], r1[a]]);
            let v = std::array::from_fn(|a| [v0[a], v1[a]]);
            let pairs = [(r0, v0), (r1, v1)];
            match pair_time_or_inf2(r, v) {
                // `None` exactly when neither pair touches.
                None => {
                    for (r, v) in pairs {
                        assert_eq!(pair_time_or_inf(r, v), f64::INFINITY, "{r:?} {v:?}");
                    }
                    misses += 1;
                }
                Some(two) => {
                    for (t, (r, v)) in two.iter().zip(pairs) {
                        let one = pair_time_or_inf(r, v);
                        assert_eq!(t.to_bits(), one.to_bits(), "{r:?} {v:?}");
                        hits += usize::from(t.is_finite());
                    }
                }
            }
        }
        assert!(hits > 10_000, "too few touching pairs to test: {hits}");
        assert!(misses > 10_000, "too few missing pairs to test: {misses}");
    }

    #[test]
    fn branch_free_exit_time_is_exit_time() {
        for &(x, v) in &[
            (0.5, 2.0),
            (0.5, -0.5),
            (1.0 + 1e-16, 1.0),
            (-1e-16, -1.0),
            (0.25, 0.0),
            (0.75, -0.0),
            (0.3, 1e-300),
        ] {
            let exact = exit_time(x, v, 0.0, 1.0).unwrap_or((f64::INFINITY, 0));
            assert_eq!(exit_time_or_inf(x, v, 0.0, 1.0), exact, "x {x} v {v}");
        }
    }

    #[test]
    fn exit_time_signs() {
        assert_eq!(exit_time(0.5, 2.0, 0.0, 1.0), Some((0.25, 1)));
        assert_eq!(exit_time(0.5, -0.5, 0.0, 1.0), Some((1.0, -1)));
        assert_eq!(exit_time(1.0 + 1e-16, 1.0, 0.0, 1.0), Some((0.0, 1)));
        assert_eq!(exit_time(0.5, 0.0, 0.0, 1.0), None);
    }
}
