//! Batch means with a jackknife: standard errors that account for time correlation.
//!
//! Samples (vectors of `K` primitive averages taken at equal time intervals) are summed into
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
//! combined error: a steady state has |z| of order 1.

use serde::{Deserialize, Serialize};

/// Most batches kept; when full they are merged pairwise.
pub const MAX_BATCHES: usize = 64;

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

/// Batched sums of `K` primitive quantities.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Blocks<const K: usize> {
    /// Completed batches: the sums of each primitive.
    #[serde(with = "serde_big_array")]
    batches: Vec<[f64; K]>,
    /// The batch being filled.
    #[serde(with = "serde_array")]
    partial: [f64; K],
    partial_count: u64,
    /// Samples per completed batch.
    batch_len: u64,
}

impl<const K: usize> Default for Blocks<K> {
    fn default() -> Self {
        Blocks {
            batches: Vec::new(),
            partial: [0.0; K],
            partial_count: 0,
            batch_len: 1,
        }
    }
}

impl<const K: usize> Blocks<K> {
    /// Adds one sample.
    pub fn push(&mut self, x: &[f64; K]) {
        for (p, v) in self.partial.iter_mut().zip(x) {
            *p += v;
        }
        self.partial_count += 1;
        if self.partial_count == self.batch_len {
            self.batches.push(self.partial);
            self.partial = [0.0; K];
            self.partial_count = 0;
            if self.batches.len() == MAX_BATCHES {
                let merged: Vec<[f64; K]> = self
                    .batches
                    .chunks(2)
                    .map(|c| std::array::from_fn(|k| c[0][k] + c[1][k]))
                    .collect();
                self.batches = merged;
                self.batch_len *= 2;
            }
        }
    }

    /// Number of samples in completed batches.
    pub fn samples(&self) -> u64 {
        self.batches.len() as u64 * self.batch_len
    }

    /// Number of completed batches.
    pub fn len(&self) -> usize {
        self.batches.len()
    }

    /// True when no batch is complete.
    pub fn is_empty(&self) -> bool {
        self.batches.is_empty()
    }

    /// Estimate of `f(means)` over the completed batches, with its jackknife error.
    pub fn estimate(&self, f: impl Fn(&[f64; K]) -> f64) -> Estimate {
        self.estimate_range(0, self.batches.len(), f)
    }

    fn estimate_range(&self, from: usize, to: usize, f: impl Fn(&[f64; K]) -> f64) -> Estimate {
        let b = to - from;
        if b == 0 {
            return Estimate {
                mean: f64::NAN,
                stderr: f64::NAN,
                blocks: 0,
            };
        }
        let bl = self.batch_len as f64;
        let mut total = [0.0; K];
        for batch in &self.batches[from..to] {
            for k in 0..K {
                total[k] += batch[k];
            }
        }
        let n = b as f64 * bl;
        let mean: [f64; K] = std::array::from_fn(|k| total[k] / n);
        let value = f(&mean);
        if b < 2 {
            return Estimate {
                mean: value,
                stderr: f64::NAN,
                blocks: b,
            };
        }
        let loo: Vec<f64> = self.batches[from..to]
            .iter()
            .map(|batch| {
                let m: [f64; K] = std::array::from_fn(|k| (total[k] - batch[k]) / (n - bl));
                f(&m)
            })
            .collect();
        let avg = loo.iter().sum::<f64>() / b as f64;
        let var = (b as f64 - 1.0) / b as f64 * loo.iter().map(|x| (x - avg).powi(2)).sum::<f64>();
        Estimate {
            mean: value,
            stderr: var.sqrt(),
            blocks: b,
        }
    }

    /// Drift statistic of `f`: the difference of the estimates over the second and first
    /// halves of the batches over its standard error. `None` with fewer than 8 batches.
    pub fn drift(&self, f: impl Fn(&[f64; K]) -> f64 + Copy) -> Option<f64> {
        let b = self.batches.len();
        if b < 8 {
            return None;
        }
        let h = b / 2;
        let first = self.estimate_range(0, h, f);
        let second = self.estimate_range(b - h, b, f);
        // A quantity conserved to rounding (T of an elastic gas) has errors of order 1e-15:
        // differences below 1e-9 of the value are not drift.
        let floor = 1e-9 * first.mean.abs().max(second.mean.abs());
        let se = (first.stderr.powi(2) + second.stderr.powi(2) + floor * floor).sqrt();
        Some((second.mean - first.mean) / se)
    }
}

/// Serde of `Vec<[f64; K]>` for any `K` (serde derives arrays only up to 32).
mod serde_big_array {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[allow(clippy::ptr_arg)] // serde's `with` passes the field itself, a `&Vec`.
    pub fn serialize<S: Serializer, const K: usize>(
        v: &Vec<[f64; K]>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        let flat: Vec<f64> = v.iter().flatten().copied().collect();
        flat.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const K: usize>(
        d: D,
    ) -> Result<Vec<[f64; K]>, D::Error> {
        let flat = Vec::<f64>::deserialize(d)?;
        if flat.len() % K != 0 {
            return Err(D::Error::custom("batch sums of the wrong length"));
        }
        Ok(flat
            .chunks(K)
            .map(|c| std::array::from_fn(|k| c[k]))
            .collect())
    }
}

/// Serde of `[f64; K]` for any `K`.
mod serde_array {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, const K: usize>(v: &[f64; K], s: S) -> Result<S::Ok, S::Error> {
        v.as_slice().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const K: usize>(
        d: D,
    ) -> Result<[f64; K], D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        if v.len() != K {
            return Err(D::Error::custom("array of the wrong length"));
        }
        Ok(std::array::from_fn(|k| v[k]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn batch_count_stays_between_half_and_full() {
        let mut b = Blocks::<1>::default();
        for i in 0..10_000 {
            b.push(&[i as f64]);
            if b.samples() >= MAX_BATCHES as u64 {
                assert!(b.len() >= MAX_BATCHES / 2 && b.len() < MAX_BATCHES);
            }
        }
        assert_eq!(b.estimate(|m| m[0]).blocks, b.len());
    }

    /// An AR(1) series x_t = a x_{t−1} + ε has the known variance of its mean
    /// σ²/(1−a)² / n for n ≫ 1/(1−a); the batch error must find it.
    #[test]
    fn error_of_a_correlated_series_matches_theory() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let a: f64 = 0.9;
        let n = 400_000;
        let mut b = Blocks::<1>::default();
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

    #[test]
    fn jackknife_of_a_ratio_is_finite_and_drift_is_detected() {
        let mut b = Blocks::<2>::default();
        for i in 0..4096 {
            let t = i as f64;
            b.push(&[1.0 + 0.001 * t, 2.0]);
        }
        let r = b.estimate(|m| m[0] / m[1]);
        assert!(r.stderr.is_finite() && r.stderr > 0.0);
        // 32 batches of a linear ramp: the halves differ by ~10 of their errors.
        assert!(b.drift(|m| m[0]).unwrap() > 5.0);
    }
}
