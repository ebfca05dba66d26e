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

    #[test]
    fn exit_time_signs() {
        assert_eq!(exit_time(0.5, 2.0, 0.0, 1.0), Some((0.25, 1)));
        assert_eq!(exit_time(0.5, -0.5, 0.0, 1.0), Some((1.0, -1)));
        assert_eq!(exit_time(1.0 + 1e-16, 1.0, 0.0, 1.0), Some((0.0, 1)));
        assert_eq!(exit_time(0.5, 0.0, 0.0, 1.0), None);
    }
}
