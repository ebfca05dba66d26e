//! `sweep query STAT --by PARAM`: STAT ± stderr against PARAM over the done jobs, one series
//! per combination of the other parameters that vary among them.
//!
//! Replicas (jobs that differ only in their seed) are combined: the mean of their means,
//! with the standard error of that mean from their own errors, `sqrt(Σ stderr_r²) / R`
//! (independent runs), and the sums of their collisions per particle and wall seconds. Beside
//! it, the standard error that the replicas' own scatter gives, `sd(means) / √R` (R ≥ 2): the
//! check of the reported errors that needs no model of the time correlations (the two agree
//! within the scatter's own uncertainty, ~1/√(2(R−1)), where the errors are honest). Jobs
//! of one point that share a seed and differ only in their observables or targets ran the
//! same trajectory (what a run measures, or when a target stops it, changes nothing before
//! it stops): such a run counts once, by its longest job. A
//! combined row is steady only if every replica is; the `steady` column says how many were,
//! so a drifting run is never mixed in silently. Rows are sorted numerically by PARAM with
//! `inf` last, series by their parameters. The table's header names the parameters that are
//! the same for every row (those every grid sets, and the others where they differ from the
//! engine's default); JSON lists them all.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::process::ExitCode;

use anyhow::Result;
use granular_engine::Observable;
use granular_store::{JobId, JobState, Store};
use serde_json::{json, Map, Value};

use crate::args::{QueryArgs, QueryFormat};
use crate::db;
use crate::error::UsageError;
use crate::grid::required_fields;
use crate::outcome::{self, DIAGNOSTICS};
use crate::plan::plural;
use crate::scene::{default_params, param_names, params, parse_stored, Param};
use crate::table::{csv_line, csv_num, fmt_sig, json_num, Table};

/// How replicas are combined, for the outputs.
const COMBINED: &str = "replicas combined: mean of means, stderr = sqrt(sum of stderr^2)/R, \
                        scatter = sd of means/sqrt(R)";

/// The valid statistics: the scalar observables, then the diagnostics.
fn stats() -> Vec<String> {
    let mut names: Vec<String> = Observable::all()
        .into_iter()
        .filter(|o| !o.is_curve())
        .map(Observable::name)
        .collect();
    for d in DIAGNOSTICS {
        if !names.iter().any(|n| n == d) {
            names.push(d.to_string());
        }
    }
    names
}

/// A parameter name, or an error listing the valid ones.
fn param_name(flag: &str, name: &str) -> Result<String, UsageError> {
    let known = param_names();
    if known.iter().any(|k| k == name) {
        Ok(name.to_string())
    } else {
        let msg = format!("unknown parameter \"{name}\" (known: {})", known.join(", "));
        Err(UsageError::flag(flag, msg))
    }
}

/// A `--where KEY=VALUE` filter.
fn parse_filter(text: &str) -> Result<(String, Param), UsageError> {
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| UsageError::flag("where", format!("expected KEY=VALUE, got \"{text}\"")))?;
    let key = param_name("where", key.trim())?;
    let value = Param::parse(value);
    // A numeric parameter (a number, or `auto` where the engine may choose) takes no word, a
    // word parameter no number, and NaN equals nothing: each would match no job and say only
    // that.
    let template = default_params();
    if let (Param::Text(word), Some(Param::Text(_))) = (&value, template.get(&key)) {
        // A word that is none of the parameter's values (a typo) matches no job either: it
        // is checked as a grid file's value is, the filter named as its place.
        let entry = crate::grid::Entry {
            field: key.clone(),
            value: Value::String(word.clone()),
            path: text.to_string(),
        };
        crate::plan::check_type(&crate::grid::scene_template(), &entry)
            .map_err(|why| UsageError::flag("where", why))?;
    }
    let ok = match (&value, template.get(&key)) {
        (Param::Num(x), Some(Param::Num(_) | Param::Auto)) => !x.is_nan(),
        (Param::Auto, Some(Param::Auto)) | (Param::Text(_), Some(Param::Text(_))) => true,
        (_, None) => true,
        _ => false,
    };
    // `inf` is μ's alone (the constant-β model): any other parameter is finite in every job.
    let infinite_elsewhere = matches!(value, Param::Num(x) if x.is_infinite()) && key != "mu";
    // No job has a negative μ (the grid refuses it).
    let negative_mu = key == "mu" && matches!(value, Param::Num(x) if x < 0.0);
    if !ok || infinite_elsewhere || negative_mu {
        let takes = match template.get(&key) {
            Some(Param::Text(_)) => "a word",
            _ if key == "mu" => "a number ≥ 0 or inf",
            _ if infinite_elsewhere => "a finite number (only mu takes inf)",
            Some(Param::Auto) => "a number or auto",
            _ => "a number",
        };
        return Err(UsageError::flag(
            "where",
            format!("{text}: {key} takes {takes}"),
        ));
    }
    Ok((key, value))
}

/// One done job's contribution.
struct Point {
    job: JobId,
    params: BTreeMap<String, Param>,
    mean: f64,
    stderr: f64,
    cpp: f64,
    wall_s: f64,
    steady: bool,
}

/// Replicas combined.
pub(crate) struct Row {
    /// Values of the varying parameters other than `by` (the series).
    pub key: Vec<Param>,
    /// Value of `by`.
    pub x: Param,
    pub mean: f64,
    pub stderr: f64,
    /// The standard error of the mean from the replicas' scatter (NaN for one replica).
    pub scatter: f64,
    pub replicas: usize,
    /// How many replicas were steady.
    pub steady: usize,
    pub cpp: f64,
    pub wall_s: f64,
}

/// The rows of a query: one per point, replicas combined, sorted by series then `by`.
pub(crate) struct Collected {
    /// The parameter on the horizontal axis.
    pub by: String,
    /// The other parameters that vary: one series per combination.
    pub keys: Vec<String>,
    /// The parameters that are the same for every row.
    pub fixed: Vec<(String, Param)>,
    pub rows: Vec<Row>,
    /// Why there are no rows, when there are none: `none of the 2 done jobs measured …`.
    pub empty: Option<String>,
    /// What the rows leave out, count once or show of other estimators, for a note: jobs
    /// not done, jobs that repeat another's run, results of another version (`None` when
    /// nothing).
    pub left_out: Option<String>,
}

fn order_all(a: &[Param], b: &[Param]) -> std::cmp::Ordering {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.order(y))
        .find(|o| o.is_ne())
        .unwrap_or(std::cmp::Ordering::Equal)
}

/// `sweep query`.
pub fn run(args: &QueryArgs) -> Result<ExitCode> {
    let c = collect(args)?;
    if let Some(why) = &c.empty {
        eprintln!("note: {why}");
    }
    if let Some(what) = &c.left_out {
        eprintln!("note: {what}");
    }
    let out = Output {
        stat: &args.stat,
        by: &c.by,
        keys: &c.keys,
        fixed: &c.fixed,
        rows: &c.rows,
    };
    let text = match args.format {
        QueryFormat::Table => out.table(),
        QueryFormat::Csv => out.csv(),
        QueryFormat::Json => out.json(),
    };
    use std::io::Write;
    std::io::stdout().write_all(text.as_bytes())?;
    Ok(ExitCode::SUCCESS)
}

/// Why a store (or a sweep of it) has no done job: none planned, some still to run, or all
/// failed.
fn nothing_done(store: &Store, sweep: Option<&str>, of_sweep: &str) -> Result<String> {
    let jobs = store.jobs(sweep)?;
    let failed = jobs.iter().filter(|j| j.state == JobState::Failed).count();
    Ok(if jobs.is_empty() {
        format!("no job{of_sweep} is planned (sweep plan GRID.json plans one)")
    } else if failed == jobs.len() {
        format!(
            "no job{of_sweep} is done: the {} failed (sweep status gives their errors)",
            plural(failed as u64, "job")
        )
    } else {
        format!("no job{of_sweep} is done yet (sweep status tells what is left; sweep run runs it)")
    })
}

/// The rows of `STAT --by PARAM` over the done jobs (the `--format` of `args` is not used).
pub(crate) fn collect(args: &QueryArgs) -> Result<Collected> {
    let known = stats();
    if !known.contains(&args.stat) {
        return Err(UsageError(format!(
            "unknown statistic \"{}\" (known: {})",
            args.stat,
            known.join(", ")
        ))
        .into());
    }
    let by = param_name("by", &args.by)?;
    let filters = args
        .filters
        .iter()
        .map(|f| parse_filter(f))
        .collect::<Result<Vec<_>, _>>()?;
    let store = db::open_existing(&args.db.db)?;
    let scalars = store
        .scalars(args.sweep.as_deref())
        .map_err(|e| db::sweep_error(&store, e))?;

    let mut by_job: BTreeMap<JobId, (Option<Point>, bool)> = BTreeMap::new();
    for row in scalars {
        let entry = by_job.entry(row.job).or_insert((None, false));
        if row.scalar.name == "steady" {
            entry.1 = row.scalar.mean == 1.0;
        }
        // `steady` is both every row's flag and, asked for, the statistic itself.
        if row.scalar.name == args.stat {
            let Ok(scene) = parse_stored(&row.scene) else {
                continue;
            };
            entry.0 = Some(Point {
                job: row.job,
                params: params(&scene),
                mean: row.scalar.mean,
                stderr: row.scalar.stderr,
                cpp: row.scalar.collisions_per_particle,
                wall_s: row.scalar.wall_s,
                steady: false,
            });
        }
    }
    let done_jobs = by_job.len();
    let measured: Vec<Point> = by_job
        .into_values()
        .filter_map(|(p, steady)| p.map(|p| Point { steady, ..p }))
        .collect();
    let measured_jobs = measured.len();
    let points: Vec<Point> = measured
        .into_iter()
        .filter(|p| selected(filters.as_slice(), &p.params))
        .collect();
    let of_sweep = args
        .sweep
        .as_ref()
        .map_or(String::new(), |s| format!(" of sweep \"{s}\""));
    let empty = if !points.is_empty() {
        None
    } else if done_jobs == 0 {
        Some(nothing_done(&store, args.sweep.as_deref(), &of_sweep)?)
    } else if measured_jobs == 0 {
        Some(format!(
            "none of the {done_jobs} done jobs{of_sweep} measured {}",
            args.stat
        ))
    } else {
        Some(format!(
            "none of the {measured_jobs} done jobs{of_sweep} that measured {} matches every --where ({})",
            args.stat,
            args.filters.join(", ")
        ))
    };

    let get = |p: &Point, k: &str| p.params.get(k).cloned().unwrap_or(Param::Auto);
    // The settings of what a run measures that cannot change this statistic are no
    // parameters of its rows: jobs that differ only in them ran one trajectory and gave it
    // the same number (counted once, as repeats, below).
    let unused = unused_settings(&args.stat);
    let others: Vec<String> = param_names()
        .into_iter()
        .filter(|p| *p != by && p != "seed" && !unused.contains(&p.as_str()))
        .collect();
    let varies = |k: &str| points.iter().any(|q| get(q, k) != get(&points[0], k));
    let keys: Vec<String> = others.iter().filter(|k| varies(k)).cloned().collect();
    let fixed: Vec<(String, Param)> = match points.first() {
        Some(first) => others
            .iter()
            .filter(|k| !keys.contains(k))
            .map(|k| (k.clone(), get(first, k)))
            .collect(),
        None => Vec::new(),
    };

    // The points of each row, one per run: within a row every parameter but the seed is the
    // same, so jobs of one seed there ran one trajectory (they differ in what they measured
    // or in their targets, which are no parameters). The longest of them holds the others'
    // samples and more; of equal ones the first job.
    let mut runs: Vec<(Vec<Param>, Param, Vec<&Point>)> = Vec::new();
    // Each row's place in `runs`, by the exact text of its values (stored parameters are
    // never NaN, and `-0` is stored `0`, so equal texts are equal values): a store of 10^5
    // points is grouped in one pass.
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut repeats: Vec<JobId> = Vec::new();
    for p in &points {
        let key: Vec<Param> = keys.iter().map(|k| get(p, k)).collect();
        let x = get(p, &by);
        let i = *index.entry(format!("{key:?} {x:?}")).or_insert_with(|| {
            runs.push((key, x, Vec::new()));
            runs.len() - 1
        });
        let seed = get(p, "seed");
        let same = &mut runs[i].2;
        match same.iter_mut().find(|q| get(q, "seed") == seed) {
            Some(q) => {
                if p.cpp > q.cpp {
                    repeats.push(q.job);
                    *q = p;
                } else {
                    repeats.push(p.job);
                }
            }
            None => same.push(p),
        }
    }
    let shown: HashSet<JobId> = runs
        .iter()
        .flat_map(|r| r.2.iter().map(|p| p.job))
        .collect();
    let mut rows: Vec<Row> = runs
        .into_iter()
        .map(|(key, x, mut same)| {
            // In the order of their seeds, so that the sums (and their last digit) do not
            // depend on the order in which the jobs were planned.
            same.sort_by(|a, b| get(a, "seed").order(&get(b, "seed")));
            let r = same.len() as f64;
            let means: Vec<f64> = same.iter().map(|p| p.mean).collect();
            Row {
                key,
                x,
                mean: means.iter().sum::<f64>() / r,
                stderr: same.iter().map(|p| p.stderr * p.stderr).sum::<f64>().sqrt() / r,
                scatter: scatter_error(&means),
                replicas: same.len(),
                steady: same.iter().filter(|p| p.steady).count(),
                cpp: same.iter().map(|p| p.cpp).sum(),
                wall_s: same.iter().map(|p| p.wall_s).sum(),
            }
        })
        .collect();
    rows.sort_by(|a, b| order_all(&a.key, &b.key).then_with(|| a.x.order(&b.x)));
    // (With nothing done, the note of `empty` says so.)
    let left_out = if done_jobs == 0 {
        None
    } else {
        left_out(&store, args.sweep.as_deref(), &filters, repeats, &shown)?
    };
    Ok(Collected {
        by,
        keys,
        fixed,
        rows,
        empty,
        left_out,
    })
}

/// Whether a job of these parameters matches every `--where`.
fn selected(filters: &[(String, Param)], params: &BTreeMap<String, Param>) -> bool {
    filters.iter().all(|(k, v)| params.get(k) == Some(v))
}

/// What a query's rows do not show, for a note: the jobs behind the rows (`shown`) whose
/// results are of other estimators than this program's ([`outcome::version_note`]), the jobs
/// (that `--where` selects) not done, and the jobs counted once with another's run.
fn left_out(
    store: &Store,
    sweep: Option<&str>,
    filters: &[(String, Param)],
    mut repeats: Vec<JobId>,
    shown: &HashSet<JobId>,
) -> Result<Option<String>> {
    let (mut failed, mut waiting) = (0u64, 0u64);
    let jobs = store.jobs(sweep)?;
    for job in &jobs {
        let Ok(scene) = parse_stored(&job.scene) else {
            continue;
        };
        if !selected(filters, &params(&scene)) {
            continue;
        }
        match job.state {
            JobState::Done => {}
            JobState::Failed => failed += 1,
            _ => waiting += 1,
        }
    }
    let mut parts = Vec::new();
    if let Some(note) = outcome::version_note(jobs.iter().filter(|j| shown.contains(&j.id))) {
        parts.push(note);
    }
    if failed > 0 {
        parts.push(format!(
            "{} failed and not shown (sweep status gives the errors)",
            plural(failed, "job")
        ));
    }
    if waiting > 0 {
        parts.push(format!(
            "{} not done yet and not shown (sweep status tells what is left)",
            plural(waiting, "job")
        ));
    }
    if !repeats.is_empty() {
        repeats.sort();
        // The first ten, on one line.
        let mut ids: Vec<String> = repeats.iter().take(10).map(|j| j.0.to_string()).collect();
        if repeats.len() > 10 {
            ids.push("…".to_string());
        }
        let what = if repeats.len() == 1 {
            "1 job repeats the run of another job of its point and seed".to_string()
        } else {
            format!(
                "{} jobs repeat the runs of other jobs of their points and seeds",
                repeats.len()
            )
        };
        parts.push(format!(
            "{what} (other observables, targets or sampling settings): each run is counted \
             once, by its longest job (left out: {})",
            ids.join(", ")
        ));
    }
    Ok((!parts.is_empty()).then(|| parts.join("; ")))
}

/// The sampling settings that statistic `stat` does not depend on. None of them changes a
/// trajectory; the velocity distributions' statistics (`kurtosis`, `alpha`, `delta`,
/// `tail_xmax`) depend on `vdf_reference` and `stat_cells` (the cells of Eq. 17), the other
/// statistics on none, and only curves on `profile_bins`, `gr_rmax` and `gr_dr`.
fn unused_settings(stat: &str) -> &'static [&'static str] {
    let head = stat.split_once('.').map_or(stat, |(h, _)| h);
    if matches!(head, "kurtosis" | "alpha" | "delta" | "tail_xmax") {
        &["profile_bins", "gr_rmax", "gr_dr"]
    } else {
        &[
            "profile_bins",
            "gr_rmax",
            "gr_dr",
            "vdf_reference",
            "stat_cells",
        ]
    }
}

struct Output<'a> {
    stat: &'a str,
    by: &'a str,
    keys: &'a [String],
    fixed: &'a [(String, Param)],
    rows: &'a [Row],
}

/// The standard error of the mean of `means` from their scatter: the sample standard
/// deviation over `√R`; NaN for fewer than two.
fn scatter_error(means: &[f64]) -> f64 {
    let r = means.len() as f64;
    if r < 2.0 {
        return f64::NAN;
    }
    // Deviations from the first (exactly 0 for equal means, which then have no scatter
    // rather than a rounding one), then about their own mean.
    let d: Vec<f64> = means.iter().map(|m| m - means[0]).collect();
    let mean = d.iter().sum::<f64>() / r;
    let ss: f64 = d.iter().map(|x| (x - mean).powi(2)).sum();
    (ss / (r - 1.0) / r).sqrt()
}

fn steady_text(row: &Row) -> String {
    match row.steady {
        s if s == row.replicas => "yes".to_string(),
        0 => "no".to_string(),
        s => format!("{s}/{}", row.replicas),
    }
}

impl Output<'_> {
    fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = self.keys.to_vec();
        c.push(self.by.to_string());
        // The diagnostic `steady` asked for as the statistic is named `mean` (as in JSON), so
        // that it does not share its name with the flag column.
        let stat = if self.stat == "steady" {
            "mean"
        } else {
            self.stat
        };
        for name in [
            stat,
            "stderr",
            "scatter",
            "replicas",
            "collisions_per_particle",
            "wall_s",
            "steady",
        ] {
            c.push(name.to_string());
        }
        c
    }

    fn table(&self) -> String {
        // The fields every grid sets, and the others where they differ from the default.
        let required = required_fields();
        let defaults = default_params();
        let fixed: Vec<String> = self
            .fixed
            .iter()
            .filter(|(k, v)| required.contains(k) || defaults.get(k) != Some(v))
            .map(|(k, v)| format!("{k}={}", v.show()))
            .collect();
        let mut out = format!(
            "# {} ± stderr by {}; fixed: {}\n# {COMBINED}\n",
            self.stat,
            self.by,
            if fixed.is_empty() {
                "none".to_string()
            } else {
                fixed.join(" ")
            }
        );
        let width = self.keys.len() + 1;
        let mut right = vec![true; width + 7];
        right[width + 6] = false;
        let mut t = Table::new(self.columns(), right);
        let no_stderr = !outcome::has_stderr(self.stat);
        let mut previous: Option<&[Param]> = None;
        for row in self.rows {
            if previous.is_some_and(|k| k != row.key.as_slice()) {
                t.push_gap();
            }
            previous = Some(&row.key);
            let mut cells: Vec<String> = row.key.iter().map(Param::show).collect();
            cells.push(row.x.show());
            cells.push(fmt_sig(row.mean, 5));
            cells.push(if no_stderr && row.stderr.is_nan() {
                "-".to_string()
            } else {
                fmt_sig(row.stderr, 2)
            });
            // One replica has no scatter.
            cells.push(if row.replicas < 2 {
                "-".to_string()
            } else {
                fmt_sig(row.scatter, 2)
            });
            cells.push(row.replicas.to_string());
            cells.push(format!("{:.0}", row.cpp));
            cells.push(format!("{:.1}", row.wall_s));
            cells.push(steady_text(row));
            t.push(cells);
        }
        out.push_str(&t.render());
        let unsteady = self.rows.iter().filter(|r| r.steady < r.replicas).count();
        if unsteady > 0 {
            out.push_str(&format!(
                "# not steady: {unsteady} of {} rows (a run drifted or cannot reach a steady \
                 state); `sweep export` gives the reasons\n",
                self.rows.len()
            ));
        }
        out
    }

    fn csv(&self) -> String {
        let mut out = csv_line(&self.columns());
        out.push('\n');
        // An engine-chosen value (`auto`) is an empty cell, as in `sweep export`.
        let cell = |p: &Param| match p {
            Param::Auto => String::new(),
            p => p.show(),
        };
        for row in self.rows {
            let mut cells: Vec<String> = row.key.iter().map(cell).collect();
            cells.push(cell(&row.x));
            cells.push(csv_num(row.mean));
            cells.push(csv_num(row.stderr));
            cells.push(csv_num(row.scatter));
            cells.push(row.replicas.to_string());
            cells.push(csv_num(row.cpp));
            cells.push(csv_num(row.wall_s));
            cells.push((row.steady == row.replicas).to_string());
            out.push_str(&csv_line(&cells));
            out.push('\n');
        }
        out
    }

    fn json(&self) -> String {
        let params = |names: &[String], values: &[Param]| -> Map<String, Value> {
            names
                .iter()
                .cloned()
                .zip(values.iter().map(Param::to_json))
                .collect()
        };
        let mut series: Vec<Value> = Vec::new();
        let mut previous: Option<&[Param]> = None;
        for row in self.rows {
            if previous != Some(row.key.as_slice()) {
                series.push(json!({"params": params(self.keys, &row.key), "points": []}));
                previous = Some(&row.key);
            }
            let point = json!({
                self.by: row.x.to_json(),
                "mean": json_num(row.mean),
                "stderr": json_num(row.stderr),
                "scatter": json_num(row.scatter),
                "replicas": row.replicas,
                "collisions_per_particle": json_num(row.cpp),
                "wall_s": json_num(row.wall_s),
                "steady": row.steady == row.replicas,
                "steady_replicas": row.steady,
            });
            if let Some(Value::Array(points)) = series.last_mut().and_then(|s| s.get_mut("points"))
            {
                points.push(point);
            }
        }
        let fixed: Map<String, Value> = self
            .fixed
            .iter()
            .map(|(k, v)| (k.clone(), v.to_json()))
            .collect();
        let doc = json!({
            "stat": self.stat,
            "by": self.by,
            "fixed": fixed,
            "combined": COMBINED,
            "series": series,
        });
        format!(
            "{}\n",
            serde_json::to_string_pretty(&doc).unwrap_or_default()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sample standard deviation over √R: for 1, 2 and 4, √(7/3)/√3 = √7/3 (the
    /// population deviation, or no division by √R, would give another number at R = 3).
    #[test]
    fn scatter_is_the_sample_deviation_over_the_root_of_the_count() {
        let got = scatter_error(&[1.0, 2.0, 4.0]);
        assert!((got - 7f64.sqrt() / 3.0).abs() < 1e-15, "{got}");
        assert_eq!(scatter_error(&[0.1, 0.1, 0.1]), 0.0);
        assert_eq!(scatter_error(&[3.0, 5.0]), 1.0);
        assert!(scatter_error(&[2.0]).is_nan() && scatter_error(&[]).is_nan());
    }

    /// A missing standard error reads `-` for the statistics that have none, and `NaN` for
    /// the others, where it says that something went wrong.
    #[test]
    fn only_statistics_without_an_error_show_it_as_a_dash() {
        let row = Row {
            key: vec![],
            x: Param::Num(0.5),
            mean: 4.55,
            stderr: f64::NAN,
            scatter: f64::NAN,
            replicas: 1,
            steady: 1,
            cpp: 100.0,
            wall_s: 1.0,
        };
        let rows = [row];
        let cells = |stat: &str| -> Vec<String> {
            let out = Output {
                stat,
                by: "beta0",
                keys: &[],
                fixed: &[],
                rows: &rows,
            }
            .table();
            let line = out.lines().find(|l| l.trim_start().starts_with("0.5 "));
            line.expect("the row")
                .split_whitespace()
                .map(str::to_string)
                .collect()
        };
        assert_eq!(cells("tail_xmax.Cx")[2], "-");
        assert_eq!(cells("drift_z")[2], "-");
        assert_ne!(cells("alpha.Cx")[2], "-");
    }

    #[test]
    fn filters_parse_and_name_their_errors() {
        let f = |t: &str| parse_filter(t).unwrap();
        assert_eq!(f("mu=inf"), ("mu".to_string(), Param::Num(f64::INFINITY)));
        assert_eq!(f("e = 0.9"), ("e".to_string(), Param::Num(0.9)));
        assert_eq!(f("cell_size=auto"), ("cell_size".to_string(), Param::Auto));
        let err = parse_filter("foo=1").unwrap_err().to_string();
        assert!(
            err.starts_with("--where: unknown parameter \"foo\" (known: beta0, "),
            "{err}"
        );
        assert!(parse_filter("mu")
            .unwrap_err()
            .to_string()
            .contains("KEY=VALUE"));
        // Each kind of parameter takes its own kind of value.
        assert_eq!(
            f("vdf_reference=cells"),
            ("vdf_reference".to_string(), Param::Text("cells".into()))
        );
        for (bad, takes) in [
            ("vdf_reference=1", "vdf_reference takes a word"),
            ("vdf_reference=auto", "vdf_reference takes a word"),
            ("e=abc", "e takes a number"),
            ("e=auto", "e takes a number"),
            ("mu=nan", "mu takes a number ≥ 0 or inf"),
            ("mu=-1", "mu takes a number ≥ 0 or inf"),
            ("cell_size=AUTO", "cell_size takes a number or auto"),
            ("mu=+inf", "mu takes a number ≥ 0 or inf"),
            ("e=inf", "e takes a finite number (only mu takes inf)"),
            (
                "collisions=INF",
                "collisions takes a finite number (only mu takes inf)",
            ),
        ] {
            let err = parse_filter(bad).unwrap_err().to_string();
            assert!(err.ends_with(takes), "{bad}: {err}");
        }
        // A word must be one of the parameter's words.
        assert_eq!(
            f("vdf_reference=profile"),
            ("vdf_reference".to_string(), Param::Text("profile".into()))
        );
        let err = parse_filter("vdf_reference=cels").unwrap_err().to_string();
        assert_eq!(
            err,
            "--where: vdf_reference=cels: expected \"profile\" or \"cells\", got \"cels\""
        );
    }

    #[test]
    fn every_statistic_is_known() {
        let s = stats();
        assert!(s.iter().any(|n| n == "lambda") && s.iter().any(|n| n == "steady"));
        assert!(!s.iter().any(|n| n == "vdf"), "curves are not statistics");
    }
}
