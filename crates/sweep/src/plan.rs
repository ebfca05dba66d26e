//! `sweep plan GRID.json`: the checked, expanded form of a grid file, and storing it.
//!
//! Expansion: every combination of the `grid` lists (the Cartesian product, fields in
//! alphabetical order, the last varying fastest) on top of `base` and the engine's defaults,
//! times `replicas`. Replica `r` of every point runs with seed `seed + r` (≤ 2^53): the
//! seed depends on the grid seed and the replica only, never on the point, so reordering or
//! extending the lists changes no existing job, and a sweep with more replicas of the same
//! seed reuses the jobs it shares with one with fewer. Jobs are ordered replica-major (all
//! points of replica 0 first), so a first pass over the whole grid finishes early.
//!
//! Checks, each error naming the place in the file: the structure (in [`crate::grid`]), the
//! type of every value, every value against the engine's ranges on a reference scene (base
//! plus the first value of each list), then every point as a whole (e.g. `discard <
//! collisions` across two lists).

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result};
use granular_engine::{params, Scene, SceneError};
use granular_store::JobState;
use serde_json::{Map, Value};

use crate::args::PlanArgs;
use crate::cost::{self, fmt_count, fmt_duration};
use crate::db;
use crate::error::UsageError;
use crate::grid::{self, scene_template, Entry, RawGrid};
use crate::scene::{canonical_json, canonicalise, label, parse_stored, scene_hash};

/// One job of a plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedJob {
    /// The canonical scene.
    pub scene: Scene,
    /// Its canonical JSON.
    pub json: String,
    /// Its identity.
    pub hash: String,
}

/// A grid file, checked and expanded.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The sweep's name.
    pub name: String,
    /// Number of grid points (combinations of the lists).
    pub points: usize,
    /// Replicas per point.
    pub replicas: u64,
    /// The jobs, replica-major.
    pub jobs: Vec<PlannedJob>,
}

/// Most jobs one grid file may plan (points × replicas).
pub const MAX_JOBS: u64 = 1_000_000;

/// Checks and expands a structurally checked grid.
pub fn expand(raw: &RawGrid) -> Result<Plan, String> {
    let template = scene_template();
    let raw = &integral(raw, &template);
    let given = |field: &str| {
        raw.base.iter().any(|e| e.field == field) || raw.axes.iter().any(|a| a[0].field == field)
    };
    for field in grid::required_fields() {
        if field != "seed" && !given(&field) {
            return Err(format!(
                "{field}: missing; give it in \"base\" or as a list in \"grid\""
            ));
        }
    }
    for e in raw.base.iter().chain(raw.axes.iter().flatten()) {
        check_type(&template, e)?;
    }
    let mut reference = template;
    reference.insert("seed".into(), Value::from(raw.seed));
    let firsts: Vec<&Entry> = raw
        .base
        .iter()
        .chain(raw.axes.iter().map(|a| &a[0]))
        .collect();
    for e in &firsts {
        reference.insert(e.field.clone(), e.value.clone());
    }
    let scene = to_scene(&reference)?;
    if let Err(err) = scene.validate_new() {
        let msg = at_entry(&err, &firsts).unwrap_or_else(|| err.to_string());
        return Err(with_lists_named(msg, &err, raw));
    }
    for e in raw.axes.iter().flat_map(|a| &a[1..]) {
        let mut obj = reference.clone();
        obj.insert(e.field.clone(), e.value.clone());
        if let Err(err) = to_scene(&obj)?.validate_new() {
            // A range that names another list (`discard` below `collisions`) may hold with
            // that list's other values: the grid point that breaks it is named below.
            if other_lists_named(&err, raw).is_empty() {
                if let Some(msg) = at_entry(&err, &[e]) {
                    return Err(msg);
                }
            }
        }
    }

    // Counted before anything is expanded: a typo of a few digits must not fill the memory.
    let count = raw
        .axes
        .iter()
        .try_fold(raw.replicas, |c, a| c.checked_mul(a.len() as u64))
        .filter(|&c| c <= MAX_JOBS);
    if count.is_none() {
        let points = raw
            .axes
            .iter()
            .map(|a| a.len().to_string())
            .collect::<Vec<_>>()
            .join(" × ");
        let points = if points.is_empty() {
            "1".into()
        } else {
            points
        };
        return Err(format!(
            "replicas: {} × grid points ({points}) make more than {MAX_JOBS} jobs, the most one plan takes",
            plural(raw.replicas, "replica")
        ));
    }
    // (scene object, the list values that made it)
    let mut points: Vec<(Map<String, Value>, Vec<String>)> = vec![(reference, Vec::new())];
    for axis in &raw.axes {
        let mut next = Vec::with_capacity(points.len() * axis.len());
        for (obj, names) in &points {
            for e in axis {
                let mut obj = obj.clone();
                obj.insert(e.field.clone(), e.value.clone());
                let mut names = names.clone();
                names.push(format!("{}={}", e.field, e.shown()));
                next.push((obj, names));
            }
        }
        points = next;
    }
    let mut scenes = Vec::with_capacity(points.len());
    for (obj, names) in &points {
        let scene = to_scene(obj)?;
        if let Err(err) = scene.validate_new() {
            return Err(format!("grid point ({}): {err}", names.join(" ")));
        }
        scenes.push(scene);
    }
    let mut jobs = Vec::with_capacity(scenes.len() * raw.replicas as usize);
    for r in 0..raw.replicas {
        for p in &scenes {
            let mut scene = p.clone();
            scene.seed = raw.seed + r;
            canonicalise(&mut scene);
            let json = canonical_json(&scene);
            let hash = scene_hash(&json);
            jobs.push(PlannedJob { scene, json, hash });
        }
    }
    Ok(Plan {
        name: raw.name.clone(),
        points: scenes.len(),
        replicas: raw.replicas,
        jobs,
    })
}

/// `raw` with every whole number written as a float (`200.0`, as numpy writes an integer
/// column) turned into the integer, for the fields whose values are integers (`n`,
/// `stat_cells`, …): the same scene, so the same job, as with `200`.
fn integral(raw: &RawGrid, template: &Map<String, Value>) -> RawGrid {
    let mut raw = raw.clone();
    for e in raw.base.iter_mut().chain(raw.axes.iter_mut().flatten()) {
        let integer_field = matches!(template.get(&e.field), Some(Value::Number(n)) if n.is_u64());
        let whole = crate::grid::whole(&e.value).filter(|_| e.value.is_f64());
        if let Some(x) = whole.filter(|_| integer_field) {
            e.value = Value::from(x);
        }
    }
    raw
}

/// Checks the type of one value by building a scene with it.
pub(crate) fn check_type(template: &Map<String, Value>, e: &Entry) -> Result<(), String> {
    let mut obj = template.clone();
    obj.insert(e.field.clone(), e.value.clone());
    let Err(err) = serde_json::from_value::<Scene>(Value::Object(obj)) else {
        return Ok(());
    };
    let expected = match (e.field.as_str(), template.get(&e.field)) {
        ("n", _) => params::N_EXPECTED,
        ("mu", _) => "a number ≥ 0 or \"inf\"",
        ("stat_cells", _) => params::STAT_CELLS_EXPECTED,
        ("profile_bins", _) => params::PROFILE_BINS_EXPECTED,
        ("vdf_reference", _) => "\"profile\" or \"cells\"",
        (_, Some(Value::Number(n))) if n.is_u64() => "an integer",
        (_, Some(Value::Number(_))) => "a number",
        (_, Some(Value::Null)) => "a number, or null for the engine's choice",
        _ => return Err(format!("{}: {err}", e.path)),
    };
    Err(format!(
        "{}: expected {expected}, got {}",
        e.path,
        e.shown()
    ))
}

/// The scene of a JSON object, with `-0.0` made `0.0` (the same point, one job).
fn to_scene(obj: &Map<String, Value>) -> Result<Scene, String> {
    let mut v = Value::Object(obj.clone());
    positive_zero(&mut v);
    serde_json::from_value(v).map_err(|e| format!("cannot build the scene: {e}"))
}

fn positive_zero(v: &mut Value) {
    match v {
        Value::Number(n) if n.as_f64() == Some(0.0) && n.is_f64() => *v = Value::from(0.0),
        Value::Array(list) => list.iter_mut().for_each(positive_zero),
        Value::Object(map) => map.values_mut().for_each(positive_zero),
        _ => {}
    }
}

/// The engine's range error, placed at the entry that set the offending field, if one did.
fn at_entry(err: &SceneError, entries: &[&Entry]) -> Option<String> {
    let SceneError::OutOfRange {
        field, expected, ..
    } = err
    else {
        return None;
    };
    let e = entries.iter().find(|e| e.field == *field)?;
    let expected = if *field == "mu" {
        "a number ≥ 0 or \"inf\""
    } else {
        expected
    };
    Some(format!(
        "{}: expected {expected}, got {}",
        e.path,
        e.shown()
    ))
}

/// `msg` of the first grid point's `err`, with the values of the lists that its range names
/// (`discard` is checked against `collisions`: a base `discard` refused against the first of
/// a list of `collisions` says which).
fn with_lists_named(msg: String, err: &SceneError, raw: &RawGrid) -> String {
    let named: Vec<String> = other_lists_named(err, raw)
        .into_iter()
        .map(|e| format!("{}={} of {}", e.field, e.shown(), e.path))
        .collect();
    if named.is_empty() {
        msg
    } else {
        format!("{msg} (with {})", named.join(", "))
    }
}

/// The first entries of the lists, other than that of the offending field, that a range
/// error names (`discard`'s range names `collisions`).
fn other_lists_named<'a>(err: &SceneError, raw: &'a RawGrid) -> Vec<&'a Entry> {
    let SceneError::OutOfRange {
        field, expected, ..
    } = err
    else {
        return Vec::new();
    };
    raw.axes
        .iter()
        .map(|a| &a[0])
        .filter(|e| e.field != *field)
        .filter(|e| {
            expected
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .any(|w| w == e.field)
        })
        .collect()
}

/// Reads, checks and expands a grid file; errors are usage errors naming the file.
pub fn read(path: &Path) -> Result<(String, Plan), UsageError> {
    let mut text = std::fs::read_to_string(path)
        .map_err(|e| UsageError(format!("{}: cannot read: {e}", path.display())))?;
    // A byte-order mark, which some editors put before UTF-8 text, is not JSON.
    if text.starts_with('\u{feff}') {
        text.remove(0);
    }
    let plan = parse(&path.display().to_string(), &text)?;
    Ok((text, plan))
}

/// Checks and expands the text of a grid file; errors are usage errors naming `origin`.
pub fn parse(origin: &str, text: &str) -> Result<Plan, UsageError> {
    let named = |msg: String| UsageError(format!("{origin}: {msg}"));
    let raw = grid::parse(text).map_err(named)?;
    expand(&raw).map_err(named)
}

/// `sweep plan`.
pub fn run(args: &PlanArgs) -> Result<ExitCode> {
    let (text, plan) = read(&args.grid)?;
    store(&text, &plan, &args.db.db)?;
    Ok(ExitCode::SUCCESS)
}

/// Stores a plan (the sweep with `text`, its grid file, and its jobs) and prints the counts
/// and the estimate.
pub fn store(text: &str, plan: &Plan, db: &Path) -> Result<()> {
    let mut store = db::open_or_create(db)?;
    let outcome = store
        .plan_sweep(
            &plan.name,
            text,
            plan.jobs.iter().map(|j| (j.hash.as_str(), j.json.as_str())),
        )
        .with_context(|| format!("{}: cannot store the plan", db.display()))?;
    writeln!(
        std::io::stdout(),
        "planned sweep \"{}\" in {}: {} × {} = {} ({} new, {} already in the store)",
        plan.name,
        db.display(),
        plural(plan.points as u64, "point"),
        plural(plan.replicas, "replica"),
        plural(plan.jobs.len() as u64, "job"),
        outcome.new,
        outcome.existing
    )?;
    if outcome.dropped > 0 {
        // Planning the name again replaced its grid (`Store::plan_sweep`).
        writeln!(
            std::io::stdout(),
            "the sweep's previous grid had {} no longer in it: they left the sweep ({} never \
             started and in no other sweep were deleted)",
            plural(outcome.dropped, "job"),
            outcome.deleted
        )?;
    }
    estimate(&store, plan)
}

/// Prints what is left to run of the sweep and its estimated CPU time: each job at the speed
/// of the store's done jobs of its density (and nearest size) or, without any, of a short
/// calibration run for that density. Jobs with targets may end before their collisions: the
/// figure is then a bound.
fn estimate(store: &granular_store::Store, plan: &Plan) -> Result<()> {
    let left: Vec<(Scene, f64)> = store
        .jobs(Some(&plan.name))?
        .iter()
        .filter(|row| matches!(row.state, JobState::Pending | JobState::Running))
        .filter_map(|row| {
            let scene = parse_stored(&row.scene).ok()?;
            let remaining = cost::collisions_left(row, &scene);
            Some((scene, remaining))
        })
        .collect();
    if left.is_empty() {
        writeln!(std::io::stdout(), "nothing left to run in this sweep")?;
        return Ok(());
    }
    let work: f64 = left.iter().map(|(_, w)| w).sum();
    let jobs = plural(left.len() as u64, "job");
    let cores = cost::cores();
    let measured = cost::Measured::from_done(&store.jobs(None)?);
    // Speeds of one worker, job by job; one calibration run per density without done jobs.
    let mut calibrated: Vec<(f64, cost::Speed)> = Vec::new();
    let (mut rates, mut from_done, mut largest_calibrated) = (Vec::new(), 0usize, 0usize);
    for (scene, _) in &left {
        if let Some(rate) = measured.speed(scene) {
            rates.push(rate);
            from_done += 1;
            continue;
        }
        largest_calibrated = largest_calibrated.max(scene.n);
        let all = left.iter().map(|(s, _)| s);
        let Some(rate) = cost::calibrated_speed(&mut calibrated, scene, all) else {
            writeln!(
                std::io::stdout(),
                "left to run: {jobs}, {} collisions (speed unknown: the calibration run of {} \
                 failed)",
                fmt_count(work),
                label(scene)
            )?;
            return Ok(());
        };
        rates.push(rate);
    }
    let at = cost::rates_text(rates.iter().copied());
    let done_text = (from_done > 0).then(|| {
        format!(
            "the store's {} {}",
            plural(measured.jobs() as u64, "done job"),
            if from_done == left.len() {
                "of their densities".to_string()
            } else {
                format!("for {from_done} of them")
            }
        )
    });
    let calibration_text = cost::calibration_text(&calibrated);
    let source = [done_text, calibration_text]
        .into_iter()
        .flatten()
        .collect::<Vec<_>>()
        .join(" and ");
    let times: Vec<f64> = left
        .iter()
        .zip(&rates)
        .map(|((_, w), rate)| w / rate)
        .collect();
    let cpu: f64 = times.iter().sum();
    // On the cores that get a job: fewer than the machine's for fewer jobs.
    let (workers, wall) = cost::wall_time(&times, cores);
    let targeted = left.iter().filter(|(s, _)| !s.targets.is_empty()).count();
    let about = if targeted > 0 { "at most" } else { "about" };
    writeln!(
        std::io::stdout(),
        "left to run: {jobs}, {} collisions, {about} {} of CPU time ({} on {}) at {at} \
         collisions/s measured on {source}",
        fmt_count(work),
        fmt_duration(cpu),
        fmt_duration(wall),
        plural(workers as u64, "core"),
    )?;
    if targeted > 0 {
        writeln!(
            std::io::stdout(),
            "note: {} of them {} targets and may end well before their collisions (the times \
             above are for every collision)",
            targeted,
            if targeted == 1 { "has" } else { "have" }
        )?;
    }
    if let Some(note) = cost::size_note(largest_calibrated) {
        writeln!(std::io::stdout(), "{note}")?;
    }
    // Jobs that cannot run on this machine (each fails when its worker takes it).
    if let Some((scene, _)) = left.iter().max_by_key(|(s, _)| s.n) {
        if let Some(why) = crate::worker::too_large_here(scene) {
            writeln!(
                std::io::stdout(),
                "note: the largest jobs cannot run here: {why}"
            )?;
        }
    }
    Ok(())
}

/// `n what` with an `s` unless `n` is 1.
pub fn plural(n: u64, what: &str) -> String {
    format!("{n} {what}{}", if n == 1 { "" } else { "s" })
}
