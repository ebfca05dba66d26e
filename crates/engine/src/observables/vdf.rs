//! Shape of a velocity distribution: kurtosis (Eqs. 19–20) and the stretched-exponential tail
//! fit (Eq. 21).

use super::layout::{VDF_BINS, VDF_XMAX};

/// Kurtosis `μ4/μ2²` from the raw moments `m1…m4` (Eq. 19 with the central moments of Eq. 20).
pub fn kurtosis(m: &[f64]) -> f64 {
    let (m1, m2, m3, m4) = (m[0], m[1], m[2], m[3]);
    let mu2 = m2 - m1 * m1;
    let mu4 = m4 - 4.0 * m1 * m3 + 6.0 * m1 * m1 * m2 - 3.0 * m1.powi(4);
    mu4 / (mu2 * mu2)
}

/// Fewest counts (both tails folded) for a histogram bin to enter the tail fit.
pub const TAIL_MIN_COUNTS: f64 = 25.0;

/// Width of a velocity histogram bin, in standard deviations.
pub fn bin_width() -> f64 {
    2.0 * VDF_XMAX / VDF_BINS as f64
}

/// Centre of bin `b`.
pub fn bin_centre(b: usize) -> f64 {
    -VDF_XMAX + (b as f64 + 0.5) * bin_width()
}

/// The unit Gaussian `φ(x) = e^{−x²/2}/√(2π)` of Eq. 18.
pub fn unit_gaussian(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// The unit Gaussian averaged over the bin of width `w` centred on `x` (Simpson's rule: within
/// w⁴(x⁴ − 6x² + 3)/2880 of the exact mean relative to φ, 6·10⁻⁶ at |x| = 4 with w = 0.1, far
/// below the statistical errors), the reference of Eq. 18 for a histogram's mean density over
/// the bin. Against `φ(x)` itself a Gaussian histogram would read D = (x² − 1) w²/24.
pub fn gaussian_bin_mean(x: f64, w: f64) -> f64 {
    let phi = unit_gaussian;
    (phi(x - 0.5 * w) + 4.0 * phi(x) + phi(x + 0.5 * w)) / 6.0
}

/// The deviation `D = P/φ − 1` of Eq. 18 of a histogram bin holding the fraction `frac` of the
/// samples, centred on `x`, of width `w`: its mean density against the Gaussian's mean over
/// the bin.
pub fn deviation(frac: f64, x: f64, w: f64) -> f64 {
    frac / w / gaussian_bin_mean(x, w) - 1.0
}

/// The folded distribution `P(|x|)` (density, both tails averaged) at the centres
/// `x_k = (k + ½) w` of the non-negative bins, from fractions per bin.
pub fn folded(frac: &[f64]) -> Vec<f64> {
    let h = VDF_BINS / 2;
    let w = bin_width();
    (0..h)
        .map(|k| 0.5 * (frac[h + k] + frac[h - 1 - k]) / w)
        .collect()
}

/// The bins of the folded histogram that enter the tail fit: `ln x ≥ 1` (the paper's rule),
/// at least [`TAIL_MIN_COUNTS`] counts, and below `P(0)`. `counts` are the folded counts.
pub fn tail_mask(p: &[f64], counts: &[f64]) -> Vec<bool> {
    let w = bin_width();
    (0..p.len())
        .map(|k| {
            let x = (k as f64 + 0.5) * w;
            x.ln() >= 1.0 && counts[k] >= TAIL_MIN_COUNTS && p[k] > 0.0 && p[k] < p[0]
        })
        .collect()
}

/// The centre of the outermost bin of a tail fit's `mask` (the folded bins' centres
/// `(k + ½) w`), NaN when the fit has fewer than three bins and so no result. The fit's lower
/// end is fixed (`ln x ≥ 1`); its upper end moves out as the counts grow, and with it `α`,
/// since `ln(−ln(P/P(0)))` is a straight line in `ln x` only for an exact stretched exponential.
pub fn tail_xmax(mask: &[bool]) -> f64 {
    if mask.iter().filter(|&&m| m).count() < 3 {
        return f64::NAN;
    }
    // (2k + 1) x_max / bins, the centre exactly rounded (5.05, not 5.050000000000001).
    match mask.iter().rposition(|&m| m) {
        Some(k) => (2 * k + 1) as f64 * VDF_XMAX / VDF_BINS as f64,
        None => f64::NAN,
    }
}

/// Least-squares fit of `ln(−ln(P(x)/P(0))) = ln δ + α ln x` over the masked bins of the folded
/// density `p` (Eq. 21); `(α, δ)`, NaN with fewer than three bins. `P(0)` is the first folded
/// bin, `|x| < w`.
pub fn tail_fit(p: &[f64], mask: &[bool]) -> (f64, f64) {
    let w = bin_width();
    let (mut n, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 0..p.len() {
        if !(mask[k] && p[k] > 0.0 && p[k] < p[0]) {
            continue;
        }
        let x = ((k as f64 + 0.5) * w).ln();
        let y = (-(p[k] / p[0]).ln()).ln();
        n += 1.0;
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    if n < 3.0 {
        return (f64::NAN, f64::NAN);
    }
    let alpha = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let ln_delta = (sy - alpha * sx) / n;
    (alpha, ln_delta.exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kurtosis_of_known_moments() {
        // Gaussian with mean 1, variance 4: raw moments 1, 5, 13, 73 → κ = 3.
        assert!((kurtosis(&[1.0, 5.0, 13.0, 73.0]) - 3.0).abs() < 1e-12);
        // Uniform on [−1, 1]: κ = 9/5.
        assert!((kurtosis(&[0.0, 1.0 / 3.0, 0.0, 0.2]) - 1.8).abs() < 1e-12);
    }

    /// The deviation of Eq. 18 of an exact Gaussian histogram is zero: its bins' mean
    /// densities, integrated here by a fine midpoint rule, against the Gaussian's bin means.
    #[test]
    fn a_gaussian_histogram_deviates_by_nothing() {
        let w = bin_width();
        let phi = unit_gaussian;
        let fine = 2000;
        for b in 0..VDF_BINS {
            let x = bin_centre(b);
            if x.abs() > 4.0 {
                continue;
            }
            let mean = (0..fine)
                .map(|k| phi(x - 0.5 * w + (k as f64 + 0.5) * w / fine as f64))
                .sum::<f64>()
                / fine as f64;
            let d = deviation(mean * w, x, w);
            assert!(d.abs() < 1e-5, "D({x}) = {d}");
            // At the bin's centre instead, the known (x² − 1) w²/24.
            let centre = mean / phi(x) - 1.0;
            let expected = (x * x - 1.0) * w * w / 24.0;
            assert!(
                (centre - expected).abs() < 2e-5,
                "{centre} vs {expected} at {x}"
            );
        }
    }

    /// The upper end of the fit of a Gaussian sample of `m` values: the bin where the expected
    /// folded count `2 φ(x) w m` falls to the floor, `x* = √(2 ln(2 w m / (25 √(2π))))`, within
    /// a bin; NaN when too few bins beyond `x = e` reach the floor.
    #[test]
    fn the_fit_ends_where_the_counts_reach_the_floor() {
        let w = bin_width();
        let frac: Vec<f64> = (0..VDF_BINS)
            .map(|b| gaussian_bin_mean(bin_centre(b), w) * w)
            .collect();
        let p = folded(&frac);
        for m in [1e5, 1e7, 1e9] {
            let counts: Vec<f64> = p.iter().map(|v| 2.0 * v * w * m).collect();
            let got = tail_xmax(&tail_mask(&p, &counts));
            let two_pi = 2.0 * std::f64::consts::PI;
            let expected = (2.0 * (2.0 * w * m / (TAIL_MIN_COUNTS * two_pi.sqrt())).ln()).sqrt();
            assert!((got - expected).abs() <= w, "{m}: {got} vs {expected}");
        }
        // 10^3 values leave about 2 counts at x = e: no fit.
        let counts: Vec<f64> = p.iter().map(|v| 2.0 * v * w * 1e3).collect();
        assert!(tail_xmax(&tail_mask(&p, &counts)).is_nan());
    }

    /// Exact bin probabilities of a stretched exponential are fitted back to their α, δ.
    #[test]
    fn tail_fit_recovers_a_stretched_exponential() {
        for &(alpha, delta) in &[(2.0, 0.5), (1.5, 0.8), (1.0, 1.3)] {
            let frac: Vec<f64> = (0..VDF_BINS)
                .map(|b| {
                    let x = bin_centre(b).abs();
                    (-delta * x.powf(alpha)).exp() * bin_width()
                })
                .collect();
            let p = folded(&frac);
            let counts: Vec<f64> = p.iter().map(|v| v * 1e12).collect();
            let mask = tail_mask(&p, &counts);
            let (a, d) = tail_fit(&p, &mask);
            // P(0) is the density at x = w/2, not at 0: a small, known bias.
            assert!((a - alpha).abs() < 0.03, "α {a} vs {alpha}");
            assert!((d / delta - 1.0).abs() < 0.05, "δ {d} vs {delta}");
        }
    }
}
