//! Values of kinetic theory that the figures draw beside the data.

/// The temperature ratio `θ/(θ+T)` of the constant-β model (μ = ∞) by the paper's Eq. 15,
/// `η₂ / (1 + η₂ (1 − 𝓘⁻¹))` with `η₂ = (1+β) / (2 (1 + 𝓘⁻¹))`, for roughness `beta` and the
/// reduced moment of inertia `inertia` (`𝓘 = 4I/(md²)`): a Navier–Stokes-order theory (Lun 1991,
/// via Gayen & Alam 2006), independent of `e`; the paper finds it accurate at `e = 1` (Fig. 4a).
pub fn temperature_ratio_eq15(beta: f64, inertia: f64) -> f64 {
    let eta2 = (1.0 + beta) / (2.0 * (1.0 + 1.0 / inertia));
    eta2 / (1.0 + eta2 * (1.0 - 1.0 / inertia))
}

/// `Λ` of spins and velocities whose directions are uncorrelated (Eq. 16): `⟨cos²⟩ = 1/3`.
pub const LAMBDA_UNCORRELATED: f64 = 1.0 / 3.0;

/// The kurtosis `μ4/μ2²` of a Gaussian (Eqs. 19–20), the value of a Maxwellian gas.
pub const GAUSSIAN_KURTOSIS: f64 = 3.0;

/// The tail of a Gaussian in the form of Eq. 21, `P(x)/P(0) = exp(−δ x^α)` with `x = ζ/σ`:
/// `α = 2`, `δ = 1/2`.
pub const GAUSSIAN_TAIL: (f64, f64) = (2.0, 0.5);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq15_gives_equipartition_for_perfectly_rough_spheres_and_nothing_for_smooth_ones() {
        for inertia in [0.1, 0.4, 2.0 / 3.0] {
            // β = 1 conserves energy and equipartition holds: θ = T whatever 𝓘.
            assert!((temperature_ratio_eq15(1.0, inertia) - 0.5).abs() < 1e-15);
            // β = −1 leaves the spins alone: they keep no share.
            assert_eq!(temperature_ratio_eq15(-1.0, inertia), 0.0);
        }
        // The values of the paper's constant-β model at 𝓘 = 2/5 grow with β.
        let r: Vec<f64> = [-0.5, 0.0, 0.5]
            .iter()
            .map(|&b| temperature_ratio_eq15(b, 0.4))
            .collect();
        assert!(r.windows(2).all(|w| w[0] < w[1]), "{r:?}");
    }
}
