//! The result of a run: steady-state statistics, run information and conservation checks.

use serde::{Deserialize, Serialize};

use crate::counters::Counters;
use crate::observables::{self, Curves, Observable};
use crate::sim::{enskog_collision_frequency, Engine};
use crate::stats::Estimate;
use crate::vec3::{norm2, sub};

/// Version of the estimators behind a [`Report`]: what its statistics mean and how their
/// error bars are made. Results kept by a caller (the store's jobs) carry it, so that those
/// made by older estimators can be told apart and measured again; the trajectory of a scene
/// and seed does not depend on it. Raise it whenever a statistic or its error bar changes
/// for the same trajectory, and say here what changed. A change to what the statistics
/// accumulate during a run must raise [`crate::FORMAT_VERSION`] too: a job resumed from a
/// checkpoint of the old sums would otherwise finish under the new version.
///
/// Version 1: the estimators of the first stores that recorded a version: Eq. 17's cell
/// reference about the cell means of the velocities about the imposed profile, Eq. 18's
/// deviation against the Gaussian's mean over each bin, Fig. 2's whole-count cell bins, and
/// blocking errors with the lag-1 factor ([`crate::stats::Blocks`]). Results stored without a
/// version predate it and may differ in those. Within version 1 the stopping rule of targets
/// changed ([`crate::stats::Estimate::surely_below`]): a job stopped by a target before that
/// may have stopped earlier than one would now, and its results are those of the run it made;
/// and so did the sampling of a gas whose next sample lay beyond the synchronisation interval
/// just ended (one heating by orders of magnitude from T = 1, as at φ ≤ 10^-3), which took
/// fewer samples, or none, before. Every other job is unchanged (the paper's scenes, heating
/// ones included, to the bit), so the version, which would send them all to be run again,
/// stays. So too when runs on which the TC model fires often ([`TC_FRACTION_MAX`]) came to be
/// flagged not steady: their numbers are unchanged, and a store's older `steady` of such a run
/// reads 1.
pub const RESULTS_VERSION: u32 = 1;

/// Largest |z| of the half-run drift test that still counts as steady.
pub const DRIFT_Z_MAX: f64 = 4.0;

/// Largest share of collisions that the TC model may make elastic in a run whose numbers
/// count as the scene's. Where it fires more, the gas is near an inelastic collapse and the
/// numbers depend on `tc`: at φ = 0.1, N = 1000, the collision frequency at tc = 10⁻⁶ and
/// 10⁻⁸ differs by 0.3% of itself (within its errors) where the model fires on 0.1% of
/// collisions (e = 0.3), by 7% (4 errors) at 0.6–0.9% (e = 0.25), and by 17% at 3% (e = 0.2).
/// The paper's scenes stay below 10⁻⁵.
pub const TC_FRACTION_MAX: f64 = 2e-3;

/// What a run measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Collisions per particle, `2 × collisions / N`.
    pub collisions_per_particle: f64,
    /// Collisions.
    pub collisions: u64,
    /// Events of every kind handled.
    pub events: u64,
    /// Simulated time.
    pub time: f64,
    /// Cells per side of the neighbour grid.
    pub cells_per_side: usize,
    /// Whether the statistics come from a steady state (see [`Report::steady_reason`]).
    pub steady: bool,
    /// Why the run is not steady, if it is not.
    pub steady_reason: Option<String>,
    /// Half-run drift statistic of `T` (and `θ`, the larger in magnitude).
    pub drift_z: Option<f64>,
    /// Every event counter.
    pub counters: Counters,
    /// One estimate per requested scalar observable, in output order.
    pub stats: Vec<(String, Estimate)>,
    /// The requested curves, by name.
    pub curves: Curves,
    /// Whether the run ended early because every target standard error was reached.
    pub stopped_by_target: bool,
    /// Relative change of the kinetic energy (translational in the flow frame + rotational)
    /// from the start: zero up to rounding for a conservative scene without shear.
    pub energy_drift: f64,
    /// Change of the total peculiar momentum over the sum of the peculiar speeds.
    pub momentum_drift: f64,
}

impl Engine {
    /// The statistics of the run so far.
    pub fn report(&self) -> Report {
        let stats = self
            .obs
            .iter()
            .filter(|o| !o.is_curve())
            .map(|o| (o.name(), self.estimate(o)))
            .collect();
        let curves = observables::curves(&self.lay, &self.blocks, &self.scene, &self.evolution);
        let rough = self.scene.is_rough();
        let (t, th) = (self.lay.t, self.lay.theta);
        let dz_t = self.blocks.drift(|m| m[t]);
        let dz_th = if rough {
            self.blocks.drift(|m| m[th])
        } else {
            None
        };
        let drift_z = match (dz_t, dz_th) {
            (Some(a), Some(b)) => Some(if b.abs() > a.abs() { b } else { a }),
            (a, b) => a.or(b),
        };
        let steady_reason = if self.scene.shear > 0.0 && self.scene.is_conservative() {
            Some("no dissipation under shear: the temperature grows without bound".to_string())
        } else if self.scene.shear == 0.0 && !self.scene.is_conservative() {
            // Without shear nothing feeds a dissipative gas: it cools for ever (Haff's law,
            // T ∝ (1 + t/τ)^−2), and a decay that slow can pass the half-run test, whose
            // errors come from the same drifting batches.
            Some("no shear to feed a dissipative gas: it cools without a steady state".to_string())
        } else {
            match drift_z {
                None => Some(self.too_few_samples()),
                Some(z) if z.is_nan() || z.abs() > DRIFT_Z_MAX => Some(format!(
                    "the second half differs from the first by {z:.1} standard errors"
                )),
                Some(_) => None,
            }
        };
        let tc_fraction =
            self.counters.tc_collisions as f64 / self.counters.collisions.max(1) as f64;
        let tc_reason = (tc_fraction > TC_FRACTION_MAX).then(|| {
            format!(
                "the TC model made {:.2}% of the collisions elastic (more than {}%): near an \
                 inelastic collapse the numbers depend on tc = {}, not on the scene alone",
                100.0 * tc_fraction,
                100.0 * TC_FRACTION_MAX,
                crate::params::fmt_value(self.scene.tc)
            )
        });
        // Both reasons, where both hold: either alone would hide the other.
        let steady_reason = match (steady_reason, tc_reason) {
            (Some(a), Some(b)) => Some(format!("{a}; and {b}")),
            (a, b) => a.or(b),
        };
        let (energy_drift, momentum_drift) = self.conservation();
        Report {
            collisions_per_particle: self.collisions_per_particle(),
            collisions: self.counters.collisions,
            events: self.counters.events + self.counters.epochs + self.counters.samples,
            time: self.time(),
            cells_per_side: self.cells_per_side(),
            steady: steady_reason.is_none(),
            steady_reason,
            drift_z,
            counters: self.counters.clone(),
            stats,
            curves,
            stopped_by_target: self.stopped_by_target,
            energy_drift,
            momentum_drift,
        }
    }

    /// Why a run has too few samples to test for drift: how many it kept, and, when its
    /// spheres collided far more often than a gas at its present temperature would in the
    /// time the run took (ten times the Enskog collision frequency at that temperature, over
    /// the whole run: a gas heating towards it collides less), that its clock hardly moved
    /// while they collided, the mark of an inelastic collapse.
    fn too_few_samples(&self) -> String {
        let kept = (self.collisions_per_particle() - self.scene.discard).max(0.0);
        let samples = self.blocks.samples();
        let mut reason = format!(
            "too few samples after the transient to test for drift ({samples} over {kept:.0} \
             collisions per particle)"
        );
        let temperature = self.sample(false)[self.lay.t];
        let expected = enskog_collision_frequency(self.scene.phi, temperature) * self.time();
        if self.collisions_per_particle() > 10.0 * expected {
            let cause = if self.scene.e == 1.0 {
                "spheres caged in a packing denser than the Enskog rate allows for?".to_string()
            } else if self.scene.tc > 0.0 {
                format!(
                    "an inelastic collapse? (the TC model, tc = {}, did not prevent it: a \
                     longer tc may)",
                    self.scene.tc
                )
            } else {
                "an inelastic collapse? (the TC model, tc > 0, prevents it)".to_string()
            };
            reason.push_str(&format!(
                ": the clock hardly moved while the spheres collided ({:.0} collisions per \
                 particle where the gas at its temperature would make {expected:.2}), {cause}",
                self.collisions_per_particle()
            ));
        }
        reason
    }

    /// The conservation checks now, as [`Report::energy_drift`] and
    /// [`Report::momentum_drift`] give them: the relative change of the kinetic energy since
    /// the start, and the change of the total peculiar momentum over the sum of the peculiar
    /// speeds. At every synchronisation point they make the drift against run time.
    pub fn conservation(&self) -> (f64, f64) {
        let (e, p) = self.energy_momentum();
        let speed_sum: f64 = self
            .kin
            .iter()
            .map(|k| norm2(self.peculiar(k)).sqrt())
            .sum();
        (
            (e - self.e0) / self.e0,
            norm2(sub(p, self.p0)).sqrt() / speed_sum,
        )
    }

    /// The estimate of one observable so far (NaN when it is not measured or no batch is
    /// complete).
    pub fn estimate(&self, o: Observable) -> Estimate {
        observables::scalar(o, &self.lay, &self.blocks, &self.scene)
    }
}
