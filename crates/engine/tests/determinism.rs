//! A scene and its seed determine every number: the same run twice is identical, and a run
//! saved half-way and restored into a fresh engine finishes bit for bit like one that never
//! stopped.

mod common;

use common::scene;
use granular_engine::{CellFrame, Engine, Snapshot, Status};

fn scene_under_test() -> granular_engine::Scene {
    let mut s = scene(300, 0.05, 0.8, 0.3, 0.2, 1.0);
    s.collisions = 800.0;
    s.discard = 150.0;
    s
}

#[test]
fn same_scene_same_numbers() {
    let s = scene_under_test();
    let (_, a) = common::run(&s);
    let (_, b) = common::run(&s);
    assert_eq!(a, b);
    let mut other = s.clone();
    other.seed += 1;
    let (_, c) = common::run(&other);
    assert_ne!(a.stats, c.stats);
}

/// `sweep run` stops the engine at a collision count about every second to report progress:
/// such stops, at any count and as often as every few collisions, change nothing.
#[test]
fn stops_at_collision_counts_change_nothing() {
    for frame in [CellFrame::Auto, CellFrame::Comoving] {
        let s = scene_under_test();
        let mut ea = Engine::new_with_frame(&s, frame).unwrap();
        ea.run().unwrap();
        let a = ea.report();

        let mut eb = Engine::new_with_frame(&s, frame).unwrap();
        let (mut stops, mut stretch) = (0u64, 7u64);
        loop {
            let limit = eb.collisions() + stretch;
            match eb.advance_to(limit).unwrap() {
                Status::Finished => break,
                Status::Limit => {
                    assert_eq!(eb.collisions(), limit);
                    stops += 1;
                    // Stretches of varied length, through the synchronisation points.
                    stretch = stretch * 13 % 2003 + 1;
                }
                Status::Paused => {}
            }
        }
        assert!(stops > 50, "{frame:?}: only {stops} stops");
        assert_eq!(a, eb.report(), "{frame:?}: a run with stops differs");
        assert_eq!(ea.positions(), eb.positions());
        assert_eq!(ea.spins(), eb.spins());
    }
}

#[test]
fn restored_snapshot_continues_bit_identically() {
    // Cells fixed in the box (the default for this small box) and cells moving with the flow.
    for frame in [CellFrame::Auto, CellFrame::Comoving] {
        let s = scene_under_test();
        let mut ea = Engine::new_with_frame(&s, frame).unwrap();
        assert_eq!(ea.boundary().comoving(), frame == CellFrame::Comoving);
        ea.run().unwrap();
        let a = ea.report();

        let mut eb = Engine::new_with_frame(&s, frame).unwrap();
        let mut snap = None;
        while eb.advance().unwrap() == Status::Paused {
            if snap.is_none() && eb.collisions_per_particle() >= 400.0 {
                snap = Some(eb.snapshot());
            }
        }
        let snap = snap.expect("a synchronisation point half-way");
        // Through bytes, as a checkpoint would be stored.
        let bytes = postcard::to_stdvec(&snap).unwrap();
        let back: Snapshot = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(back, snap);
        let mut ec = Engine::restore(back, Some(&s)).unwrap();
        assert_eq!(ec.boundary().comoving(), frame == CellFrame::Comoving);
        ec.run().unwrap();
        let c = ec.report();
        assert_eq!(
            a, c,
            "{frame:?}: restored run differs from the uninterrupted one"
        );
        // Name the culprit, were they to differ: the sphere states themselves.
        assert_eq!(ea.positions(), ec.positions());
        assert_eq!(ea.spins(), ec.spins());
    }
}

/// A cold, strongly sheared dilute gas (e = 0.5) in a small box starts on fixed cells and
/// takes co-moving ones at a synchronisation point; a run restored from that point, or from
/// one after it, finishes bit for bit like the uninterrupted one.
#[test]
fn a_run_that_changes_its_grid_resumes_bit_identically() {
    let mut s = scene(2000, 0.01, 0.5, 0.0, 0.1, 1.0);
    s.collisions = 500.0;
    s.discard = 100.0;
    let mut ea = Engine::new(&s).unwrap();
    assert!(!ea.boundary().comoving(), "16 cells per side start fixed");
    ea.run().unwrap();
    assert!(ea.boundary().comoving() && ea.counters().grid_changes >= 1);
    let a = ea.report();
    for at in [100.0, 300.0] {
        let mut eb = Engine::new(&s).unwrap();
        let mut snap = None;
        while eb.advance().unwrap() == Status::Paused {
            if snap.is_none() && eb.collisions_per_particle() >= at {
                snap = Some(eb.snapshot());
            }
        }
        let bytes = postcard::to_stdvec(&snap.expect("a synchronisation point")).unwrap();
        let mut ec = Engine::restore(postcard::from_bytes(&bytes).unwrap(), Some(&s)).unwrap();
        ec.run().unwrap();
        assert_eq!(a, ec.report(), "restored at {at} collisions per particle");
        assert_eq!(ea.positions(), ec.positions());
    }
}

#[test]
fn snapshot_of_another_scene_is_refused() {
    let s = scene_under_test();
    let e = Engine::new(&s).unwrap();
    let snap = e.snapshot();
    let mut other = s.clone();
    other.e = 0.5;
    assert!(Engine::restore(snap, Some(&other)).is_err());
}
