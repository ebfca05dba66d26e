//! Steady-state observables (paper Sec. II C and III; SPEC §2.3) and their estimators.
//!
//! Peculiar velocities are taken about the imposed profile and the mean spin:
//! `C = v − u_x(y) e_x` with `u_x(y) = γ (y − L/2)`, `Ω = ω − ⟨ω⟩` (⟨ω⟩ the instantaneous mean
//! over all spheres). With `m = d = 1` and `I = 𝓘/4`:
//!
//! ```text
//! T = ⟨C·C⟩/3                                   (Eq. 14a)
//! θ = (I/3m) ⟨Ω·Ω⟩ = (𝓘/12) ⟨Ω·Ω⟩               (Eq. 14b)
//! ratio = θ/(θ + T)                             (left side of Eq. 15)
//! Λ = (1/N) Σ_i (C_i·Ω_i)² / (C_i² Ω_i²)          (Eq. 16)
//! κ = μ4 / μ2²,  μ_n = ⟨(x − x̄)^n⟩               (Eqs. 19–20), for x = C_x and Ω_z
//! ν = 2 (collisions) / (N t)                    collisions per particle per unit time
//! ```
//!
//! Each sample, taken at a fixed interval of time in the steady state, records the primitive
//! averages below; every reported number is a function of their means (`T`, `θ` and `Λ` the
//! time average of the instantaneous value; `κ` from the pooled moments of all samples; `ν` the
//! ratio of collisions to time), with the jackknife error of `stats.rs`.

use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::stats::{Blocks, Estimate};

/// An observable that a scene can ask for, by its query name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Observable {
    /// Translational temperature `T`, Eq. 14a.
    #[serde(rename = "T")]
    T,
    /// Rotational temperature `θ`, Eq. 14b.
    #[serde(rename = "theta")]
    Theta,
    /// `θ/(θ+T)`, Eq. 15.
    #[serde(rename = "ratio")]
    Ratio,
    /// Orientational correlation `Λ`, Eq. 16.
    #[serde(rename = "lambda")]
    Lambda,
    /// Kurtosis of `C_x`, Eq. 19.
    #[serde(rename = "kurtosis.Cx")]
    KurtosisCx,
    /// Kurtosis of `Ω_z`, Eq. 19.
    #[serde(rename = "kurtosis.Omz")]
    KurtosisOmz,
    /// Collisions per particle per unit time.
    #[serde(rename = "collision_frequency")]
    CollisionFrequency,
}

impl Observable {
    /// Every observable, in output order.
    pub const ALL: &'static [Observable] = &[
        Observable::T,
        Observable::Theta,
        Observable::Ratio,
        Observable::Lambda,
        Observable::KurtosisCx,
        Observable::KurtosisOmz,
        Observable::CollisionFrequency,
    ];

    /// Measured when a scene names none.
    pub const DEFAULT: &'static [Observable] = Self::ALL;

    /// The query name.
    pub fn name(self) -> &'static str {
        match self {
            Observable::T => "T",
            Observable::Theta => "theta",
            Observable::Ratio => "ratio",
            Observable::Lambda => "lambda",
            Observable::KurtosisCx => "kurtosis.Cx",
            Observable::KurtosisOmz => "kurtosis.Omz",
            Observable::CollisionFrequency => "collision_frequency",
        }
    }

    /// All query names.
    pub fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|o| o.name()).collect()
    }

    /// Parses a query name; `all` is not an observable (see [`ObservableSet::parse_list`]).
    pub fn from_name(s: &str) -> Result<Self, SceneError> {
        Self::ALL
            .iter()
            .copied()
            .find(|o| o.name() == s)
            .ok_or_else(|| SceneError::UnknownObservable(s.to_string()))
    }

    fn bit(self) -> u32 {
        1 << (self as u32)
    }
}

/// A set of observables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ObservableSet(u32);

impl ObservableSet {
    /// The set of the listed observables.
    pub fn from_slice(list: &[Observable]) -> Self {
        ObservableSet(list.iter().fold(0, |acc, o| acc | o.bit()))
    }

    /// Parses a comma-separated list of names; `all` means every observable.
    pub fn parse_list(s: &str) -> Result<Vec<Observable>, SceneError> {
        let mut out = Vec::new();
        for name in s.split(',').map(str::trim).filter(|x| !x.is_empty()) {
            if name == "all" {
                return Ok(Observable::ALL.to_vec());
            }
            let o = Observable::from_name(name)?;
            if !out.contains(&o) {
                out.push(o);
            }
        }
        Ok(out)
    }

    /// Whether `o` is in the set.
    #[inline(always)]
    pub fn has(self, o: Observable) -> bool {
        self.0 & o.bit() != 0
    }

    /// The observables of the set, in output order.
    pub fn iter(self) -> impl Iterator<Item = Observable> {
        Observable::ALL
            .iter()
            .copied()
            .filter(move |o| self.has(*o))
    }

    /// Whether peculiar velocities `C` are needed.
    pub fn needs_c(self) -> bool {
        self.has(Observable::T)
            || self.has(Observable::Ratio)
            || self.has(Observable::Lambda)
            || self.has(Observable::KurtosisCx)
    }

    /// Whether peculiar spins `Ω` are needed.
    pub fn needs_omega(self) -> bool {
        self.has(Observable::Theta)
            || self.has(Observable::Ratio)
            || self.has(Observable::Lambda)
            || self.has(Observable::KurtosisOmz)
    }
}

/// Index of each primitive average in a sample.
pub mod prim {
    /// Instantaneous `T`.
    pub const T: usize = 0;
    /// Instantaneous `θ`.
    pub const THETA: usize = 1;
    /// Instantaneous `Λ`.
    pub const LAMBDA: usize = 2;
    /// `⟨C_x^n⟩`, n = 1…4, at `CX + n − 1`.
    pub const CX: usize = 3;
    /// `⟨Ω_z^n⟩`, n = 1…4, at `OZ + n − 1`.
    pub const OZ: usize = 7;
    /// Time since the previous sample.
    pub const DT: usize = 11;
    /// Collisions since the previous sample.
    pub const DCOLL: usize = 12;
    /// Number of primitives.
    pub const N: usize = 13;
}

/// One sample's primitive averages.
pub type Sample = [f64; prim::N];

/// Kurtosis `μ4/μ2²` from the raw moments `m1…m4` (Eq. 19 with the central moments of Eq. 20).
pub fn kurtosis(m: &[f64]) -> f64 {
    let (m1, m2, m3, m4) = (m[0], m[1], m[2], m[3]);
    let mu2 = m2 - m1 * m1;
    let mu4 = m4 - 4.0 * m1 * m3 + 6.0 * m1 * m1 * m2 - 3.0 * m1.powi(4);
    mu4 / (mu2 * mu2)
}

/// The estimate of one observable from the batched samples of a run of `n` spheres.
pub fn estimate(o: Observable, blocks: &Blocks<{ prim::N }>, n: usize) -> Estimate {
    let n = n as f64;
    match o {
        Observable::T => blocks.estimate(|m| m[prim::T]),
        Observable::Theta => blocks.estimate(|m| m[prim::THETA]),
        Observable::Ratio => blocks.estimate(|m| m[prim::THETA] / (m[prim::THETA] + m[prim::T])),
        Observable::Lambda => blocks.estimate(|m| m[prim::LAMBDA]),
        Observable::KurtosisCx => blocks.estimate(|m| kurtosis(&m[prim::CX..prim::CX + 4])),
        Observable::KurtosisOmz => blocks.estimate(|m| kurtosis(&m[prim::OZ..prim::OZ + 4])),
        Observable::CollisionFrequency => {
            blocks.estimate(|m| 2.0 * m[prim::DCOLL] / (n * m[prim::DT]))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for o in Observable::ALL {
            assert_eq!(Observable::from_name(o.name()).unwrap(), *o);
        }
        assert!(Observable::from_name("nope").is_err());
        assert_eq!(
            ObservableSet::parse_list("all").unwrap().len(),
            Observable::ALL.len()
        );
        assert_eq!(
            ObservableSet::parse_list("T, lambda").unwrap(),
            vec![Observable::T, Observable::Lambda]
        );
    }

    #[test]
    fn kurtosis_of_known_moments() {
        // Gaussian with mean 1, variance 4: raw moments 1, 5, 13, 73 → κ = 3.
        assert!((kurtosis(&[1.0, 5.0, 13.0, 73.0]) - 3.0).abs() < 1e-12);
        // Uniform on [−1, 1]: κ = 9/5.
        assert!((kurtosis(&[0.0, 1.0 / 3.0, 0.0, 0.2]) - 1.8).abs() < 1e-12);
    }
}
