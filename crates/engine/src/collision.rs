//! Walton's three-parameter collision of rough, frictional spheres (paper Sec. II, Eqs. 1–13).
//!
//! Units `d = m = 1`. With `k` the unit vector from sphere i to sphere j, the relative velocity
//! of the contact point is (Eq. 1)
//!
//! ```text
//! g = v_i − v_j − (d/2) k × (ω_i + ω_j),   g_n = (g·k) k,   g_t = g − g_n        (Eqs. 1–2)
//! ```
//!
//! and the collision maps `g_n' = −e g_n`, `g_t' = −β g_t` (Eqs. 3, 13) with
//!
//! ```text
//! β = min{ β0, −1 + μ (1+e)(1 + 𝓘⁻¹) |g_n|/|g_t| }                               (Eqs. 9, 12)
//! ```
//!
//! sticking when `β = β0`, sliding (`|J_t| = μ |J_n|`, Eq. 7) otherwise; the switch is at the
//! critical impact angle `cot Φ0 = 𝓘(1+β0) / (μ(1+e)(1+𝓘))` of Eq. 11, where `cot Φ = |g_n|/|g_t|`
//! (Eq. 10). It is applied as one impulse `J` on i and `−J` on j (Eqs. 4–6):
//!
//! ```text
//! J = −(1+e)/2 g_n − (1+β) / (2 (1 + 𝓘⁻¹)) g_t
//! v_i' = v_i + J,  v_j' = v_j − J,  ω_i' = ω_i + (d/2)(k × J)/I,  ω_j' = ω_j + (d/2)(k × J)/I
//! ```
//!
//! with `I = 𝓘 m d²/4` the physical moment of inertia. (The paper writes Eq. 6 for the impulse
//! on j; on i it carries the opposite sign.) Linear momentum and the total angular momentum
//! about any point are conserved by construction. `μ = ∞` gives `β = β0` always (the constant-β
//! model, Sec. II A); `μ = 0` or `β0 = −1` give `β = −1`, `J_t = 0`: smooth spheres.

use crate::vec3::{add, axpy, cross, dot, norm2, scale, sub, V3};

/// The collision rule of a scene, with its constant factors computed once.
#[derive(Clone, Copy, Debug)]
pub struct CollisionRule {
    e: f64,
    beta0: f64,
    /// `μ (1+e)(1 + 𝓘⁻¹)`, the factor of `|g_n|/|g_t|` in Eq. 9 (∞ for the constant-β model).
    slide_factor: f64,
    /// `1 / (2 (1 + 𝓘⁻¹))`, the tangential impulse per unit `(1+β) g_t` (Eq. 6).
    tangential_factor: f64,
    /// `(d/2) / I = 2/𝓘`: spin change per unit `k × J`.
    spin_factor: f64,
    /// Whether collisions can change spins at all (`β0 > −1` and `μ > 0`).
    rough: bool,
    /// Whether `μ = ∞`: no sliding branch.
    always_sticking: bool,
}

/// What a collision did, for the counters and the observables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The impulse `J` on sphere i (−J acts on j).
    pub impulse: V3,
    /// True when the Coulomb (sliding) branch of Eq. 12 was taken.
    pub sliding: bool,
    /// The tangential restitution `β` that was applied.
    pub beta: f64,
    /// Kinetic energy lost, translational plus rotational (≥ 0).
    pub energy_loss: f64,
}

impl CollisionRule {
    /// The rule for restitution `e`, sticking restitution `β0`, friction `μ` (may be ∞) and
    /// reduced moment of inertia `𝓘`.
    pub fn new(e: f64, beta0: f64, mu: f64, inertia: f64) -> Self {
        assert!((0.0..=1.0).contains(&e), "e = {e} outside [0, 1]");
        assert!(
            (-1.0..=1.0).contains(&beta0),
            "beta0 = {beta0} outside [-1, 1]"
        );
        assert!(mu >= 0.0, "mu = {mu} is negative");
        assert!(inertia > 0.0, "inertia = {inertia} is not positive");
        let inv_i = 1.0 / inertia;
        CollisionRule {
            e,
            beta0,
            slide_factor: mu * (1.0 + e) * (1.0 + inv_i),
            tangential_factor: 1.0 / (2.0 * (1.0 + inv_i)),
            spin_factor: 2.0 * inv_i,
            rough: beta0 > -1.0 && mu > 0.0,
            always_sticking: mu.is_infinite(),
        }
    }

    /// The same spheres with dissipation switched off (`e = 1`, `β = −1`): the TC model's rule.
    pub fn elastic_smooth(&self) -> Self {
        let mut r = *self;
        r.e = 1.0;
        r.beta0 = -1.0;
        r.rough = false;
        r
    }

    /// True when this rule can change spins.
    pub fn is_rough(&self) -> bool {
        self.rough
    }

    /// Whether a rule that cannot change spins still slides: `μ = 0` with `β0 > −1`, where
    /// Eq. 12 gives `β = −1 < β0`, the sliding branch, for every contact.
    fn slides_without_friction(&self) -> bool {
        !self.rough && self.beta0 > -1.0
    }

    /// Tangential restitution `β` of Eq. 12 for a contact with normal and tangential relative
    /// speeds `gn = |g_n|`, `gt = |g_t|`; the flag is true on the sliding branch.
    #[inline]
    pub fn beta(&self, gn: f64, gt: f64) -> (f64, bool) {
        if !self.rough {
            return (-1.0, self.slides_without_friction());
        }
        if self.always_sticking || gt == 0.0 {
            return (self.beta0, false);
        }
        // Eq. 12: β = min(β0, −1 + μ(1+e)(1+1/𝓘) cot Φ), cot Φ = |g_n|/|g_t|.
        let b_slide = -1.0 + self.slide_factor * gn / gt;
        if b_slide < self.beta0 {
            (b_slide, true)
        } else {
            (self.beta0, false)
        }
    }

    /// The impulse on sphere i of a collision with sphere j: `k` the unit vector from i to j,
    /// `vij = v_i − v_j` (of the image of j that touches i), spins `wi`, `wj`. A receding pair
    /// (`vij·k < 0` at the contact point) gets no impulse.
    #[inline]
    pub fn impulse(&self, k: V3, vij: V3, wi: V3, wj: V3) -> Outcome {
        // Eq. 1: relative velocity of the contact point.
        let g = if self.rough {
            sub(
                vij,
                scale(0.5, cross(k, [wi[0] + wj[0], wi[1] + wj[1], wi[2] + wj[2]])),
            )
        } else {
            vij
        };
        let gn_s = dot(g, k);
        if gn_s < 0.0 {
            return Outcome {
                impulse: [0.0; 3],
                sliding: false,
                beta: self.beta0,
                energy_loss: 0.0,
            };
        }
        // Eq. 2: normal part; Eq. 5: normal impulse.
        let gn = scale(gn_s, k);
        let mut j = scale(-0.5 * (1.0 + self.e), gn);
        let mut beta = -1.0;
        let mut sliding = self.slides_without_friction();
        let mut loss = 0.25 * (1.0 - self.e * self.e) * gn_s * gn_s;
        if self.rough {
            let gt = sub(g, gn);
            let gt2 = norm2(gt);
            (beta, sliding) = self.beta(gn_s, gt2.sqrt());
            // Eq. 6 (impulse on i): J_t = −(1+β)/(2(1+1/𝓘)) g_t.
            j = axpy(j, -(1.0 + beta) * self.tangential_factor, gt);
            // Tangential energy loss (m/4) 𝓘/(1+𝓘) (1 − β²) g_t², with 𝓘/(1+𝓘) = 2 × factor.
            loss += 0.5 * self.tangential_factor * (1.0 - beta * beta) * gt2;
        }
        Outcome {
            impulse: j,
            sliding,
            beta,
            energy_loss: loss,
        }
    }

    /// Spin change `(d/2)(k × J)/I` of each sphere for impulse `j` (zero for smooth spheres).
    #[inline]
    pub fn spin_kick(&self, k: V3, j: V3) -> V3 {
        if self.rough {
            scale(self.spin_factor, cross(k, j))
        } else {
            [0.0; 3]
        }
    }

    /// Applies the collision of spheres i and j in contact, `k` the unit vector from i to j,
    /// updating velocities and spins in place.
    #[inline]
    pub fn collide(&self, k: V3, vi: &mut V3, vj: &mut V3, wi: &mut V3, wj: &mut V3) -> Outcome {
        let out = self.impulse(k, sub(*vi, *vj), *wi, *wj);
        let j = out.impulse;
        let dw = self.spin_kick(k, j);
        *vi = add(*vi, j);
        *vj = sub(*vj, j);
        *wi = add(*wi, dw);
        *wj = add(*wj, dw);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const I: f64 = 0.4;

    fn kinetic(v: &[V3], w: &[V3]) -> f64 {
        let t: f64 = v.iter().map(|x| 0.5 * norm2(*x)).sum();
        let r: f64 = w.iter().map(|x| 0.5 * (I / 4.0) * norm2(*x)).sum();
        t + r
    }

    /// Angular momentum about the origin: r × m v + I ω, for spheres at ri, rj.
    fn angular(ri: V3, rj: V3, v: &[V3; 2], w: &[V3; 2]) -> V3 {
        let li = add(cross(ri, v[0]), scale(I / 4.0, w[0]));
        let lj = add(cross(rj, v[1]), scale(I / 4.0, w[1]));
        add(li, lj)
    }

    fn contact_case() -> (V3, V3, [V3; 2], [V3; 2]) {
        let ri = [0.3, -0.2, 0.1];
        let k = {
            let d = [0.6, 0.7, -0.38729833462];
            let n = norm2(d).sqrt();
            scale(1.0 / n, d)
        };
        let rj = add(ri, k);
        let v = [[1.0, 0.5, -0.2], [-0.7, -0.4, 0.9]];
        let w = [[0.3, -1.2, 2.0], [-0.8, 0.4, 1.1]];
        (ri, rj, v, w)
    }

    /// Outcome, velocities and spins before, after, and the two centres.
    type Run = (Outcome, [V3; 2], [V3; 2], [V3; 2], [V3; 2], V3, V3);

    fn run(rule: &CollisionRule) -> Run {
        let (ri, rj, v0, w0) = contact_case();
        let k = sub(rj, ri);
        let (mut v, mut w) = (v0, w0);
        let (a, b) = v.split_at_mut(1);
        let (c, d) = w.split_at_mut(1);
        let out = rule.collide(k, &mut a[0], &mut b[0], &mut c[0], &mut d[0]);
        (out, v0, w0, v, w, ri, rj)
    }

    #[test]
    fn momentum_and_angular_momentum_are_conserved() {
        for &(e, b0, mu) in &[
            (0.9, 0.0, 0.1),
            (0.5, 0.4, f64::INFINITY),
            (1.0, 1.0, 0.01),
            (0.0, -0.5, 10.0),
        ] {
            let rule = CollisionRule::new(e, b0, mu, I);
            let (_, v0, w0, v, w, ri, rj) = run(&rule);
            let p0 = add(v0[0], v0[1]);
            let p1 = add(v[0], v[1]);
            // Contact point at the midpoint: angular momentum about the origin must not change.
            let l0 = angular(ri, rj, &v0, &w0);
            let l1 = angular(ri, rj, &v, &w);
            for a in 0..3 {
                assert!(
                    (p0[a] - p1[a]).abs() < 1e-14,
                    "momentum e={e} b0={b0} mu={mu}"
                );
                assert!(
                    (l0[a] - l1[a]).abs() < 1e-14,
                    "angular momentum e={e} b0={b0} mu={mu}"
                );
            }
        }
    }

    /// Energy loss against the closed form
    /// ΔE = −(m/4)[(1−e²) g_n² + 𝓘/(1+𝓘) (1−β²) g_t²] of the reduced two-body problem.
    #[test]
    fn energy_loss_matches_the_closed_form() {
        for &(e, b0, mu) in &[(0.9, 0.0, 0.1), (0.5, 0.4, f64::INFINITY), (0.7, 1.0, 0.02)] {
            let rule = CollisionRule::new(e, b0, mu, I);
            let (ri, rj, v0, w0) = contact_case();
            let k = sub(rj, ri);
            let g = sub(sub(v0[0], v0[1]), scale(0.5, cross(k, add(w0[0], w0[1]))));
            let gn = dot(g, k);
            let gt2 = norm2(g) - gn * gn;
            let (out, _, _, v, w, _, _) = run(&rule);
            let expected = 0.25
                * ((1.0 - e * e) * gn * gn + I / (1.0 + I) * (1.0 - out.beta * out.beta) * gt2);
            let lost = kinetic(&v0, &w0) - kinetic(&v, &w);
            assert!(
                (lost - expected).abs() < 1e-13,
                "lost {lost} expected {expected}"
            );
            assert!((out.energy_loss - expected).abs() < 1e-13);
            // The normal and tangential contact velocities obey Eq. 13.
            let g1 = sub(sub(v[0], v[1]), scale(0.5, cross(k, add(w[0], w[1]))));
            let gn1 = dot(g1, k);
            assert!((gn1 + e * gn).abs() < 1e-13);
            let gt1 = sub(g1, scale(gn1, k));
            let gt0 = sub(g, scale(gn, k));
            for a in 0..3 {
                assert!((gt1[a] + out.beta * gt0[a]).abs() < 1e-13);
            }
        }
    }

    /// Sticking below the critical impact angle of Eq. 11, sliding above it.
    #[test]
    fn sticking_and_sliding_switch_at_the_critical_angle() {
        let (e, b0, mu) = (0.8, 0.3, 0.2);
        let rule = CollisionRule::new(e, b0, mu, I);
        let cot_phi0 = I * (1.0 + b0) / (mu * (1.0 + e) * (1.0 + I));
        let gt = 1.0;
        let (b, sliding) = rule.beta(cot_phi0 * gt * (1.0 + 1e-9), gt);
        assert!(!sliding && b == b0);
        let (b, sliding) = rule.beta(cot_phi0 * gt * (1.0 - 1e-9), gt);
        assert!(sliding && b < b0 && b > b0 - 1e-6);
        // Grazing: β → −1.
        let (b, sliding) = rule.beta(1e-12, gt);
        assert!(sliding && (b + 1.0).abs() < 1e-9);
    }

    /// The impulse itself obeys Coulomb's law (Eq. 7): on the sliding branch its tangential
    /// part is exactly `μ` times its normal part, when sticking at most that; and the `β`
    /// applied is Eq. 12's, computed here from the contact velocity of Eq. 1.
    #[test]
    fn the_impulse_obeys_coulombs_law() {
        for &(e, b0, mu) in &[
            (0.7, 1.0, 0.02),
            (0.9, 0.4, 0.03),
            (0.0, -0.5, 0.04),
            (0.9, 0.0, 0.1),
            (0.9, 0.4, 0.5),
            (0.5, 0.4, 3.0),
            (0.0, -0.5, 10.0),
        ] {
            let rule = CollisionRule::new(e, b0, mu, I);
            let (ri, rj, v0, w0) = contact_case();
            let k = sub(rj, ri);
            let g = sub(sub(v0[0], v0[1]), scale(0.5, cross(k, add(w0[0], w0[1]))));
            let gn = dot(g, k);
            let gt = (norm2(g) - gn * gn).sqrt();
            let beta = b0.min(-1.0 + mu * (1.0 + e) * (1.0 + 1.0 / I) * gn / gt);
            let (out, ..) = run(&rule);
            assert!((out.beta - beta).abs() < 1e-13, "β {} vs {beta}", out.beta);
            assert_eq!(out.sliding, beta < b0, "branch at e={e} b0={b0} mu={mu}");
            let jn = dot(out.impulse, k).abs();
            let jt = (norm2(out.impulse) - jn * jn).max(0.0).sqrt();
            if out.sliding {
                assert!(
                    (jt - mu * jn).abs() < 1e-12 * jn,
                    "|J_t| {jt} vs μ|J_n| {}",
                    mu * jn
                );
            } else {
                assert!(jt <= mu * jn * (1.0 + 1e-12), "sticking beyond the cone");
            }
        }
        // Both branches were taken above.
        let slides = |mu: f64| run(&CollisionRule::new(0.9, 0.4, mu, I)).0.sliding;
        assert!(slides(0.03) && !slides(0.1));
    }

    /// Without friction Eq. 12 gives β = min(β0, −1) = −1: below β0 > −1, the sliding branch,
    /// as in the limit μ → 0⁺; with β0 = −1 (smooth) β = β0, no sliding.
    #[test]
    fn no_friction_slides_unless_smooth() {
        let rule = CollisionRule::new(0.9, 0.5, 0.0, I);
        assert_eq!(rule.beta(1.0, 1.0), (-1.0, true));
        let small = CollisionRule::new(0.9, 0.5, 1e-12, I);
        assert!(small.beta(1.0, 1.0).1);
        let o = rule.impulse([1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0; 3], [0.0; 3]);
        assert!(o.sliding && o.beta == -1.0);
        let smooth = CollisionRule::new(0.9, -1.0, 0.0, I);
        assert_eq!(smooth.beta(1.0, 1.0), (-1.0, false));
        assert!(!rule.elastic_smooth().beta(1.0, 1.0).1);
    }

    #[test]
    fn infinite_friction_is_the_constant_beta_rule() {
        let rule = CollisionRule::new(0.7, 0.35, f64::INFINITY, I);
        for &(gn, gt) in &[(1e-9, 1.0), (1.0, 1.0), (1.0, 1e-9)] {
            assert_eq!(rule.beta(gn, gt), (0.35, false));
        }
        // And a huge finite μ gives the same velocities.
        let big = CollisionRule::new(0.7, 0.35, 1e12, I);
        let (o1, _, _, v1, w1, _, _) = run(&rule);
        let (o2, _, _, v2, w2, _, _) = run(&big);
        assert!(!o1.sliding && !o2.sliding);
        for p in 0..2 {
            for a in 0..3 {
                assert!((v1[p][a] - v2[p][a]).abs() < 1e-12);
                assert!((w1[p][a] - w2[p][a]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn smooth_limits_leave_spins_untouched() {
        for rule in [
            CollisionRule::new(0.9, -1.0, 1.0, I),
            CollisionRule::new(0.9, 0.5, 0.0, I),
        ] {
            let (out, _, w0, _, w, _, _) = run(&rule);
            assert_eq!(w, w0);
            assert_eq!(out.beta, -1.0);
        }
    }
}
