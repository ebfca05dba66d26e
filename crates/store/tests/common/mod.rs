//! Fixtures shared by the integration tests.

#![allow(dead_code, reason = "each test binary uses a different subset")]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use granular_store::{Claim, JobId, Scalar, SeriesPoint, Store, SweepId};

/// A fresh directory under the system temp dir, removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(name: &str) -> TempDir {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("granular-store-{name}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    pub fn db(&self) -> PathBuf {
        self.0.join("sweep.db")
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The hash and scene of test job `i`.
pub fn job(i: usize) -> (String, String) {
    (
        format!("hash-{i:05}"),
        format!(r#"{{"e":0.5,"mu":"inf","n":8000,"seed":{i}}}"#),
    )
}

/// A store in memory with one sweep `"s"` of `n` jobs.
pub fn planned(n: usize) -> (Store, SweepId, Vec<JobId>) {
    let mut store = Store::open_in_memory().unwrap();
    let outcome = store
        .plan_sweep("s", r#"{"grid":{}}"#, (0..n).map(job))
        .unwrap();
    let ids = store.jobs(None).unwrap().iter().map(|j| j.id).collect();
    (store, outcome.sweep, ids)
}

/// Claims with no staleness and plenty of attempts.
pub fn claim(store: &mut Store, worker: &str) -> Option<Claim> {
    store.claim_job(worker, 1000.0, 60.0, 3).unwrap()
}

pub fn scalar(name: &str, mean: f64, stderr: f64, cpp: f64) -> Scalar {
    Scalar {
        name: name.to_string(),
        mean,
        stderr,
        blocks: 20,
        collisions_per_particle: cpp,
        wall_s: cpp / 100.0,
    }
}

pub fn point(name: &str, idx: u32, mean: f64) -> SeriesPoint {
    SeriesPoint {
        name: name.to_string(),
        idx,
        collisions_per_particle: 100.0 * f64::from(idx + 1),
        wall_s: f64::from(idx + 1),
        mean,
        stderr: 0.1 / f64::from(idx + 1),
    }
}

/// Deterministic bytes covering every byte value, `len` long.
pub fn blob(len: usize, seed: u64) -> Vec<u8> {
    let mut x = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    (0..len)
        .map(|i| {
            if i % 7 == 0 {
                (i % 256) as u8
            } else {
                x = x
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (x >> 56) as u8
            }
        })
        .collect()
}
