//! Shared fixtures of the engine's integration tests.
#![allow(dead_code)] // Each test file uses a part of the fixtures.

use granular_engine::{Engine, Estimate, Report, Scene};

/// A scene with short runs, for tests.
pub fn scene(n: usize, phi: f64, e: f64, beta0: f64, mu: f64, shear: f64) -> Scene {
    let mut s = Scene::new(n, phi, e, beta0, mu);
    s.shear = shear;
    s.collisions = 1000.0;
    s.discard = 200.0;
    s.seed = 12345;
    s
}

/// Runs a scene to its end and reports.
pub fn run(s: &Scene) -> (Engine, Report) {
    let mut e = Engine::new(s).expect("valid scene");
    e.run().expect("run completes");
    let r = e.report();
    (e, r)
}

/// The estimate of a named statistic.
pub fn stat(r: &Report, name: &str) -> Estimate {
    r.stats
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no statistic {name}"))
        .1
}

/// Smallest centre distance over all pairs, with the Lees–Edwards nearest image.
pub fn min_pair_distance(e: &Engine) -> f64 {
    let pos = e.positions();
    let vel = e.velocities();
    let bnd = e.boundary();
    let t = e.clock();
    let mut best = f64::INFINITY;
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let mut dr = [
                pos[j][0] - pos[i][0],
                pos[j][1] - pos[i][1],
                pos[j][2] - pos[i][2],
            ];
            let mut dv = [vel[j][0] - vel[i][0], 0.0, 0.0];
            bnd.nearest_image(&mut dr, &mut dv, t);
            best = best.min((dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt());
        }
    }
    best
}

/// Smallest centre distance over all pairs, from the positions alone and the Lees–Edwards
/// offset worked out here, not by the engine: the image of the box above (y + L) sits at
/// x + δ with δ = γ L t mod L (its layer moves at +γL relative to the box, the profile being
/// u_x = γ(y − L/2)). Every pair is tried against the 3 × 3 × 3 images in reach.
pub fn min_pair_distance_own_image(e: &Engine) -> f64 {
    let pos = e.positions();
    let l = e.box_length();
    let delta = (e.scene().shear * l * e.time()).rem_euclid(l);
    let mut best = f64::INFINITY;
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            for sy in [-1.0, 0.0, 1.0] {
                for sx in [-1.0, 0.0, 1.0] {
                    for sz in [-1.0, 0.0, 1.0] {
                        let d = [
                            pos[j][0] + sy * delta + sx * l - pos[i][0],
                            pos[j][1] + sy * l - pos[i][1],
                            pos[j][2] + sz * l - pos[i][2],
                        ];
                        // The x shift of the sheared image may need one more box length.
                        let dx = d[0] - l * (d[0] / l).round();
                        best = best.min((dx * dx + d[1] * d[1] + d[2] * d[2]).sqrt());
                    }
                }
            }
        }
    }
    best
}

/// Two independent runs measure each of `names` alike: within 4 of their combined standard
/// errors. `what` names the runs in the message.
#[track_caller]
pub fn assert_agree(a: &Report, b: &Report, names: &[&str], what: (&str, &str)) {
    for name in names {
        let (x, y) = (stat(a, name), stat(b, name));
        let sigma = x.stderr.hypot(y.stderr);
        assert!(
            (x.mean - y.mean).abs() < 4.0 * sigma,
            "{name}: {} ± {} {}, {} ± {} {}",
            x.mean,
            x.stderr,
            what.0,
            y.mean,
            y.stderr,
            what.1
        );
    }
}

/// `|a − b| ≤ k σ + rel |b|`.
pub fn close(a: f64, b: f64, sigma: f64, k: f64, rel: f64) -> bool {
    (a - b).abs() <= k * sigma + rel * b.abs()
}
