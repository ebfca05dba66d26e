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

/// In a dilute gas two spheres whose collision were missed would pass through each other
/// between synchronisation points, so this checks after every collision, with co-moving
/// cells of about three diameters (the windows of two or three columns, the runs of a
/// crossing in y). `RUN_SLOW_TESTS=1`: 30 times as many collisions.
#[test]
fn dilute_comoving_cells_never_overlap_between_synchronisation_points() {
    let slow = std::env::var_os("RUN_SLOW_TESTS").is_some();
    let collisions = if slow { 200_000 } else { 6_000 };
    for (seed, e) in [(1, 0.9), (2, 0.5)] {
        // 8 cells per side of 3.1 d.
        let mut s = scene(300, 0.01, e, 0.0, 0.1, 1.0);
        s.collisions = 1e6;
        s.discard = 10.0;
        s.seed = seed;
        let mut eng = Engine::new_with_frame(&s, CellFrame::Comoving).unwrap();
        assert!(eng.boundary().comoving());
        for c in 1..=collisions {
            while eng.advance_to(c).unwrap() != Status::Limit {}
            let d = min_pair_distance(&eng);
            assert!(d > 1.0 - 1e-9, "e {e}: pair at {d} after {c} collisions");
        }
        assert!(
            eng.counters().epochs > 10,
            "e {e}: the rows slid too little"
        );
    }
}
