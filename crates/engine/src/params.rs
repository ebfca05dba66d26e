//! The scene: every physical and run parameter of one simulation (SPEC §2.1).
//!
//! Units: sphere diameter `d = 1`, mass `m = 1`, and the unit of time in which the shear rate
//! is `γ` (`shear`); every output is in these units, so at `γ ≠ 1` temperatures scale as `γ²`
//! (only `tc` is given in units of `1/γ`, see [`Scene::speed_unit`]). A [`Scene`] is plain
//! data; [`Scene::validate`] checks every range and names the offending field, so that an
//! engine is only ever built from a valid scene.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::observables::Observable;

/// One simulation: the model (Walton's `e`, `β0`, `μ`, inertia), the box (`n`, `φ`, `γ`) and the
/// run (`collisions`, `discard`, `seed`). Its canonical JSON is the identity of a job.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Number of spheres `N` (at least 2).
    pub n: usize,
    /// Volume fraction `φ = N (π/6) d³ / L³`, in (0, 0.74).
    pub phi: f64,
    /// Normal coefficient of restitution `e`, Eq. (3), in (0, 1] (a stored scene at 0 is still
    /// read: [`Scene::validate_new`]).
    pub e: f64,
    /// Sticking tangential restitution `β0`, Eq. (8), in [−1, 1].
    pub beta0: f64,
    /// Coulomb friction coefficient `μ`, Eq. (7), ≥ 0; `f64::INFINITY` is the constant-β model
    /// (Sec. II A) exactly. Serialised as the string `"inf"` when infinite.
    #[serde(with = "mu_serde")]
    pub mu: f64,
    /// Shear rate `γ` of the Lees–Edwards uniform shear flow: 0 (homogeneous cooling state, or
    /// equilibrium when no collision dissipates) or in [`SHEAR_MIN`, `SHEAR_MAX`]. Default 1.
    /// Hard spheres have no time scale of their own, so `γ` is the unit of time: the initial
    /// temperature is `(γ d)²` and `tc` is in units of `1/γ`, and a scene at `γ` runs the scene
    /// at `γ = 1` with every time divided by `γ` and every speed multiplied by it
    /// ([`Scene::speed_unit`]).
    #[serde(default = "default_shear")]
    pub shear: f64,
    /// Reduced moment of inertia `𝓘 = 4 I/(m d²)` in [10^-6, 2/3] ([`MIN_INERTIA`]); 2/5 (solid
    /// sphere) by default.
    #[serde(default = "default_inertia")]
    pub inertia: f64,
    /// Run length in collisions per particle (`2 × collisions / N`).
    pub collisions: f64,
    /// Collisions per particle discarded as transient before statistics are taken.
    pub discard: f64,
    /// Seed of the random initial state; with the scene it determines every number.
    pub seed: u64,
    /// Duration `t_c` of the TC model of Luding & McNamara: a collision of a sphere whose
    /// previous collision was less than `t_c` ago is elastic and smooth. Default 1e-6 (in units of
    /// `1/γ`, or without shear of the initial thermal time `d/√T0`, with `T0 = 1`). 0 disables
    /// it.
    #[serde(default = "default_tc")]
    pub tc: f64,
    /// Cell edge of the neighbour grid in units of `d` (≥ 1); `None` picks one for the density.
    /// It changes no physics, only rounding, so it is part of the scene for reproducibility.
    #[serde(default)]
    pub cell_size: Option<f64>,
    /// Observables to measure; the empty list means the default set
    /// ([`Observable::DEFAULT`]).
    #[serde(default)]
    pub observables: Vec<Observable>,
    /// Target standard errors by observable name: the run ends at the first synchronisation
    /// point (every 100 collisions per particle) where all are reached, `collisions` being the
    /// cap. Empty: run to `collisions`.
    #[serde(default)]
    pub targets: BTreeMap<String, f64>,
    /// Peculiar velocities of the velocity distributions: about the imposed profile (default)
    /// or about the cell-wise means of Eq. 17 over `stat_cells³` cells.
    #[serde(default)]
    pub vdf_reference: VdfReference,
    /// Statistics cells per side, for the cell PDFs of Fig. 2 and the Eq. 17 means. Default 8.
    #[serde(default = "default_stat_cells")]
    pub stat_cells: usize,
    /// Bins of the y-profiles of Fig. 3. Default 15.
    #[serde(default = "default_profile_bins")]
    pub profile_bins: usize,
    /// Largest distance of g(r) and the velocity correlations, in d (at most L/2). Default 5.
    #[serde(default = "default_gr_rmax")]
    pub gr_rmax: f64,
    /// Shell width of g(r), in d: 1/k for a whole k, so that a shell starts at contact.
    /// Default 0.05.
    #[serde(default = "default_gr_dr")]
    pub gr_dr: f64,
}

/// The reference velocity of the peculiar velocities in the velocity distributions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VdfReference {
    /// `C = v − γ(y − L/2) e_x`, `Ω = ω − ⟨ω⟩`.
    #[default]
    Profile,
    /// `C = v − ⟨v⟩_k`, `Ω = ω − ⟨ω⟩_k` with the means of the sphere's cell k (Eq. 17).
    Cells,
}

fn default_stat_cells() -> usize {
    8
}
fn default_profile_bins() -> usize {
    15
}
fn default_gr_rmax() -> f64 {
    5.0
}
fn default_gr_dr() -> f64 {
    0.05
}

fn default_shear() -> f64 {
    1.0
}
/// Smallest reduced moment of inertia (see [`Scene::validate`]): a sphere with its mass
/// near its centre, far beyond any physical grain (a solid sphere has 0.4, a shell 2/3).
pub const MIN_INERTIA: f64 = 1e-6;

fn default_inertia() -> f64 {
    0.4
}
fn default_tc() -> f64 {
    1e-6
}

/// Fewest spheres per statistics cell (on average) when the velocity distributions are taken
/// about the cell means.
pub const MIN_PER_STAT_CELL: f64 = 8.0;

/// Largest volume fraction accepted: just below close packing `π/(3√2) ≈ 0.7405`.
pub const PHI_MAX: f64 = 0.74;
/// Most dilute volume fraction: the automatic cells hold a fixed mean occupancy below
/// φ = 0.01, so the crossings per collision grow as φ^(−2/3) (57 at φ = 0.001,
/// docs/performance.md); at φ = 1e-6 some 5 700, and a run would never end much below.
pub const PHI_MIN: f64 = 1e-6;
/// Smallest and largest non-zero shear rates: `γ` is only the unit of time, and within these
/// bounds the speeds (`~γL`), their squares and the energies stay many decades away from
/// overflow and underflow at any accepted `N` and `φ`.
pub const SHEAR_MIN: f64 = 1e-6;
/// See [`SHEAR_MIN`].
pub const SHEAR_MAX: f64 = 1e6;
/// Most collisions of a run (`collisions × N/2`): counters and collision limits stay exact
/// integers in an `f64` below 2^53 ≈ 9 × 10^15; 10^15 collisions take decades at 10^6 a second.
pub const MAX_TOTAL_COLLISIONS: f64 = 1e15;
/// Most shells of g(r) and of the velocity correlations (`gr_rmax / gr_dr`); the paper's
/// figures use 100, and every sample keeps a count per shell and observable.
pub const MAX_GR_SHELLS: f64 = 1e4;
/// What `n`, `stat_cells` and `profile_bins` must be, as the errors of [`Scene::validate`] (and
/// of a grid file's field of the wrong type) say.
pub const N_EXPECTED: &str = "an integer in [2, 10^8]";
/// See [`N_EXPECTED`].
pub const STAT_CELLS_EXPECTED: &str = "an integer in [1, 64]";
/// See [`N_EXPECTED`].
pub const PROFILE_BINS_EXPECTED: &str = "an integer in [1, 1000]";
/// Most spheres of a scene: ~20 GB of engine state at ~200 bytes a sphere (docs/performance.md),
/// and far below the range of the engine's `u32` sphere ids and calendar nodes (`3n + 2`).
pub const MAX_N: usize = 100_000_000;

impl Scene {
    /// A scene with the paper's defaults for everything but the collision parameters.
    pub fn new(n: usize, phi: f64, e: f64, beta0: f64, mu: f64) -> Self {
        Scene {
            n,
            phi,
            e,
            beta0,
            mu,
            shear: default_shear(),
            inertia: default_inertia(),
            collisions: 25_000.0,
            discard: 8_000.0,
            seed: 1,
            tc: default_tc(),
            cell_size: None,
            observables: Vec::new(),
            targets: BTreeMap::new(),
            vdf_reference: VdfReference::Profile,
            stat_cells: default_stat_cells(),
            profile_bins: default_profile_bins(),
            gr_rmax: default_gr_rmax(),
            gr_dr: default_gr_dr(),
        }
    }

    /// [`Scene::validate`], and refuses a scene that can only fail, for a new job or run: at
    /// `e = 0` every collision leaves its pair touching at rest (to rounding), and they collide
    /// again at the same instant without end ([`crate::EngineError::NoProgress`]); `e → 0`
    /// runs (`e = 0.001` does). Stores and snapshots that hold such a scene stay readable:
    /// they are checked by [`Scene::validate`] alone.
    pub fn validate_new(&self) -> Result<(), SceneError> {
        self.validate()?;
        if self.e == 0.0 {
            return Err(SceneError::OutOfRange {
                field: "e",
                value: fmt_value(self.e),
                expected: "a number in (0, 1]: at e = 0 a collision leaves its pair at rest \
                           against each other, colliding again at one instant without end \
                           (e = 0.001 runs)"
                    .into(),
            });
        }
        Ok(())
    }

    /// Checks every field; the error names the field and its value.
    pub fn validate(&self) -> Result<(), SceneError> {
        fn bad(field: &'static str, value: f64, expected: &'static str) -> SceneError {
            SceneError::OutOfRange {
                field,
                value: fmt_value(value),
                expected: expected.into(),
            }
        }
        if !(2..=MAX_N).contains(&self.n) {
            return Err(bad("n", self.n as f64, N_EXPECTED));
        }
        if !(self.phi >= PHI_MIN && self.phi < PHI_MAX) {
            return Err(bad("phi", self.phi, "a number in [1e-6, 0.74)"));
        }
        if !(0.0..=1.0).contains(&self.e) {
            // What a new scene takes (`validate_new` refuses 0 too).
            return Err(bad("e", self.e, "a number in (0, 1]"));
        }
        if !(-1.0..=1.0).contains(&self.beta0) {
            return Err(bad("beta0", self.beta0, "a number in [-1, 1]"));
        }
        if self.mu.is_nan() || self.mu < 0.0 {
            return Err(bad("mu", self.mu, "a number ≥ 0 or inf"));
        }
        if !(self.shear == 0.0 || (SHEAR_MIN..=SHEAR_MAX).contains(&self.shear)) {
            return Err(bad("shear", self.shear, "0 or a number in [1e-6, 1e6]"));
        }
        // The spin term of the contact velocity, `k × (ω_i + ω_j)`, has no part along k, but
        // its rounding has one of order ε|ω| ~ ε/√𝓘: below 10^-6 that breaks the
        // conservation of energy (relative drift 6e-13 over 500 collisions per particle at
        // 10^-9, 2e-7 at 10^-20) and then the run.
        if !(self.inertia >= MIN_INERTIA && self.inertia <= 2.0 / 3.0 + 1e-12) {
            return Err(bad("inertia", self.inertia, "a number in [1e-6, 2/3]"));
        }
        if !(self.collisions.is_finite() && self.collisions > 0.0) {
            return Err(bad("collisions", self.collisions, "a finite number > 0"));
        }
        if self.collisions * self.n as f64 / 2.0 > MAX_TOTAL_COLLISIONS {
            return Err(bad(
                "collisions",
                self.collisions,
                "a number with collisions × n/2 ≤ 10^15 collisions in all",
            ));
        }
        if !(self.discard.is_finite() && self.discard >= 0.0 && self.discard < self.collisions) {
            return Err(bad(
                "discard",
                self.discard,
                "a number ≥ 0 and < collisions",
            ));
        }
        if !(self.tc.is_finite() && self.tc >= 0.0) {
            return Err(bad("tc", self.tc, "a finite number ≥ 0"));
        }
        if let Some(w) = self.cell_size {
            if !(w.is_finite() && w >= 1.0) {
                return Err(bad("cell_size", w, "a number ≥ 1 (the diameter)"));
            }
        }
        if !(1..=64).contains(&self.stat_cells) {
            return Err(bad(
                "stat_cells",
                self.stat_cells as f64,
                STAT_CELLS_EXPECTED,
            ));
        }
        // Cell-wise means of a handful of spheres subtract much of each sphere's own velocity
        // and distort the distributions (κ ≈ 3.6 for a Maxwellian gas at two per cell).
        if self.vdf_reference == VdfReference::Cells
            && (self.n as f64) < MIN_PER_STAT_CELL * (self.stat_cells as f64).powi(3)
        {
            return Err(SceneError::OutOfRange {
                field: "stat_cells",
                value: self.stat_cells.to_string(),
                expected: "at most (n/8)^(1/3) cells per side with vdf_reference = cells (≥ 8 spheres per cell)"
                    .into(),
            });
        }
        if !(1..=1000).contains(&self.profile_bins) {
            return Err(bad(
                "profile_bins",
                self.profile_bins as f64,
                PROFILE_BINS_EXPECTED,
            ));
        }
        if !(self.gr_rmax.is_finite() && self.gr_rmax > 1.0) {
            return Err(bad("gr_rmax", self.gr_rmax, "a number > 1"));
        }
        if !(self.gr_dr.is_finite() && self.gr_dr > 0.0 && self.gr_dr < self.gr_rmax) {
            return Err(bad("gr_dr", self.gr_dr, "a number in (0, gr_rmax)"));
        }
        // The shells counted are those out to the radius measured: beyond half the box the
        // radius is cut to L/2 (`observables::layout`), so a far `gr_rmax` asks for no more.
        if self.gr_rmax.min(0.5 * self.box_length()) / self.gr_dr > MAX_GR_SHELLS {
            return Err(bad(
                "gr_dr",
                self.gr_dr,
                "a number ≥ min(gr_rmax, L/2)/10^4 (at most 10^4 shells)",
            ));
        }
        // The shells start at r = 0, so one of their edges must fall on contact, r = d:
        // otherwise the shell across it is partly empty (no pair is closer than d) and g(r)
        // there, the contact value, reads low (by a third at gr_dr = 0.03).
        let per_diameter = (1.0 / self.gr_dr).round();
        if (per_diameter * self.gr_dr - 1.0).abs() > 1e-9 {
            return Err(bad(
                "gr_dr",
                self.gr_dr,
                "1/k for a whole k (e.g. 0.05, 0.1, 0.025), so that a shell starts at contact",
            ));
        }
        for (name, &target) in &self.targets {
            let o = Observable::from_name(name)
                .map_err(|_| SceneError::UnknownObservable(name.clone()))?;
            if !o.can_be_target() {
                return Err(SceneError::OutOfRange {
                    field: "targets",
                    value: name.clone(),
                    expected: "the name of a scalar observable with a standard error".into(),
                });
            }
            if !(target.is_finite() && target > 0.0) {
                return Err(bad("targets", target, "a standard error > 0"));
            }
        }
        let l = self.box_length();
        if l < 2.0 {
            return Err(SceneError::BoxTooSmall { length: l });
        }
        crate::init::check_start(self.n, self.phi)?;
        if let Some(w) = self.cell_size {
            if w > l {
                return Err(SceneError::OutOfRange {
                    field: "cell_size",
                    value: fmt_value(w),
                    expected: format!("a number ≤ the box edge L = {l:.3}").into(),
                });
            }
        }
        Ok(())
    }

    /// The unit of speed: `γ d` under shear, else the initial thermal speed `√T0 = 1`. The
    /// initial temperatures are its square and `tc` is in units of `d` over it, so that `γ`
    /// is only the unit of time (`tests/shear.rs` runs a scene at three rates).
    pub fn speed_unit(&self) -> f64 {
        if self.shear > 0.0 {
            self.shear
        } else {
            1.0
        }
    }

    /// Box edge `L = (N π / (6 φ))^{1/3}` of the cubic periodic box.
    pub fn box_length(&self) -> f64 {
        (self.n as f64 * std::f64::consts::PI / (6.0 * self.phi)).cbrt()
    }

    /// Number density `n = N / L³ = 6 φ / π`.
    pub fn number_density(&self) -> f64 {
        6.0 * self.phi / std::f64::consts::PI
    }

    /// True when collisions can change spins: rough (`β0 > −1`) and frictional (`μ > 0`).
    pub fn is_rough(&self) -> bool {
        self.beta0 > -1.0 && self.mu > 0.0
    }

    /// True when no collision dissipates energy: `e = 1` and either smooth or `β0 = 1` with
    /// `μ = ∞` (perfectly rough, always sticking).
    pub fn is_conservative(&self) -> bool {
        self.e == 1.0 && (!self.is_rough() || (self.beta0 == 1.0 && self.mu.is_infinite()))
    }

    /// The observables this scene measures (the default set when none were named).
    pub fn observable_set(&self) -> crate::observables::ObservableSet {
        let mut list = if self.observables.is_empty() {
            Observable::DEFAULT.to_vec()
        } else {
            self.observables.clone()
        };
        // A target needs its observable measured.
        list.extend(
            self.targets
                .keys()
                .filter_map(|k| Observable::from_name(k).ok()),
        );
        // A tail exponent comes with the upper end of its fit (`Observable::implies`).
        let implied: Vec<Observable> = list.iter().filter_map(|o| o.implies()).collect();
        list.extend(implied);
        crate::observables::ObservableSet::from_slice(&list)
    }
}

/// Formats a parameter value for an error message, with `inf` for infinity.
pub fn fmt_value(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_string()
    } else if v != 0.0 && !(1e-4..1e15).contains(&v.abs()) {
        // `1e200`, not two hundred digits.
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Whether `text` names μ = ∞: `inf` or `infinity`, in any case (the one rule of grid files,
/// flags and `--where`).
pub fn is_infinity_word(text: &str) -> bool {
    text.eq_ignore_ascii_case("inf") || text.eq_ignore_ascii_case("infinity")
}

/// Serde of `μ`: a number, or the string `"inf"` for the constant-β model.
pub mod mu_serde {
    use serde::{de, Deserialize, Deserializer, Serializer};

    /// Writes `μ`, as `"inf"` when infinite in human-readable formats (JSON has no
    /// infinity); binary formats get the plain number.
    pub fn serialize<S: Serializer>(mu: &f64, s: S) -> Result<S::Ok, S::Error> {
        if s.is_human_readable() && mu.is_infinite() && *mu > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_f64(*mu)
        }
    }

    /// Reads `μ` from a number or from `"inf"`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum NumOrStr {
            Num(f64),
            Str(String),
        }
        if !d.is_human_readable() {
            return f64::deserialize(d);
        }
        match NumOrStr::deserialize(d)? {
            NumOrStr::Num(x) => Ok(x),
            NumOrStr::Str(s) if super::is_infinity_word(&s) => Ok(f64::INFINITY),
            NumOrStr::Str(s) => Err(de::Error::custom(format!(
                "expected a number ≥ 0 or \"inf\", got \"{s}\""
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observables::Comp;

    /// A tail exponent brings the upper end of its fit; nothing else does, and the end takes
    /// no target.
    #[test]
    fn a_tail_fit_reports_its_range() {
        let mut s = Scene::new(1000, 0.01, 0.9, 0.0, f64::INFINITY);
        s.observables = vec![Observable::T, Observable::Delta(Comp::Omz)];
        let set = s.observable_set();
        assert!(set.has(Observable::TailMax(Comp::Omz)));
        assert!(!set.has(Observable::TailMax(Comp::Cx)));
        s.observables = vec![Observable::T, Observable::Vdf];
        assert!(!s
            .observable_set()
            .any(|o| matches!(o, Observable::TailMax(_))));
        s.targets.insert("tail_xmax.Cx".into(), 0.1);
        let msg = s.validate().unwrap_err().to_string();
        assert!(
            msg.contains("tail_xmax.Cx") && msg.contains("standard error"),
            "{msg}"
        );
    }

    #[test]
    fn defaults_are_valid_and_ranges_are_checked() {
        let s = Scene::new(1000, 0.01, 0.9, 0.0, f64::INFINITY);
        s.validate().unwrap();
        let mut bad = s.clone();
        bad.e = 1.1;
        let msg = bad.validate().unwrap_err().to_string();
        assert!(msg.contains("e") && msg.contains("1.1"), "{msg}");
        let mut bad = s.clone();
        bad.beta0 = -1.5;
        assert!(bad.validate().is_err());
        let mut bad = s.clone();
        bad.phi = 0.74;
        assert!(bad.validate().is_err());
        let mut bad = s.clone();
        bad.n = 1;
        assert!(bad.validate().is_err());
        let mut bad = s.clone();
        bad.n = MAX_N + 1;
        assert!(bad.validate().unwrap_err().to_string().starts_with("n: "));
        let mut bad = s.clone();
        bad.mu = -1.0;
        assert!(bad.validate().unwrap_err().to_string().contains("mu"));
        // The shear rate is the unit of time: 0, or within decades of 1 on either side.
        for (shear, ok) in [
            (0.0, true),
            (1e-6, true),
            (1e6, true),
            (1e-7, false),
            (2e6, false),
        ] {
            let mut t = s.clone();
            t.shear = shear;
            assert_eq!(t.validate().is_ok(), ok, "shear {shear}");
        }
        let mut bad = s.clone();
        bad.shear = 1e200;
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "shear: expected 0 or a number in [1e-6, 1e6], got 1e200"
        );
        // At most 10^4 shells of g(r), and 10^15 collisions in all.
        let mut t = s.clone();
        t.gr_dr = t.gr_rmax / 1e4;
        t.validate().unwrap();
        t.gr_dr = 1e-9;
        assert!(t.validate().unwrap_err().to_string().starts_with("gr_dr: "));
        // Shells whose edges miss contact.
        for dr in [0.03, 0.3, 0.07] {
            t.gr_dr = dr;
            assert_eq!(
                t.validate().unwrap_err().to_string(),
                format!(
                    "gr_dr: expected 1/k for a whole k (e.g. 0.05, 0.1, 0.025), so that a shell \
                     starts at contact, got {dr}"
                )
            );
        }
        for dr in [0.05, 0.1, 0.025, 1.0 / 3.0, 0.5, 1.0] {
            t.gr_dr = dr;
            t.validate().unwrap();
        }
        t.gr_dr = 0.05;
        // A radius beyond half the box is measured out to L/2 (L = 37.41 here), and the
        // shells are counted to there: 374 of them at the default width, not 2 × 10^4.
        t.gr_rmax = 1000.0;
        t.validate().unwrap();
        t.gr_dr = 0.5 * t.box_length() / 1e4 * 0.99;
        assert!(t.validate().unwrap_err().to_string().starts_with("gr_dr: "));
        t.gr_rmax = 5.0;
        t.gr_dr = 0.05;
        // Cells no wider than the box, which the message gives.
        t.cell_size = Some(40.0);
        assert_eq!(
            t.validate().unwrap_err().to_string(),
            "cell_size: expected a number ≤ the box edge L = 37.411, got 40"
        );
        t.cell_size = Some(37.0);
        t.validate().unwrap();
        t.cell_size = None;
        let mut t = s;
        t.collisions = 2e12; // 10^15 collisions of N = 1000
        t.validate().unwrap();
        t.collisions = 2.1e12;
        assert!(t
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("collisions: "));
    }

    #[test]
    fn cell_referenced_distributions_need_spheres_in_every_cell() {
        let mut s = Scene::new(1000, 0.01, 0.9, 0.0, 1.0);
        s.vdf_reference = VdfReference::Cells;
        s.stat_cells = 8; // ~2 spheres per cell
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("stat_cells"));
        s.stat_cells = 4; // ~16
        s.validate().unwrap();
        s.vdf_reference = VdfReference::Profile;
        s.stat_cells = 8; // the cell PDFs alone are fine with few per cell
        s.validate().unwrap();
    }

    #[test]
    fn mu_reads_inf_in_any_case_and_writes_inf() {
        let scene = |mu: &str| {
            let mut v = serde_json::to_value(Scene::new(10, 0.01, 0.9, 0.0, 1.0)).unwrap();
            v["mu"] = serde_json::from_str(mu).unwrap();
            serde_json::from_value::<Scene>(v)
        };
        for word in [
            r#""inf""#,
            r#""Inf""#,
            r#""INF""#,
            r#""infinity""#,
            r#""Infinity""#,
        ] {
            let s = scene(word).unwrap();
            assert_eq!(s.mu, f64::INFINITY, "{word}");
            assert_eq!(serde_json::to_value(&s).unwrap()["mu"], "inf");
        }
        let err = scene(r#""infinite""#).unwrap_err().to_string();
        assert!(err.contains(r#"got "infinite""#), "{err}");
        assert_eq!(scene("0.5").unwrap().mu, 0.5);
    }

    #[test]
    fn box_length_gives_the_volume_fraction() {
        let s = Scene::new(8000, 0.01, 0.9, 0.0, 0.1);
        let l = s.box_length();
        let phi = s.n as f64 * std::f64::consts::PI / 6.0 / (l * l * l);
        assert!((phi - 0.01).abs() < 1e-14);
    }
}
