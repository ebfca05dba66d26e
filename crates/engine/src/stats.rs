//! Batch means with a jackknife: standard errors that account for time correlation.
//!
//! Samples (vectors of `dim` primitive averages taken at equal time intervals) are summed into
//! consecutive batches. The batch length doubles whenever [`MAX_BATCHES`] are full (pairs are
//! merged), so memory is constant and there are always between `MAX_BATCHES/2` and
//! `MAX_BATCHES` batches of equal length, each long against the correlation time once the run
//! is long. An estimate `f(mean of primitives)` gets its error from the delete-one-batch
//! jackknife (Efron 1982; for a plain mean it is exactly the batch-means standard error):
//!
//! ```text
//! f₍₋b₎ = f(mean over all batches but b),  σ² = (B−1)/B Σ_b (f₍₋b₎ − mean_b f₍₋b₎)²
//! ```
//!
//! [`Blocks::drift`] compares the first and second halves of the run in units of their
//! combined error (each half's own blocking plateau): a steady state has |z| of order 1.

use serde::{Deserialize, Serialize};

/// Most batches kept; when full they are merged pairwise.
pub const MAX_BATCHES: usize = 128;

/// Fewest batches of a blocking level that the error may be taken from.
pub const MIN_BATCHES: usize = 8;

/// A mean with its standard error and the number of batches behind it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The estimate.
    pub mean: f64,
    /// Its standard error (NaN when fewer than 2 batches).
    pub stderr: f64,
    /// Number of batches used.
    pub blocks: usize,
}

impl Estimate {
    /// Whether its error comes from a blocking level that a coarser one (of at least
    /// [`MIN_BATCHES`] batches) confirmed as the plateau: at least `2 MIN_BATCHES` batches.
    /// An error from the coarsest level (8–15 batches) is one whose batches may still be
    /// short against the correlation time, so that it may read low; a run is not stopped on it
    /// (targets, [`crate::Engine::advance`]).
    pub fn plateau_confirmed(&self) -> bool {
        self.blocks >= 2 * MIN_BATCHES
    }

    /// Whether its error is below `target` with confidence: from a confirmed plateau, and
    /// below it by twice the error's own relative uncertainty, `1/√(2(B−1))` for `B` batches
    /// (so 1.37 times below it at 16 batches, 1.18 times at 64). A run stopped the first time
    /// its error merely reads below the target stops on low readings of it (which scatter by
    /// that much), and keeps them.
    pub fn surely_below(&self, target: f64) -> bool {
        let spread = 1.0 / (2.0 * (self.blocks as f64 - 1.0)).sqrt();
        self.plateau_confirmed() && self.stderr * (1.0 + 2.0 * spread) <= target
    }
}

/// Batched sums of `dim` primitive quantities.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Blocks {
    dim: usize,
    /// Completed batches, `dim` sums each, one after the other.
    batches: Vec<f64>,
    /// The batch being filled.
    partial: Vec<f64>,
    partial_count: u64,
    /// Samples per completed batch.
    batch_len: u64,
}

impl Blocks {
    /// Batches of samples with `dim` primitives.
    pub fn new(dim: usize) -> Self {
        Blocks {
            dim,
            batches: Vec::new(),
            partial: vec![0.0; dim],
            partial_count: 0,
            batch_len: 1,
        }
    }

    /// Number of primitives per sample.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Adds one sample.
    pub fn push(&mut self, x: &[f64]) {
        assert_eq!(x.len(), self.dim, "sample of the wrong length");
        for (p, v) in self.partial.iter_mut().zip(x) {
            *p += v;
        }
        self.partial_count += 1;
        if self.partial_count == self.batch_len {
            self.batches.extend_from_slice(&self.partial);
            self.partial.fill(0.0);
            self.partial_count = 0;
            if self.len() == MAX_BATCHES {
                let d = self.dim;
                let merged: Vec<f64> = self
                    .batches
                    .chunks(2 * d)
                    .flat_map(|c| (0..d).map(move |k| c[k] + c[d + k]))
                    .collect();
                self.batches = merged;
                self.batch_len *= 2;
            }
        }
    }

    /// Number of samples in completed batches.
    pub fn samples(&self) -> u64 {
        self.len() as u64 * self.batch_len
    }

    /// Number of completed batches.
    pub fn len(&self) -> usize {
        self.batches.len() / self.dim.max(1)
    }

    /// True when no batch is complete.
    pub fn is_empty(&self) -> bool {
        self.batches.is_empty()
    }

    fn batch(&self, b: usize) -> &[f64] {
        &self.batches[b * self.dim..(b + 1) * self.dim]
    }

    /// Mean of every primitive over the completed batches (empty when there are none).
    pub fn mean(&self) -> Vec<f64> {
        self.mean_range(0, self.len())
    }

    fn mean_range(&self, from: usize, to: usize) -> Vec<f64> {
        let mut total = vec![0.0; self.dim];
        for b in from..to {
            for (t, x) in total.iter_mut().zip(self.batch(b)) {
                *t += x;
            }
        }
        let n = ((to - from) as u64 * self.batch_len) as f64;
        total.iter_mut().for_each(|t| *t /= n);
        total
    }

    /// Estimate of `f(means)` over the completed batches, with its jackknife error.
    pub fn estimate(&self, f: impl Fn(&[f64]) -> f64) -> Estimate {
        self.estimate_many(1, |m, out| out[0] = f(m))[0]
    }

    /// Estimates of the `k` values `f(means)` writes, each with its jackknife error; for curves,
    /// where one pass over the batches serves every point.
    ///
    /// The error is taken at the blocking level where it stops growing (Flyvbjerg & Petersen,
    /// J. Chem. Phys. 91, 461, 1989): starting from the finest batches, pairs are merged while
    /// the coarser level's error exceeds the finer one's by more than its own statistical
    /// uncertainty `1/√(2(B−1))`, down to [`MIN_BATCHES`] batches. Batches not long against the
    /// correlation time still underestimate it, by a variance factor of about `1 − τ/L` for
    /// batches of `L` samples and an exponential correlation of `τ`, while neighbouring
    /// batches are correlated by about `τ/(2L)`: the error of the chosen level is multiplied
    /// by `√(1 + 2ρ₁)`, with `ρ₁ ≥ 0` the lag-1 autocorrelation of its jackknife values, which
    /// leaves `1 − (τ/L)²`. Over AR(1) series of the paper-size window (17 000 samples, 66
    /// batches) the root-mean-square error over the true one was 0.93 (τ = 100 samples) and
    /// 0.85 (τ = 200) without this factor, 1.03 and 0.96 with it, and 0.99 and 1.02 for nearly
    /// uncorrelated series (τ = 0.5); over 2500 samples, 0.77 and 0.67 without it, 0.92 and
    /// 0.87 with it (300 series each; the paper-size window at τ = 0.5 and 200 is tested below).
    /// Taking `ρ₁ ≥ 0` errs on the safe side: for uncorrelated batches it raises the error by
    /// ~4% at 64 batches and ~8% at 8, where `ρ₁` scatters by ~1/√B.
    pub fn estimate_many(&self, k: usize, f: impl Fn(&[f64], &mut [f64])) -> Vec<Estimate> {
        self.blocked(k, f, true)
    }

    /// [`Blocks::estimate_many`], with the lag-1 factor or without it.
    fn blocked(&self, k: usize, f: impl Fn(&[f64], &mut [f64]), lag1: bool) -> Vec<Estimate> {
        let mut levels = vec![self.estimate_range(0, self.len(), k, &f)];
        let mut coarse = self.coarsen();
        while coarse.len() >= MIN_BATCHES {
            levels.push(coarse.estimate_range(0, coarse.len(), k, &f));
            coarse = coarse.coarsen();
        }
        (0..k)
            .map(|q| {
                let mut i = 0;
                while i + 1 < levels.len() {
                    let (fine, next) = (levels[i][q].0, levels[i + 1][q].0);
                    let tol = 1.0 + 1.0 / (2.0 * (next.blocks as f64 - 1.0)).sqrt();
                    if next.stderr > fine.stderr * tol {
                        i += 1;
                    } else {
                        break;
                    }
                }
                let (chosen, rho1) = levels[i][q];
                let factor = if lag1 { (1.0 + 2.0 * rho1).sqrt() } else { 1.0 };
                Estimate {
                    mean: levels[0][q].0.mean,
                    stderr: chosen.stderr * factor,
                    blocks: chosen.blocks,
                }
            })
            .collect()
    }

    /// The completed batches `from..to` alone.
    fn part(&self, from: usize, to: usize) -> Blocks {
        let d = self.dim;
        Blocks {
            dim: d,
            batches: self.batches[from * d..to * d].to_vec(),
            partial: vec![0.0; d],
            partial_count: 0,
            batch_len: self.batch_len,
        }
    }

    /// The same samples in batches twice as long (an odd last batch is dropped).
    fn coarsen(&self) -> Blocks {
        let d = self.dim;
        let pairs = self.len() / 2;
        let batches = (0..pairs)
            .flat_map(|p| {
                let (a, b) = (self.batch(2 * p), self.batch(2 * p + 1));
                (0..d).map(move |k| a[k] + b[k])
            })
            .collect();
        Blocks {
            dim: d,
            batches,
            partial: vec![0.0; d],
            partial_count: 0,
            batch_len: 2 * self.batch_len,
        }
    }

    fn estimate_range(
        &self,
        from: usize,
        to: usize,
        k: usize,
        f: &impl Fn(&[f64], &mut [f64]),
    ) -> Vec<(Estimate, f64)> {
        let b = to - from;
        let nan = Estimate {
            mean: f64::NAN,
            stderr: f64::NAN,
            blocks: b,
        };
        if b == 0 {
            return vec![(nan, 0.0); k];
        }
        let d = self.dim;
        let bl = self.batch_len as f64;
        let mut total = vec![0.0; d];
        for i in from..to {
            for (t, x) in total.iter_mut().zip(self.batch(i)) {
                *t += x;
            }
        }
        let n = b as f64 * bl;
        let mean: Vec<f64> = total.iter().map(|t| t / n).collect();
        let mut value = vec![0.0; k];
        f(&mean, &mut value);
        if b < 2 {
            return value
                .iter()
                .map(|&v| (Estimate { mean: v, ..nan }, 0.0))
                .collect();
        }
        let mut loo = vec![0.0; k * b];
        let mut m = vec![0.0; d];
        for (j, i) in (from..to).enumerate() {
            for ((mk, t), x) in m.iter_mut().zip(&total).zip(self.batch(i)) {
                *mk = (t - x) / (n - bl);
            }
            f(&m, &mut loo[j * k..(j + 1) * k]);
        }
        (0..k)
            .map(|q| {
                let xs = (0..b).map(|j| loo[j * k + q]);
                let avg = xs.clone().sum::<f64>() / b as f64;
                let ss = xs.map(|x| (x - avg).powi(2)).sum::<f64>();
                let var = (b as f64 - 1.0) / b as f64 * ss;
                // Lag-1 autocorrelation of the jackknife values (those of neighbouring
                // batches, each a mean without one batch, correlate as the batches do).
                let lag: f64 = (1..b)
                    .map(|j| (loo[(j - 1) * k + q] - avg) * (loo[j * k + q] - avg))
                    .sum();
                let rho1 = if ss > 0.0 { (lag / ss).max(0.0) } else { 0.0 };
                (
                    Estimate {
                        mean: value[q],
                        stderr: var.sqrt(),
                        blocks: b,
                    },
                    rho1,
                )
            })
            .collect()
    }

    /// Drift statistic of `f`: the difference of the estimates over the second and first
    /// halves of the batches over its standard error, each half's error from its own blocking
    /// plateau ([`Blocks::estimate_many`], without its lag-1 factor), as a whole run's is:
    /// errors from the finest batches alone would inflate the z of a quantity that decorrelates
    /// over several of them (θ at small μ in a short run), and flag a steady run. `None` with
    /// fewer than 8 batches.
    pub fn drift(&self, f: impl Fn(&[f64]) -> f64 + Copy) -> Option<f64> {
        let b = self.len();
        if b < 8 {
            return None;
        }
        let h = b / 2;
        // Without the lag-1 factor: a drift correlates neighbouring batches too, and the
        // factor would take it for noise (a ramp's z fell from 10 to 4).
        let half = |from, to| self.part(from, to).blocked(1, |m, o| o[0] = f(m), false)[0];
        let (first, second) = (half(0, h), half(b - h, b));
        // A quantity conserved to rounding (T of an elastic gas) has errors of order 1e-15:
        // differences below 1e-9 of the value are not drift.
        let floor = 1e-9 * first.mean.abs().max(second.mean.abs());
        let se = (first.stderr.powi(2) + second.stderr.powi(2) + floor * floor).sqrt();
        Some((second.mean - first.mean) / se)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// A target is met with confidence only by an error from a confirmed plateau, with room
    /// for the error's own scatter.
    #[test]
    fn targets_need_a_confirmed_plateau_and_room_for_the_errors_scatter() {
        let at = |blocks| Estimate {
            mean: 1.0,
            stderr: 1.0,
            blocks,
        };
        assert!(!at(15).plateau_confirmed() && at(16).plateau_confirmed());
        assert!(!at(8).surely_below(1e9), "the coarsest level never");
        // 1 + 2/√30 = 1.365 at 16 batches, 1 + 2/√126 = 1.178 at 64.
        assert!(at(16).surely_below(1.37) && !at(16).surely_below(1.36));
        assert!(at(64).surely_below(1.18) && !at(64).surely_below(1.17));
        let nan = Estimate {
            stderr: f64::NAN,
            ..at(64)
        };
        assert!(!nan.surely_below(1e9));
    }

    #[test]
    fn batch_count_stays_between_half_and_full() {
        let mut b = Blocks::new(1);
        for i in 0..10_000 {
            b.push(&[i as f64]);
            if b.samples() >= MAX_BATCHES as u64 {
                assert!(b.len() >= MAX_BATCHES / 2 && b.len() < MAX_BATCHES);
            }
        }
        // A ramp is correlated at every scale: the error comes from the coarsest level.
        let est = b.estimate(|m| m[0]);
        assert!(
            est.blocks >= MIN_BATCHES && est.blocks < MIN_BATCHES * 2,
            "{}",
            est.blocks
        );
        // White noise has its plateau at the finest level (up to the noise of the errors).
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
        let mut w = Blocks::new(1);
        for _ in 0..100_000 {
            let x: f64 = StandardNormal.sample(&mut rng);
            w.push(&[x]);
        }
        let est = w.estimate(|m| m[0]);
        assert!(est.blocks >= w.len() / 4, "{} of {}", est.blocks, w.len());
        let exact = (1.0 / w.samples() as f64).sqrt();
        assert!((est.stderr / exact - 1.0).abs() < 0.3);
    }

    /// An AR(1) series x_t = a x_{t−1} + ε has the known variance of its mean
    /// σ²/(1−a)² / n for n ≫ 1/(1−a); the batch error must find it.
    #[test]
    fn error_of_a_correlated_series_matches_theory() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let a: f64 = 0.9;
        let n = 400_000;
        let mut b = Blocks::new(1);
        let mut x = 0.0;
        for _ in 0..n {
            let e: f64 = StandardNormal.sample(&mut rng);
            x = a * x + e;
            b.push(&[x]);
        }
        let est = b.estimate(|m| m[0]);
        let theory = (1.0 / (1.0 - a).powi(2) / b.samples() as f64).sqrt();
        // The error of an error from ~32–64 batches is ~15%.
        assert!(
            (est.stderr / theory - 1.0).abs() < 0.35,
            "{} vs {}",
            est.stderr,
            theory
        );
        assert!(est.mean.abs() < 4.0 * theory);
    }

    /// Over stationary AR(1) series of the paper-size window (17 000 samples: 66 batches of
    /// 256), the root-mean-square reported error of the mean against the exact one,
    /// `Var = (1/n)[1 + 2 Σ_k (1 − k/n) ρ^k]` (unit variance, `ρ = e^{−1/τ}`): honest for a
    /// correlation of τ = 200 samples, near a batch length, as for nearly uncorrelated samples.
    /// Without the lag-1 factor of [`Blocks::estimate_many`] the slow case read 0.88.
    #[test]
    fn errors_of_slowly_correlated_series_are_honest() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(21);
        let n = 17_000;
        for (tau, range) in [(0.5_f64, 0.92..1.1), (200.0, 0.9..1.15)] {
            let rho: f64 = (-1.0 / tau).exp();
            let exact = ((1.0
                + 2.0
                    * (1..n)
                        .map(|k| (1.0 - k as f64 / n as f64) * rho.powi(k))
                        .sum::<f64>())
                / n as f64)
                .sqrt();
            let reps = 300;
            let mut sum2 = 0.0;
            for _ in 0..reps {
                let mut b = Blocks::new(1);
                let mut x: f64 = StandardNormal.sample(&mut rng);
                let s = (1.0 - rho * rho).sqrt();
                for _ in 0..n {
                    let e: f64 = StandardNormal.sample(&mut rng);
                    x = rho * x + s * e;
                    b.push(&[x]);
                }
                sum2 += b.estimate(|m| m[0]).stderr.powi(2);
            }
            let ratio = (sum2 / reps as f64).sqrt() / exact;
            assert!(
                range.contains(&ratio),
                "τ = {tau}: rms error / exact = {ratio}"
            );
        }
    }

    /// The half-run statistic of a stationary series whose correlation time is three of its
    /// finest batches (as θ's is in short runs at small μ): under the null hypothesis z tends
    /// to a standard normal, and with errors from the blocking plateau its spread stays near
    /// it (root mean square 1.52 over these 200 series, 2 beyond |z| = 4: the plateau still
    /// stops a little early at this length); with the finest batches' errors it read 2.09
    /// and 14. AR(1) with correlation time 1/(1 − a) = 100 samples, 4096 samples each
    /// (32-sample batches, 64 to a half).
    #[test]
    fn drift_of_a_slowly_correlated_stationary_series_is_of_order_one() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let a: f64 = 0.99;
        let zs: Vec<f64> = (0..200)
            .map(|_| {
                let mut b = Blocks::new(1);
                // Started in the stationary distribution (variance 1/(1 − a²)).
                let x0: f64 = StandardNormal.sample(&mut rng);
                let mut x = x0 / (1.0 - a * a).sqrt();
                for _ in 0..4096 {
                    let e: f64 = StandardNormal.sample(&mut rng);
                    x = a * x + e;
                    b.push(&[x]);
                }
                b.drift(|m| m[0]).unwrap()
            })
            .collect();
        let rms = (zs.iter().map(|z| z * z).sum::<f64>() / zs.len() as f64).sqrt();
        let beyond = zs.iter().filter(|z| z.abs() > 4.0).count();
        assert!((0.7..1.8).contains(&rms), "root mean square z {rms}");
        assert!(beyond <= 6, "{beyond} of 200 beyond |z| = 4");
    }

    #[test]
    fn jackknife_of_a_ratio_is_finite_and_drift_is_detected() {
        let mut b = Blocks::new(2);
        for i in 0..4096 {
            let t = i as f64;
            b.push(&[1.0 + 0.001 * t, 2.0]);
        }
        let r = b.estimate(|m| m[0] / m[1]);
        assert!(r.stderr.is_finite() && r.stderr > 0.0);
        // 32 batches of a linear ramp: the halves differ by ~10 of their errors.
        let z = b.drift(|m| m[0]).unwrap();
        assert!(z > 5.0, "z = {z}");
    }
}
