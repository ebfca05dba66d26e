//! Cells that move with the mean flow against cells fixed in the box: two neighbour schemes
//! with different windows, crossings and epochs must find the same collisions. Rounding makes
//! the trajectories part only slowly (chaos amplifies 1e-16 by ~10 per collision per sphere),
//! so after a few collisions per sphere the two states agree to far better than any missed or
//! spurious collision would allow (growth measured: ~1e-14 after 0.1 collisions per sphere,
//! ~1e-8 after 1.5, ~1e-3 after 3 in the dilute gas, smoothly, without jumps).

mod common;

use common::{min_pair_distance, scene};
use granular_engine::{CellFrame, Engine, Status};

/// Largest difference of positions (nearest image) and velocities between two engines.
fn difference(a: &Engine, b: &Engine) -> f64 {
    let l = a.box_length();
    let (pa, pb) = (a.positions(), b.positions());
    let (va, vb) = (a.velocities(), b.velocities());
    let mut worst: f64 = 0.0;
    for i in 0..pa.len() {
        for k in 0..3 {
            let d = (pa[i][k] - pb[i][k]).rem_euclid(l);
            worst = worst.max(d.min(l - d));
            worst = worst.max((va[i][k] - vb[i][k]).abs());
        }
    }
    worst
}

fn compare(n: usize, phi: f64, e: f64, shear: f64, collisions_per_sphere: f64, seed: u64) {
    let mut s = scene(n, phi, e, 0.0, 0.1, shear);
    s.collisions = 100.0;
    s.discard = 10.0;
    s.seed = seed;
    let mut co = Engine::new_with_frame(&s, CellFrame::Comoving).unwrap();
    let mut lab = Engine::new_with_frame(&s, CellFrame::Lab).unwrap();
    assert!(co.boundary().comoving() && !lab.boundary().comoving());
    let limit = (collisions_per_sphere * n as f64 / 2.0) as u64;
    assert_eq!(co.advance_to(limit).unwrap(), Status::Limit);
    assert_eq!(lab.advance_to(limit).unwrap(), Status::Limit);
    assert!(
        co.counters().epochs > 0,
        "no epoch event: the rows never slid by a cell"
    );
    let d = difference(&co, &lab);
    assert!(
        d < 1e-6,
        "n {n} φ {phi} seed {seed}: co-moving and lab-frame cells part by {d} after {limit} \
         collisions"
    );
    assert!(min_pair_distance(&co) > 1.0 - 1e-9);
}

#[test]
fn comoving_cells_find_the_collisions_of_lab_cells_in_a_dilute_gas() {
    // 12 cells per side of ~3 d; a few epochs and ~100 crossings of the sheared face.
    for seed in 0..5 {
        compare(1000, 0.01, 0.9, 1.0, 1.5, seed);
    }
}

#[test]
fn comoving_cells_find_the_collisions_of_lab_cells_in_a_dense_gas() {
    // 15 cells per side of ~1 d: the tightest windows.
    for seed in 0..5 {
        compare(2000, 0.3, 0.7, 100.0, 8.0, seed);
    }
}

/// The grid a small dilute box takes at its synchronisation points changes no physics: a cold,
/// strongly sheared gas (e = 0.5, 16 cells per side) moves to co-moving cells after its first
/// 100 collisions per particle and runs on without an overlap, and its trajectory after the
/// change is that of a run that stays on fixed cells, to the rounding.
#[test]
fn a_box_that_changes_its_grid_finds_the_collisions_of_fixed_cells() {
    let mut s = scene(2000, 0.01, 0.5, 0.0, 0.1, 1.0);
    s.collisions = 1000.0;
    s.discard = 10.0;
    let mut auto = Engine::new(&s).unwrap();
    let mut lab = Engine::new_with_frame(&s, CellFrame::Lab).unwrap();
    // Past the first synchronisation point (100 collisions per particle) by 1.5 per sphere.
    let limit = (101.5 * 2000.0 / 2.0) as u64;
    for e in [&mut auto, &mut lab] {
        while e.advance_to(limit).unwrap() != Status::Limit {}
    }
    assert!(auto.boundary().comoving() && auto.counters().grid_changes == 1);
    assert!(!lab.boundary().comoving());
    let d = difference(&auto, &lab);
    assert!(d < 1e-6, "the grids part by {d}");
    while auto.advance().unwrap() != Status::Finished {
        assert!(min_pair_distance(&auto) > 1.0 - 1e-9);
    }
}
