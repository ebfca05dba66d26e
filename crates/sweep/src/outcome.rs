//! What a job writes to the store, from the engine's [`Report`]: one scalar per scalar
//! observable, the diagnostic scalars, one series row per scalar observable and per
//! conservation check per synchronisation point, the engine's curves (VDFs, profiles, g(r), …
//! as JSON), and the `run` curve with the rest of the report.
//!
//! The store keeps no result metadata but the estimators' version, so the steady-state flag
//! is the scalar `steady` (1 or 0, no error bar), next to `drift_z` (the engine's half-run
//! drift statistic, NaN when it could not be computed) and `tc_fraction` (share of
//! collisions made elastic by the TC model).

use std::collections::BTreeMap;

use granular_engine::{Engine, Observable, Report, RESULTS_VERSION};
use granular_store::{Curve, JobId, JobRow, JobState, Scalar, SeriesPoint, Store};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::error::UsageError;

/// Name of the curve holding the run information (steady reason, counters, conservation).
pub const RUN_CURVE: &str = "run";

/// Scalars written besides the observables.
pub const DIAGNOSTICS: &[&str] = &["steady", "drift_z", "tc_fraction"];

/// Whether stored statistic `name` has a standard error: not the diagnostics, nor the
/// observables without one (`tail_xmax.*`).
pub fn has_stderr(name: &str) -> bool {
    !DIAGNOSTICS.contains(&name) && Observable::from_name(name).map_or(true, |o| o.has_stderr())
}

/// Every scalar of a report: the observables, then [`DIAGNOSTICS`] (unless the engine
/// measured a statistic of the same name).
pub fn scalars(report: &Report, wall_s: f64) -> Vec<Scalar> {
    let cpp = report.collisions_per_particle;
    let mut out: Vec<Scalar> = report
        .stats
        .iter()
        .map(|(name, est)| Scalar {
            name: name.clone(),
            mean: est.mean,
            stderr: est.stderr,
            blocks: u32::try_from(est.blocks).unwrap_or(u32::MAX),
            collisions_per_particle: cpp,
            wall_s,
        })
        .collect();
    let collisions = report.collisions.max(1) as f64;
    let diagnostics = [
        f64::from(u8::from(report.steady)),
        report.drift_z.unwrap_or(f64::NAN),
        report.counters.tc_collisions as f64 / collisions,
    ];
    for (name, value) in DIAGNOSTICS.iter().zip(diagnostics) {
        if report.stats.iter().any(|(n, _)| n == name) {
            continue;
        }
        out.push(Scalar {
            name: (*name).to_string(),
            mean: value,
            stderr: f64::NAN,
            blocks: 0,
            collisions_per_particle: cpp,
            wall_s,
        });
    }
    out
}

/// The conservation checks written in the series beside the observables, at every
/// synchronisation point (no error bar): their drift against run time.
pub const CONSERVATION: &[&str] = &["energy_drift", "momentum_drift"];

/// The series rows of one point of the run: each scalar observable's running estimate, as
/// in [`Report::stats`] but without computing the rest of the report, then the
/// [`CONSERVATION`] checks.
pub fn series(engine: &Engine, idx: u32, wall_s: f64) -> Vec<SeriesPoint> {
    let cpp = engine.collisions_per_particle();
    let row = |name: String, mean: f64, stderr: f64| SeriesPoint {
        name,
        idx,
        collisions_per_particle: cpp,
        wall_s,
        mean,
        stderr,
    };
    let mut out: Vec<SeriesPoint> = engine
        .scene()
        .observable_set()
        .iter()
        .filter(|o| !o.is_curve())
        .map(|o| {
            let est = engine.estimate(o);
            row(o.name(), est.mean, est.stderr)
        })
        .collect();
    let (energy, momentum) = engine.conservation();
    for (name, value) in CONSERVATION.iter().zip([energy, momentum]) {
        out.push(row(name.to_string(), value, f64::NAN));
    }
    out
}

/// The engine's curves, then the `run` curve.
pub fn curves(report: &Report) -> Vec<Curve> {
    let mut out: Vec<Curve> = report
        .curves
        .iter()
        .filter(|(name, _)| name.as_str() != RUN_CURVE)
        .map(|(name, curve)| Curve {
            name: name.clone(),
            payload: serde_json::to_string(curve).unwrap_or_else(|_| "null".into()),
        })
        .collect();
    out.push(run_curve(report));
    out
}

/// The `run` curve: what the report says beyond the scalars and curves.
pub fn run_curve(report: &Report) -> Curve {
    let payload = json!({
        "steady": report.steady,
        "steady_reason": report.steady_reason,
        "stopped_by_target": report.stopped_by_target,
        "drift_z": report.drift_z,
        "collisions": report.collisions,
        "events": report.events,
        "time": report.time,
        "cells_per_side": report.cells_per_side,
        "counters": report.counters,
        "energy_drift": report.energy_drift,
        "momentum_drift": report.momentum_drift,
    });
    Curve {
        name: RUN_CURVE.to_string(),
        payload: payload.to_string(),
    }
}

/// A curve as the engine stores it (NaN as null).
#[derive(Debug, Deserialize, Serialize)]
pub struct StoredCurve {
    /// Name of the abscissa.
    pub x_name: String,
    /// Abscissae.
    pub x: Vec<Option<f64>>,
    /// Columns by name.
    pub y: BTreeMap<String, Vec<Option<f64>>>,
    /// Standard errors of the columns.
    #[serde(default)]
    pub err: BTreeMap<String, Vec<Option<f64>>>,
}

impl StoredCurve {
    /// Decodes a stored curve of `job`; one that this program would not have written is a
    /// damaged store, named with the file (exit status 2).
    pub fn decode(store: &Store, job: JobId, curve: &Curve) -> Result<StoredCurve, UsageError> {
        serde_json::from_str(&curve.payload).map_err(|e| {
            UsageError(format!(
                "{}: damaged sweep store: curve {} of job {}: {e} (file left untouched)",
                store.path().display(),
                curve.name,
                job.0
            ))
        })
    }
}

/// The `steady_reason` of a `run` curve payload, if the run was not steady.
pub fn steady_reason(payload: &str) -> Option<String> {
    let v: serde_json::Value = serde_json::from_str(payload).ok()?;
    v.get("steady_reason")?.as_str().map(str::to_string)
}

/// A note on the done jobs among `jobs` whose results were not made by this program's
/// estimators ([`RESULTS_VERSION`]): older ones (or of no recorded version), which `sweep run
/// --redo-older` runs again (all of the store's, not only those of `jobs`), and newer ones,
/// made by a later version of the program.
/// `None` when every done job's results are of this version.
pub fn version_note<'a>(jobs: impl IntoIterator<Item = &'a JobRow>) -> Option<String> {
    let done: Vec<Option<u32>> = jobs
        .into_iter()
        .filter(|j| j.state == JobState::Done)
        .map(|j| j.results_version)
        .collect();
    let count = |f: fn(u32) -> bool| done.iter().filter(|v| v.is_some_and(f)).count();
    let unknown = done.iter().filter(|v| v.is_none()).count();
    let older = count(|v| v < RESULTS_VERSION);
    let newer = count(|v| v > RESULTS_VERSION);
    let total = done.len();
    let mut parts = Vec::new();
    if unknown + older > 0 {
        let of = match (older, unknown) {
            (_, 0) => "older estimators".to_string(),
            (0, _) => "estimators of no recorded version (done before stores kept one)".to_string(),
            _ => format!("older estimators ({older}) or of no recorded version ({unknown})"),
        };
        let n = unknown + older;
        parts.push(format!(
            "{n} of the {total} done jobs {} results of {of}, not of this program's (results \
             version {RESULTS_VERSION}); sweep run --redo-older runs every such job of the store \
             again",
            holds(n),
        ));
    }
    if newer > 0 {
        parts.push(format!(
            "{newer} of the {total} done jobs {} results of a newer version of the estimators \
             than this program's ({RESULTS_VERSION})",
            holds(newer)
        ));
    }
    (!parts.is_empty()).then(|| parts.join("; "))
}

/// The verb of "`n` of the … done jobs hold(s)".
fn holds(n: usize) -> &'static str {
    if n == 1 {
        "holds"
    } else {
        "hold"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use granular_engine::Scene;

    #[test]
    fn a_report_becomes_scalars_series_and_a_run_curve() {
        let mut scene = Scene::new(64, 0.05, 0.9, 0.0, 0.5);
        scene.collisions = 300.0;
        scene.discard = 50.0;
        let mut engine = Engine::new(&scene).unwrap();
        engine.run().unwrap();
        let report = engine.report();
        let s = scalars(&report, 1.5);
        assert_eq!(s.len(), report.stats.len() + DIAGNOSTICS.len());
        let steady = s.iter().find(|x| x.name == "steady").unwrap();
        assert_eq!(steady.mean, if report.steady { 1.0 } else { 0.0 });
        assert!(s
            .iter()
            .all(|x| x.wall_s == 1.5 && x.collisions_per_particle == 300.0));
        let rows = series(&engine, 3, 1.5);
        assert_eq!(rows.len(), report.stats.len() + CONSERVATION.len());
        for (row, (name, est)) in rows.iter().zip(&report.stats) {
            assert_eq!((&row.name, row.idx), (name, 3));
            assert_eq!(
                (row.mean.to_bits(), row.stderr.to_bits()),
                (est.mean.to_bits(), est.stderr.to_bits())
            );
        }
        let tail = &rows[report.stats.len()..];
        let drifts = [report.energy_drift, report.momentum_drift];
        for ((row, name), value) in tail.iter().zip(CONSERVATION).zip(drifts) {
            assert_eq!((row.name.as_str(), row.idx), (*name, 3));
            assert_eq!(row.mean.to_bits(), value.to_bits());
            assert!(row.stderr.is_nan());
        }
        let all = curves(&report);
        assert_eq!(all.len(), report.curves.len() + 1);
        let run = all.iter().find(|c| c.name == RUN_CURVE).unwrap();
        assert_eq!(steady_reason(&run.payload), report.steady_reason);
    }

    /// The note counts done jobs only, tells older from unrecorded and newer versions, and is
    /// silent when every done job is of this program's version.
    #[test]
    fn the_version_note_counts_done_jobs_of_other_versions() {
        let row = |state: JobState, version: Option<u32>| JobRow {
            id: granular_store::JobId(1),
            hash: String::new(),
            scene: String::new(),
            state,
            attempts: 1,
            last_error: None,
            worker: None,
            heartbeat: None,
            progress: 0.0,
            wall_s: 0.0,
            created_at: 0.0,
            started_at: None,
            finished_at: None,
            results_version: version,
        };
        let v = RESULTS_VERSION;
        let current = row(JobState::Done, Some(v));
        let pending = row(JobState::Pending, None);
        assert_eq!(version_note([&current, &pending]), None);
        // Versions start at 1, so there is an older one.
        let older = row(JobState::Done, Some(v - 1));
        let newer = row(JobState::Done, Some(v + 1));
        let note = version_note([&current, &older, &newer, &pending]).unwrap();
        assert_eq!(
            note,
            format!(
                "1 of the 3 done jobs holds results of older estimators, not of this program's (results \
                 version {v}); sweep run --redo-older runs every such job of the store again; \
                 1 of the 3 done jobs holds results of a newer version of the estimators than this program's ({v})"
            )
        );
        let unknown = row(JobState::Done, None);
        let note = version_note([&older, &unknown]).unwrap();
        assert!(
            note.starts_with(
                "2 of the 2 done jobs hold results of older estimators (1) or of no recorded \
                 version (1), not of this program's"
            ),
            "{note}"
        );
    }
}
