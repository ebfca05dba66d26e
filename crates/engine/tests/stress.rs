//! Many small sheared boxes (grids down to one cell per side, where every row faces a sheared
//! face, and grids of 9 and 12 cells per side, whose cells move with the mean flow): no sphere
//! ever overlaps another, at every synchronisation point. Set
//! `RUN_SLOW_TESTS=1` for ten times as many seeds and longer runs.

mod common;

use common::{min_pair_distance, scene};
use granular_engine::{CellFrame, Engine, Status};

#[test]
fn small_sheared_boxes_never_overlap() {
    let slow = std::env::var_os("RUN_SLOW_TESTS").is_some();
    let seeds = if slow { 200 } else { 20 };
    let cpp = if slow { 2000.0 } else { 300.0 };
    for seed in 0..seeds {
        // (n, φ): cells per side from 1 to ~7 fixed in the box, dilute and dense, and 9 and 12
        // co-moving.
        for &(n, phi, e) in &[
            (6usize, 0.005, 0.9),
            (10, 0.01, 0.8),
            (30, 0.05, 0.95),
            (60, 0.3, 0.6),
            (200, 0.1, 0.9),
            (300, 0.2, 0.7),
            (1000, 0.01, 0.9),
        ] {
            let mut s = scene(n, phi, e, 0.2, 0.4, 1.0);
            s.collisions = cpp;
            s.discard = 10.0;
            s.seed = seed;
            // Co-moving cells wherever the grid allows them (9 and 12 cells per side here).
            let mut eng = Engine::new_with_frame(&s, CellFrame::Comoving).unwrap();
            loop {
                let status = eng.advance().unwrap();
                let d = min_pair_distance(&eng);
                assert!(
                    d > 1.0 - 1e-9,
                    "n {n} φ {phi} seed {seed}: pair at {d} ({} cells per side)",
                    eng.cells_per_side()
                );
                if status == Status::Finished {
                    break;
                }
            }
        }
    }
}
