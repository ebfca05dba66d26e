//! `sweep export`: every job with its id, hash, sweeps, scene, state, attempts, last error,
//! progress, wall time, results and the version of the estimators that made them
//! (`results_version`, empty or null when not done or not recorded), for pandas.
//!
//! Results are those of done jobs only (the partial statistics of unfinished jobs are not
//! results). CSV has one row per job: the scene parameters, `observables` and `targets`
//! (space-separated), and per statistic `X` the columns `X`, `X_stderr` and `X_blocks` (the
//! diagnostics `steady`, `drift_z`, `tc_fraction` and the tail fits' ends `tail_xmax.*` only
//! `X`); an empty cell is a missing
//! value. JSON is a list of job objects with the scene as stored and `results` keyed by
//! statistic; with `--curves` each done job also has its `curves` (VDFs, g(r), … as stored)
//! and its `series` (each statistic against run time).

use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::process::ExitCode;

use anyhow::Result;
use granular_engine::Observable;
use granular_store::{JobId, JobState, Scalar};
use serde_json::{json, Map, Value};

use crate::args::{ExportArgs, ExportFormat};
use crate::db;
use crate::error::UsageError;
use crate::outcome::{self, DIAGNOSTICS, RUN_CURVE};
use crate::scene::{param_names, params, parse_stored};
use crate::table::{csv_line, csv_num, json_num};

/// `sweep export`.
pub fn run(args: &ExportArgs) -> Result<ExitCode> {
    if args.curves && !matches!(args.format, ExportFormat::Json) {
        return Err(UsageError(
            "export: --curves needs --format json (a curve has no place in a CSV row)".into(),
        )
        .into());
    }
    let store = db::open_existing(&args.db.db)?;
    let jobs = store
        .jobs(args.sweep.as_deref())
        .map_err(|e| db::sweep_error(&store, e))?;
    let mut sweeps: HashMap<JobId, Vec<String>> = HashMap::new();
    for s in store.sweeps()? {
        for j in store.jobs(Some(&s.name))? {
            sweeps.entry(j.id).or_default().push(s.name.clone());
        }
    }
    let mut results: HashMap<JobId, Vec<Scalar>> = HashMap::new();
    for row in store.scalars(args.sweep.as_deref())? {
        results.entry(row.job).or_default().push(row.scalar);
    }
    let mut reasons: HashMap<JobId, String> = HashMap::new();
    // The run record of each done job (steadiness, whether a target stopped it, the event
    // counters, the conservation drifts), for the JSON.
    let mut runs: HashMap<JobId, Value> = HashMap::new();
    for j in jobs.iter().filter(|j| j.state == JobState::Done) {
        let run = store
            .curves(j.id)?
            .into_iter()
            .find(|c| c.name == RUN_CURVE);
        if let Some(run) = run {
            if let Some(reason) = outcome::steady_reason(&run.payload) {
                reasons.insert(j.id, reason);
            }
            if let Ok(record) = serde_json::from_str::<Value>(&run.payload) {
                runs.insert(j.id, record);
            }
        }
    }

    let mut out = String::new();
    match args.format {
        ExportFormat::Csv => {
            let names = stat_names(results.values().flatten().map(|s| s.name.as_str()));
            let mut header: Vec<String> = ["id", "hash", "sweeps"].map(String::from).to_vec();
            let names_p = param_names();
            header.extend(names_p.iter().cloned());
            for h in [
                "observables",
                "targets",
                "state",
                "attempts",
                "last_error",
                "progress",
                "wall_s",
                "results_version",
            ] {
                header.push(h.to_string());
            }
            header.push("steady_reason".to_string());
            for name in &names {
                header.push(name.clone());
                if outcome::has_stderr(name) {
                    header.push(format!("{name}_stderr"));
                    header.push(format!("{name}_blocks"));
                }
            }
            out.push_str(&csv_line(&header));
            out.push('\n');
            for j in &jobs {
                let scene = parse_stored(&j.scene).ok();
                let mut row = vec![
                    j.id.to_string(),
                    j.hash.clone(),
                    sweeps.get(&j.id).map_or(String::new(), |s| s.join(";")),
                ];
                let p = scene.as_ref().map(params).unwrap_or_default();
                for name in &names_p {
                    row.push(p.get(name).map_or(String::new(), |v| v.csv()));
                }
                let observables: Vec<String> = scene.as_ref().map_or(Vec::new(), |s| {
                    s.observables.iter().map(|o| o.name()).collect()
                });
                row.push(observables.join(" "));
                let targets: Vec<String> = scene.as_ref().map_or(Vec::new(), |s| {
                    s.targets.iter().map(|(k, v)| format!("{k}={v}")).collect()
                });
                row.push(targets.join(" "));
                row.push(j.state.to_string());
                row.push(j.attempts.to_string());
                row.push(j.last_error.clone().unwrap_or_default());
                row.push(csv_num(j.progress));
                row.push(csv_num(j.wall_s));
                row.push(j.results_version.map_or(String::new(), |v| v.to_string()));
                row.push(reasons.get(&j.id).cloned().unwrap_or_default());
                let mine = results.get(&j.id);
                for name in &names {
                    let s = mine.and_then(|r| r.iter().find(|s| &s.name == name));
                    row.push(s.map_or(String::new(), |s| csv_num(s.mean)));
                    if outcome::has_stderr(name) {
                        row.push(s.map_or(String::new(), |s| csv_num(s.stderr)));
                        row.push(s.map_or(String::new(), |s| s.blocks.to_string()));
                    }
                }
                out.push_str(&csv_line(&row));
                out.push('\n');
            }
        }
        ExportFormat::Json => {
            let list: Vec<Value> = jobs
                .iter()
                .map(|j| {
                    let scene = serde_json::from_str::<Value>(&j.scene).unwrap_or(Value::Null);
                    let res: Map<String, Value> = results
                        .get(&j.id)
                        .into_iter()
                        .flatten()
                        .map(|s| {
                            let v = json!({
                                "mean": json_num(s.mean),
                                "stderr": json_num(s.stderr),
                                "blocks": s.blocks,
                                "collisions_per_particle": s.collisions_per_particle,
                                "wall_s": s.wall_s,
                            });
                            (s.name.clone(), v)
                        })
                        .collect();
                    let mut job = json!({
                        "id": j.id,
                        "hash": j.hash,
                        "sweeps": sweeps.get(&j.id).cloned().unwrap_or_default(),
                        "scene": scene,
                        "state": j.state,
                        "attempts": j.attempts,
                        "last_error": j.last_error,
                        "progress": j.progress,
                        "wall_s": j.wall_s,
                        "results_version": j.results_version,
                        "steady_reason": reasons.get(&j.id),
                        "run": runs.get(&j.id),
                        "results": res,
                    });
                    if args.curves && j.state == JobState::Done {
                        job["curves"] = curves_of(&store, j.id)?;
                        job["series"] = series_of(&store, j.id)?;
                    }
                    Ok(job)
                })
                .collect::<Result<_>>()?;
            out = serde_json::to_string_pretty(&list)?;
            out.push('\n');
        }
    }
    std::io::stdout().write_all(out.as_bytes())?;
    if let Some(note) = outcome::version_note(&jobs) {
        eprintln!("note: {note}");
    }
    Ok(ExitCode::SUCCESS)
}

/// A done job's curves as stored (`x`, the columns `y` and their errors `err`), by name.
fn curves_of(store: &granular_store::Store, job: JobId) -> Result<Value> {
    let mut out = Map::new();
    for c in store.curves(job)? {
        if c.name != RUN_CURVE {
            let curve = outcome::StoredCurve::decode(store, job, &c)?;
            out.insert(c.name, serde_json::to_value(curve)?);
        }
    }
    Ok(Value::Object(out))
}

/// A done job's statistics against run time, by name: lists of `collisions_per_particle`,
/// `wall_s`, `mean`, `stderr` (null for NaN).
fn series_of(store: &granular_store::Store, job: JobId) -> Result<Value> {
    let mut out: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for p in store.series(job)? {
        out.entry(p.name).or_default().push(json!({
            "collisions_per_particle": p.collisions_per_particle,
            "wall_s": p.wall_s,
            "mean": json_num(p.mean),
            "stderr": json_num(p.stderr),
        }));
    }
    Ok(serde_json::to_value(out)?)
}

/// Statistic names in a stable order: observables, diagnostics, then any other.
fn stat_names<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let order: Vec<String> = Observable::names()
        .into_iter()
        .chain(DIAGNOSTICS.iter().map(|d| d.to_string()))
        .collect();
    let rank = |n: &str| order.iter().position(|k| k == n).unwrap_or(usize::MAX);
    let set: BTreeMap<(usize, String), ()> =
        names.map(|n| ((rank(n), n.to_string()), ())).collect();
    set.into_keys().map(|(_, n)| n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_come_in_a_stable_order() {
        let names = stat_names(["zeta", "steady", "lambda", "T", "lambda"].into_iter());
        assert_eq!(names, ["T", "lambda", "steady", "zeta"]);
    }
}
