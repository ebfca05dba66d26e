//! What a checkpoint of `sweep run` costs against N: the engine's snapshot encoded as the
//! worker encodes it (postcard), then saved as the store saves it (one SQLite transaction in a
//! file), three times for each N.
//!
//! ```sh
//! cargo run --release -p granular-sweep --example checkpoint_cost -- 1000 250000 1000000
//! ```
//!
//! The snapshot is that of the initial state of the reference scene; later ones have the same
//! size (the same arrays per sphere, the same statistics). Snapshots exist only at the
//! synchronisation points, every 100 collisions per particle (`SYNC_CPP`), so the cost of a
//! checkpoint is to be set against the time of `50 N` collisions (docs/performance.md).

use std::time::Instant;

use anyhow::{bail, Context, Result};
use granular_engine::{Engine, Scene, FORMAT_VERSION};
use granular_store::{NewCheckpoint, Store};

fn main() -> Result<()> {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().with_context(|| format!("invalid N '{a}'")))
        .collect::<Result<_>>()?;
    let sizes = if sizes.is_empty() {
        vec![1000, 250_000]
    } else {
        sizes
    };
    let dir = std::env::temp_dir().join(format!("checkpoint-cost-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    println!("N, blob bytes, bytes per sphere, encode s, store s");
    for n in sizes {
        let mut scene = Scene::new(n, 0.01, 0.9, 0.0, 0.1);
        scene.shear = 1.0;
        let engine = Engine::new(&scene).map_err(|e| anyhow::anyhow!("N = {n}: {e}"))?;
        let path = dir.join(format!("n{n}.db"));
        let mut store = Store::open(&path)?;
        let sweep = store.add_sweep("checkpoint-cost", "{}")?;
        store.add_job(sweep, "job", "{}")?;
        let Some(claim) = store.claim_job("w0", 1.0, 1e9, 1)? else {
            bail!("the job just added could not be claimed");
        };
        for round in 0..3 {
            let start = Instant::now();
            let blob = postcard::to_stdvec(&engine.snapshot())?;
            let encoded = Instant::now();
            let checkpoint = NewCheckpoint {
                blob: &blob,
                format_version: FORMAT_VERSION,
                collisions_per_particle: f64::from(round + 1),
                wall_s: 1.0,
            };
            if !store.save_checkpoint(claim.job, "w0", &checkpoint, &[], &[])? {
                bail!("the checkpoint was refused");
            }
            let saved = Instant::now();
            println!(
                "{n}, {}, {:.0}, {:.3}, {:.3}",
                blob.len(),
                blob.len() as f64 / n as f64,
                (encoded - start).as_secs_f64(),
                (saved - encoded).as_secs_f64()
            );
        }
        drop(store);
        std::fs::remove_file(&path)?;
    }
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
