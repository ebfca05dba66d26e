//! Steady-state observables (paper Sec. II C and III; SPEC §2.3): their names, and what a
//! scene asks for.
//!
//! Peculiar velocities are taken about the imposed profile and the mean spin,
//! `C = v − u_x(y) e_x` with `u_x(y) = γ (y − L/2)`, `Ω = ω − ⟨ω⟩` (instantaneous mean), except
//! that the velocity distributions may use the cell-wise means of Eq. 17 instead
//! (`Scene::vdf_reference`). With `m = d = 1` and `I = 𝓘/4`:
//!
//! ```text
//! T = ⟨C·C⟩/3                                   (Eq. 14a)
//! θ = (I/3m) ⟨Ω·Ω⟩ = (𝓘/12) ⟨Ω·Ω⟩               (Eq. 14b)
//! ratio = θ/(θ + T)                             (left side of Eq. 15)
//! Λ = (1/N) Σ_i (C_i·Ω_i)² / (C_i² Ω_i²)          (Eq. 16)
//! κ = μ4 / μ2²,  μ_n = ⟨(x − x̄)^n⟩               (Eqs. 19–20)
//! D(x) = P(x)/φ(x) − 1                           (Eq. 18)
//! P(x) ~ exp(−δ x^α) for ln x ≥ 1                 (Eq. 21)
//! g(r) = 2V/(N(N−1)) ⟨Σ_{i<j} δ(r − r_ij)⟩ / 4πr² (Eq. 22, N(N−1) so that g → 1 exactly)
//! G_ab(r) = ⟨ζ_a(R) ζ_b(R + r)⟩ / (σ_a σ_b)        (Eq. 23, normalised)
//! ```
//!
//! `docs/observables.md` defines each observable with its estimator and error.

mod estimate;
pub mod layout;
pub mod theory;
pub mod vdf;

pub use estimate::{curves, scalar, Curve, Curves};
pub use layout::{Layout, COMPONENTS};
pub use vdf::{kurtosis, tail_fit};

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::SceneError;

/// A velocity component: `C_x, C_y, C_z, Ω_x, Ω_y, Ω_z`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Comp {
    /// Streamwise peculiar velocity.
    Cx,
    /// Gradient-direction peculiar velocity.
    Cy,
    /// Vorticity-direction peculiar velocity.
    Cz,
    /// Peculiar spin about x.
    Omx,
    /// Peculiar spin about y.
    Omy,
    /// Peculiar spin about z.
    Omz,
}

impl Comp {
    /// All six, in order.
    pub const ALL: [Comp; 6] = [
        Comp::Cx,
        Comp::Cy,
        Comp::Cz,
        Comp::Omx,
        Comp::Omy,
        Comp::Omz,
    ];

    /// The name used in observable names (`Cx`, …, `Omz`).
    pub fn name(self) -> &'static str {
        ["Cx", "Cy", "Cz", "Omx", "Omy", "Omz"][self as usize]
    }

    fn from_name(s: &str) -> Option<Comp> {
        Comp::ALL.iter().copied().find(|c| c.name() == s)
    }

    /// Index 0…5.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// An observable that a scene can ask for, by its query name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Observable {
    /// `T`, Eq. 14a.
    T,
    /// `theta`, Eq. 14b.
    Theta,
    /// `ratio` = θ/(θ+T), Eq. 15.
    Ratio,
    /// `lambda`, Eq. 16.
    Lambda,
    /// `kurtosis.Cx` …, Eq. 19.
    Kurtosis(Comp),
    /// `alpha.Cx` …: exponent of the stretched-exponential tail, Eq. 21.
    Alpha(Comp),
    /// `delta.Cx` …: prefactor of the stretched-exponential tail, Eq. 21.
    Delta(Comp),
    /// `tail_xmax.Cx` …: the largest `x` of the bins that the fit of `alpha` and `delta`
    /// reached (its upper end, which grows with the counts). Measured with either of them.
    /// No standard error: it is a property of the fit, not an average.
    TailMax(Comp),
    /// `collision_frequency`: collisions per particle per unit time.
    CollisionFrequency,
    /// `pressure`: trace/3 of the pressure tensor, kinetic + collisional.
    Pressure,
    /// `pressure.xx` … `pressure.yz`: a component of the symmetrised pressure tensor.
    Stress(u8, u8),
    /// `viscosity` = −P_xy/γ.
    Viscosity,
    /// `N1` = P_xx − P_yy.
    N1,
    /// `N2` = P_yy − P_zz.
    N2,
    /// `dissipation_rate`: kinetic energy dissipated per unit volume and time.
    DissipationRate,
    /// `sliding_fraction`: collisions on Walton's sliding branch over all collisions.
    SlidingFraction,
    /// Curve `vdf`: velocity distributions of all six components, D(x) and tail data.
    Vdf,
    /// Curve `cells`: PDFs of local φ, T, θ over the statistics cells (Fig. 2).
    Cells,
    /// Curve `profile`: φ, u_x, T, θ against y (Fig. 3).
    Profile,
    /// Curve `gr`: the pair correlation g(r), Eq. 22.
    Gr,
    /// Curve `corr.CxCx` …: a spatial velocity correlation, Eq. 23.
    Corr(Comp, Comp),
    /// Curve `evolution`: instantaneous T, θ, Λ from t = 0, transient included (Fig. 1b).
    Evolution,
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl Observable {
    /// Measured when a scene names none.
    pub const DEFAULT: &'static [Observable] = &[
        Observable::T,
        Observable::Theta,
        Observable::Ratio,
        Observable::Lambda,
        Observable::Kurtosis(Comp::Cx),
        Observable::Kurtosis(Comp::Omz),
        Observable::CollisionFrequency,
    ];

    /// Every observable that `all` stands for, in output order.
    pub fn all() -> Vec<Observable> {
        use Observable::*;
        let mut v = vec![T, Theta, Ratio, Lambda];
        v.extend(Comp::ALL.map(Kurtosis));
        v.extend(Comp::ALL.map(Alpha));
        v.extend(Comp::ALL.map(Delta));
        v.extend(Comp::ALL.map(TailMax));
        v.extend([CollisionFrequency, Pressure]);
        v.extend([(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)].map(|(a, b)| Stress(a, b)));
        v.extend([Viscosity, N1, N2, DissipationRate, SlidingFraction]);
        v.extend([
            Vdf,
            Cells,
            Profile,
            Gr,
            Corr(Comp::Cx, Comp::Cx),
            Corr(Comp::Omz, Comp::Omz),
            Evolution,
        ]);
        v
    }

    /// The query name.
    pub fn name(self) -> String {
        use Observable::*;
        match self {
            T => "T".into(),
            Theta => "theta".into(),
            Ratio => "ratio".into(),
            Lambda => "lambda".into(),
            Kurtosis(c) => format!("kurtosis.{}", c.name()),
            Alpha(c) => format!("alpha.{}", c.name()),
            Delta(c) => format!("delta.{}", c.name()),
            TailMax(c) => format!("tail_xmax.{}", c.name()),
            CollisionFrequency => "collision_frequency".into(),
            Pressure => "pressure".into(),
            Stress(a, b) => format!("pressure.{}{}", AXES[a as usize], AXES[b as usize]),
            Viscosity => "viscosity".into(),
            N1 => "N1".into(),
            N2 => "N2".into(),
            DissipationRate => "dissipation_rate".into(),
            SlidingFraction => "sliding_fraction".into(),
            Vdf => "vdf".into(),
            Cells => "cells".into(),
            Profile => "profile".into(),
            Gr => "gr".into(),
            Corr(a, b) => format!("corr.{}{}", a.name(), b.name()),
            Evolution => "evolution".into(),
        }
    }

    /// Every scalar query name (for messages listing the valid ones).
    pub fn names() -> Vec<String> {
        Self::all().into_iter().map(Observable::name).collect()
    }

    /// The names a target can take ([`Observable::can_be_target`]).
    pub fn target_names() -> Vec<String> {
        Self::all()
            .into_iter()
            .filter(|o| o.can_be_target())
            .map(Observable::name)
            .collect()
    }

    /// Whether a target standard error can stop a run on it: a scalar with a standard error.
    pub fn can_be_target(self) -> bool {
        !self.is_curve() && self.has_stderr()
    }

    /// What `self` brings with it unasked: the upper end of its fit for a tail exponent
    /// (`alpha`, `delta`), on which it depends; nothing for any other.
    pub fn implies(self) -> Option<Observable> {
        match self {
            Observable::Alpha(c) | Observable::Delta(c) => Some(Observable::TailMax(c)),
            _ => None,
        }
    }

    /// True for curves (histograms, profiles, correlations, evolution), false for scalars.
    pub fn is_curve(self) -> bool {
        use Observable::*;
        matches!(self, Vdf | Cells | Profile | Gr | Corr(..) | Evolution)
    }

    /// False for the scalars that have no standard error ([`Observable::TailMax`]), true
    /// for every other scalar.
    pub fn has_stderr(self) -> bool {
        !matches!(self, Observable::TailMax(_))
    }

    /// Parses a query name.
    pub fn from_name(s: &str) -> Result<Self, SceneError> {
        use Observable::*;
        let unknown = || SceneError::UnknownObservable(s.to_string());
        if let Some(o) = Self::all().into_iter().find(|o| o.name() == s) {
            return Ok(o);
        }
        if let Some(rest) = s.strip_prefix("corr.") {
            for a in Comp::ALL {
                if let Some(b) = rest.strip_prefix(a.name()).and_then(Comp::from_name) {
                    return Ok(Corr(a, b));
                }
            }
        }
        if let Some(ab) = s.strip_prefix("pressure.") {
            let ax = |c: char| AXES.iter().position(|x| x.starts_with(c)).map(|i| i as u8);
            let mut it = ab.chars();
            if let (Some(a), Some(b), None) = (it.next(), it.next(), it.next()) {
                if let (Some(a), Some(b)) = (ax(a), ax(b)) {
                    return Ok(Stress(a.min(b), a.max(b)));
                }
            }
        }
        Err(unknown())
    }
}

impl Serialize for Observable {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

impl<'de> Deserialize<'de> for Observable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Observable::from_name(&s).map_err(serde::de::Error::custom)
    }
}

/// The observables of a scene, in output order, without repeats.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct ObservableSet(Vec<Observable>);

impl ObservableSet {
    /// The set of the listed observables.
    pub fn from_slice(list: &[Observable]) -> Self {
        let mut v = list.to_vec();
        v.sort();
        v.dedup();
        ObservableSet(v)
    }

    /// Parses a comma-separated list of names; `all` means every observable.
    pub fn parse_list(s: &str) -> Result<Vec<Observable>, SceneError> {
        let mut out = Vec::new();
        for name in s.split(',').map(str::trim).filter(|x| !x.is_empty()) {
            if name == "all" {
                out.extend(Observable::all());
                continue;
            }
            out.push(Observable::from_name(name)?);
        }
        let mut seen = std::collections::BTreeSet::new();
        out.retain(|o| seen.insert(*o));
        Ok(out)
    }

    /// Whether `o` is in the set.
    pub fn has(&self, o: Observable) -> bool {
        self.0.binary_search(&o).is_ok()
    }

    /// Whether any observable satisfies `f`.
    pub fn any(&self, f: impl Fn(Observable) -> bool) -> bool {
        self.0.iter().any(|&o| f(o))
    }

    /// The observables, in output order.
    pub fn iter(&self) -> impl Iterator<Item = Observable> + '_ {
        self.0.iter().copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for o in Observable::all() {
            assert_eq!(Observable::from_name(&o.name()).unwrap(), o);
        }
        assert_eq!(
            Observable::from_name("corr.CyOmx").unwrap(),
            Observable::Corr(Comp::Cy, Comp::Omx)
        );
        assert_eq!(
            Observable::from_name("pressure.yx").unwrap(),
            Observable::Stress(0, 1)
        );
        assert!(Observable::from_name("nope").is_err());
        assert!(Observable::from_name("corr.CxQ").is_err());
        assert_eq!(
            ObservableSet::parse_list("all").unwrap().len(),
            Observable::all().len()
        );
        assert_eq!(
            ObservableSet::parse_list("T, lambda, T").unwrap(),
            vec![Observable::T, Observable::Lambda]
        );
    }
}
