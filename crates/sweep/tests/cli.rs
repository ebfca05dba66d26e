//! `sweep plan`, `status`, `query` and `export` driven through the real binary, each test in a
//! fresh directory with its own store. Store files and bad flags are in `tests/files.rs`; the
//! crash, interrupt and concurrency tests of `sweep run` in `tests/run.rs`.

mod util;

use granular_store::{JobResult, Scalar};
use serde_json::Value;
use util::{assert_text, grid, Dir};

/// The store of a directory exists.
fn has_store(dir: &Dir) -> bool {
    dir.file("sweep.db").exists()
}

// Grid files: every bad case of sweeps/tests/bad gives its message and writes nothing; every
// good grid (and every grid of sweeps/) plans.
mod grids {
    use super::*;
    use std::path::{Path, PathBuf};

    fn repo() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == ext))
            .collect();
        v.sort();
        v
    }

    #[test]
    fn every_bad_grid_gives_its_message_exit_2_and_writes_nothing() {
        let dir = Dir::new("bad-grids");
        // A store that exists must not change either.
        dir.write("good.json", &grid("kept", 100, 400, "0.1", 1));
        dir.ok(&["plan", "good.json", "--db", "kept.db"]);
        let kept = std::fs::read(dir.file("kept.db")).unwrap();
        let mut cases = 0;
        for file in files(&repo().join("sweeps/tests/bad"), "grids") {
            let text = std::fs::read_to_string(&file).unwrap();
            for case in text.split("\n+++\n") {
                let expected: Vec<&str> =
                    case.lines().filter_map(|l| l.strip_prefix("#^ ")).collect();
                assert_eq!(
                    expected.len(),
                    1,
                    "{}: one #^ line per case:\n{case}",
                    file.display()
                );
                let body: String = case
                    .lines()
                    .filter(|l| !l.starts_with("#^"))
                    .map(|l| format!("{l}\n"))
                    .collect();
                dir.write("case.json", &body);
                let run = dir.sweep(&["plan", "case.json"]);
                let want = format!("error: case.json: {}", expected[0]);
                let ok = match want.strip_suffix("...") {
                    Some(prefix) => {
                        run.stderr.starts_with(prefix) && run.stderr.lines().count() == 1
                    }
                    None => run.stderr == format!("{want}\n"),
                };
                assert!(ok, "{}: expected\n{want}\ngot\n{run}", file.display());
                assert_eq!(run.code, Some(2), "{run}");
                assert!(run.stdout.is_empty(), "{run}");
                assert!(!has_store(&dir), "a bad grid created a store:\n{run}");
                let run = dir.sweep(&["plan", "case.json", "--db", "kept.db"]);
                assert_eq!(run.code, Some(2), "{run}");
                cases += 1;
            }
        }
        assert!(cases >= 30, "only {cases} bad cases found");
        assert_eq!(
            std::fs::read(dir.file("kept.db")).unwrap(),
            kept,
            "the store changed"
        );
    }

    /// Jobs a grid file expands to: the product of its list lengths times its replicas.
    fn expected_jobs(text: &str) -> u64 {
        let v: Value = serde_json::from_str(text).unwrap();
        let lists: u64 = v["grid"].as_object().map_or(1, |g| {
            g.values()
                .map(|l| l.as_array().unwrap().len() as u64)
                .product()
        });
        lists * v["replicas"].as_u64().unwrap_or(1)
    }

    #[test]
    fn every_good_grid_and_every_sweep_plans() {
        let mut all = files(&repo().join("sweeps/tests/good"), "json");
        all.extend(files(&repo().join("sweeps"), "json"));
        assert!(all.len() >= 5, "{all:?}");
        for file in all {
            let name = file.file_stem().unwrap().to_string_lossy().into_owned();
            let dir = Dir::new(&format!("good-{name}"));
            let text = std::fs::read_to_string(&file).unwrap();
            let path = file.to_string_lossy().into_owned();
            let run = dir.ok(&["plan", &path]);
            let n = expected_jobs(&text);
            let counts = format!(
                "= {n} job{} ({n} new, 0 already in the store)",
                if n == 1 { "" } else { "s" }
            );
            assert!(
                run.stdout.lines().next().unwrap().ends_with(&counts),
                "{path}: {run}"
            );
            assert_eq!(dir.store().jobs(None).unwrap().len() as u64, n, "{path}");
        }
    }
}

// Planning: counts, idempotence, jobs shared between sweeps, the cost estimate.
mod plan {
    use super::*;

    #[test]
    fn planning_twice_adds_nothing() {
        let dir = Dir::new("plan-twice");
        dir.write("a.json", &grid("a", 100, 400, "0.1, 1, \"inf\"", 2));
        let first = dir.ok(&["plan", "a.json"]);
        let lines: Vec<&str> = first.stdout.lines().collect();
        assert_eq!(
            lines[0],
            "planned sweep \"a\" in sweep.db: 3 points × 2 replicas = 6 jobs (6 new, 0 already in the store)"
        );
        assert!(
            lines[1].starts_with("left to run: 6 jobs, 1.20e5 collisions, about ")
                && lines[1].contains(" measured on 3 calibration runs (")
                && lines[1].ends_with(')'),
            "{first}"
        );
        let jobs = util::jobs(&dir.store());
        let second = dir.ok(&["plan", "a.json"]);
        assert!(second.stdout.starts_with(
            "planned sweep \"a\" in sweep.db: 3 points × 2 replicas = 6 jobs (0 new, 6 already in the store)\n"
        ), "{second}");
        assert_eq!(util::jobs(&dir.store()), jobs, "the jobs changed");
        // The same file as an editor may save it, with a byte-order mark: the same grid.
        let text = grid("a", 100, 400, "0.1, 1, \"inf\"", 2);
        dir.write("bom.json", &format!("\u{feff}{text}"));
        let third = dir.ok(&["plan", "bom.json"]);
        assert!(
            third.stdout.contains("(0 new, 6 already in the store)"),
            "{third}"
        );
        assert_eq!(util::jobs(&dir.store()), jobs, "the jobs changed");
    }

    #[test]
    fn the_estimate_calibrates_each_density() {
        let dir = Dir::new("plan-densities");
        dir.write(
            "d.json",
            r#"{"version": 1, "name": "d",
  "base": {"n": 100, "e": 0.9, "beta0": 0, "collisions": 400, "discard": 100},
  "grid": {"phi": [0.01, 0.3], "mu": [0.1, 1]}, "seed": 3}
"#,
        );
        let out = dir.ok(&["plan", "d.json"]);
        let line = out.stdout.lines().nth(1).unwrap_or_default();
        assert!(
            line.starts_with("left to run: 4 jobs, 8.00e4 collisions, about ")
                && line.contains(" collisions/s measured on 4 calibration runs, up to 3 per φ"),
            "{out}"
        );
    }

    /// Done jobs set the speed of the jobs of their density only: a store that has run a
    /// dilute sweep still calibrates a dense one, and the same density again takes the done
    /// jobs' speed. Jobs with targets are given a bound.
    #[test]
    fn done_jobs_set_the_speed_of_their_density_only() {
        let dir = Dir::new("plan-done-density");
        dir.write("a.json", &grid("a", 100, 400, "0.1", 1));
        dir.ok(&["plan", "a.json"]);
        dir.ok(&["run", "--workers", "1"]);
        // A denser sweep: calibrated, not taken at the dilute jobs' speed.
        dir.write(
            "d.json",
            r#"{"version": 1, "name": "d",
  "base": {"n": 100, "e": 0.9, "beta0": 0, "mu": 1, "collisions": 400, "discard": 100},
  "grid": {"phi": [0.01, 0.3]}, "seed": 3}
"#,
        );
        let out = dir.ok(&["plan", "d.json"]);
        let line = out.stdout.lines().nth(1).unwrap_or_default();
        assert!(
            line.contains(" collisions/s measured on the store's 1 done job for 1 of them and a")
                && line.ends_with(" calibration run"),
            "{out}"
        );
        // The same density as the done job, with a target: its speed, and a bound.
        dir.write(
            "t.json",
            &grid("t", 100, 4000, "1", 1).replace(
                "\"seed\": 3,",
                "\"seed\": 9, \"targets\": {\"lambda\": 0.01},",
            ),
        );
        let out = dir.ok(&["plan", "t.json"]);
        let lines: Vec<&str> = out.stdout.lines().collect();
        assert!(
            lines[1].contains(", at most ")
                && lines[1].ends_with(" measured on the store's 1 done job of their densities"),
            "{out}"
        );
        assert!(lines[2].starts_with("note: 1 of them has targets"), "{out}");
    }

    #[test]
    fn sweeps_share_the_jobs_of_their_common_points() {
        let dir = Dir::new("plan-shared");
        dir.write("a.json", &grid("a", 100, 400, "0.1, \"inf\"", 1));
        dir.write("b.json", &grid("b", 100, 400, "\"inf\", 1", 1));
        dir.ok(&["plan", "a.json"]);
        let run = dir.ok(&["plan", "b.json"]);
        assert!(
            run.stdout.contains("(1 new, 1 already in the store)"),
            "{run}"
        );
        let store = dir.store();
        assert_eq!(store.jobs(None).unwrap().len(), 3);
        let a: Vec<_> = store
            .jobs(Some("a"))
            .unwrap()
            .iter()
            .map(|j| j.id)
            .collect();
        let b: Vec<_> = store
            .jobs(Some("b"))
            .unwrap()
            .iter()
            .map(|j| j.id)
            .collect();
        assert_eq!(
            a.iter().filter(|id| b.contains(id)).count(),
            1,
            "μ = ∞ is one job"
        );
        let csv = dir.ok(&["export"]).stdout;
        assert_eq!(
            csv.lines().filter(|l| l.contains(",a;b,")).count(),
            1,
            "{csv}"
        );
    }

    #[test]
    fn the_seed_of_a_replica_does_not_depend_on_the_point() {
        let dir = Dir::new("plan-seeds");
        dir.write("a.json", &grid("a", 100, 400, "0.1, 1", 2));
        dir.write("b.json", &grid("b", 100, 400, "1, 0.1, 10", 3));
        dir.ok(&["plan", "a.json"]);
        let run = dir.ok(&["plan", "b.json"]);
        // b reorders a's list and adds a point and a replica: a's 4 jobs are all in b.
        assert!(
            run.stdout.contains("(5 new, 4 already in the store)"),
            "{run}"
        );
        let seeds: std::collections::BTreeSet<u64> = dir
            .store()
            .jobs(None)
            .unwrap()
            .iter()
            .map(|j| {
                serde_json::from_str::<Value>(&j.scene).unwrap()["seed"]
                    .as_u64()
                    .unwrap()
            })
            .collect();
        assert_eq!(seeds.into_iter().collect::<Vec<_>>(), [3, 4, 5]);
    }
}

/// Plans `name` (mus × 2 replicas, e ∈ {0.7, 0.9}) and finishes every job through the store
/// with made-up results: lambda = 0.25 + 0.1 e + 0.01 μ (μ = ∞ counts as 10) + 0.002 per
/// seed step, stderr 0.003 for seed 3 and 0.004 for seed 4; the job at e = 0.9, μ = 1,
/// seed 4 is not steady.
fn fabricated(dir: &Dir) {
    dir.write(
        "q.json",
        r#"{"version": 1, "name": "q", "replicas": 2, "seed": 3, "observables": ["lambda"],
            "base": {"n": 100, "phi": 0.01, "beta0": 0, "collisions": 400, "discard": 100},
            "grid": {"e": [0.9, 0.7], "mu": ["inf", 0.1, 1]}}"#,
    );
    dir.ok(&["plan", "q.json"]);
    let mut store = dir.store();
    while let Some(claim) = store.claim_job("test", 1.0, 60.0, 3).unwrap() {
        let scene: Value = serde_json::from_str(&claim.scene).unwrap();
        let e = scene["e"].as_f64().unwrap();
        let mu = scene["mu"].as_f64().unwrap_or(10.0);
        let seed = scene["seed"].as_u64().unwrap();
        let scalar = |name: &str, mean: f64, stderr: f64| Scalar {
            name: name.into(),
            mean,
            stderr,
            blocks: 20,
            collisions_per_particle: 400.0,
            wall_s: if seed == 3 { 1.5 } else { 2.0 },
        };
        let steady = if e == 0.9 && mu == 1.0 && seed == 4 {
            0.0
        } else {
            1.0
        };
        let lambda = 0.25 + 0.1 * e + 0.01 * mu + 0.002 * (seed - 3) as f64;
        let stderr = if seed == 3 { 0.003 } else { 0.004 };
        let scalars = [
            scalar("lambda", lambda, stderr),
            scalar("steady", steady, f64::NAN),
        ];
        let result = JobResult {
            scalars: &scalars,
            series: &[],
            curves: &[],
            collisions_per_particle: 400.0,
            wall_s: 1.0,
            results_version: granular_engine::RESULTS_VERSION,
        };
        assert!(store.finish_job(claim.job, "test", &result).unwrap());
    }
}

// Query: whole outputs on made-up results, formats, filters and errors.
mod query {
    use super::*;

    #[test]
    fn replicas_are_combined_sorted_and_flagged_when_not_steady() {
        let dir = Dir::new("query-table");
        fabricated(&dir);
        let run = dir.ok(&["query", "lambda", "--by", "mu"]);
        assert_text(
            "# lambda ± stderr by mu; fixed: beta0=0 collisions=400 discard=100 n=100 phi=0.01
# replicas combined: mean of means, stderr = sqrt(sum of stderr^2)/R, scatter = sd of means/sqrt(R)
  e   mu   lambda  stderr  scatter  replicas  collisions_per_particle  wall_s  steady
0.7  0.1  0.32200  0.0025   0.0010         2                      800     3.5  yes
0.7    1  0.33100  0.0025   0.0010         2                      800     3.5  yes
0.7  inf  0.42100  0.0025   0.0010         2                      800     3.5  yes

0.9  0.1  0.34200  0.0025   0.0010         2                      800     3.5  yes
0.9    1  0.35100  0.0025   0.0010         2                      800     3.5  1/2
0.9  inf  0.44100  0.0025   0.0010         2                      800     3.5  yes
# not steady: 1 of 6 rows (a run drifted or cannot reach a steady state); `sweep export` gives the reasons
",
            &run.stdout,
        );
        assert_eq!(run.stderr, "");
    }

    #[test]
    fn csv_and_json_carry_the_same_rows() {
        let dir = Dir::new("query-formats");
        fabricated(&dir);
        // Full precision: the mean of 0.42 and 0.422 in binary floating point, and the error
        // from their scatter, half their difference.
        let csv = dir.ok(&[
            "query", "lambda", "--by", "e", "--where", "mu=inf", "--format", "csv",
        ]);
        assert_text(
            "e,lambda,stderr,scatter,replicas,collisions_per_particle,wall_s,steady
0.7,0.42100000000000004,0.0025,0.0010000000000000009,2,800,3.5,true
0.9,0.44100000000000006,0.0025,0.0010000000000000009,2,800,3.5,true
",
            &csv.stdout,
        );
        let json = dir.ok(&[
            "query", "lambda", "--by", "mu", "--where", "e=0.9", "--format", "json",
        ]);
        let doc: Value = serde_json::from_str(&json.stdout).unwrap();
        assert_eq!(doc["stat"], "lambda");
        assert_eq!(doc["fixed"]["e"], 0.9);
        let points = doc["series"][0]["points"].as_array().unwrap();
        let mus: Vec<&Value> = points.iter().map(|p| &p["mu"]).collect();
        assert_eq!(
            mus,
            [&Value::from(0.1), &Value::from(1), &Value::from("inf")]
        );
        assert_eq!(points[1]["steady"], false);
        assert_eq!(points[1]["steady_replicas"], 1);
        assert_eq!(points[2]["replicas"], 2);
        assert_eq!(points[2]["scatter"], 0.0010000000000000009);
        // One replica has no scatter: a dash, NaN, null.
        let one = dir.ok(&[
            "query", "lambda", "--by", "mu", "--where", "seed=3", "--where", "e=0.7",
        ]);
        let row = one.stdout.lines().nth(3).unwrap();
        assert_eq!(
            row.split_whitespace().collect::<Vec<_>>()[..5],
            ["0.1", "0.32100", "0.0030", "-", "1"],
            "{}",
            one.stdout
        );
        let csv = dir.ok(&[
            "query", "lambda", "--by", "mu", "--where", "seed=3", "--format", "csv",
        ]);
        assert!(
            csv.stdout
                .lines()
                .skip(1)
                .all(|l| l.split(',').nth(4) == Some("nan")),
            "{}",
            csv.stdout
        );
        let json = dir.ok(&[
            "query", "lambda", "--by", "mu", "--where", "seed=3", "--format", "json",
        ]);
        let doc: Value = serde_json::from_str(&json.stdout).unwrap();
        assert_eq!(doc["series"][0]["points"][0]["scatter"], Value::Null);
        assert_eq!(doc["series"][0]["points"][0]["replicas"], 1);
    }

    #[test]
    fn unknown_statistics_parameters_and_sweeps_are_usage_errors() {
        let dir = Dir::new("query-errors");
        fabricated(&dir);
        let run = dir.sweep(&["query", "lamda", "--by", "mu"]);
        assert_eq!(run.code, Some(2), "{run}");
        assert!(
            run.stderr.starts_with(
                "error: unknown statistic \"lamda\" (known: T, theta, ratio, lambda, "
            ),
            "{run}"
        );
        assert!(
            run.stderr
                .trim_end()
                .ends_with(", steady, drift_z, tc_fraction)"),
            "{run}"
        );
        let run = dir.sweep(&["query", "lambda", "--by", "nu"]);
        assert_eq!(run.code, Some(2));
        assert!(
            run.stderr
                .starts_with("error: --by: unknown parameter \"nu\" (known: beta0, cell_size, "),
            "{run}"
        );
        let run = dir.sweep(&["query", "lambda", "--by", "mu", "--where", "e"]);
        assert_eq!(
            run.stderr,
            "error: --where: expected KEY=VALUE, got \"e\"\n"
        );
        let run = dir.sweep(&["query", "lambda", "--by", "mu", "--sweep", "nope"]);
        assert_eq!(run.code, Some(2));
        assert_eq!(
            run.stderr,
            "error: --sweep: no sweep named \"nope\" (known: q)\n"
        );
        let run = dir.sweep(&["query", "lambda", "--by", "mu", "--format", "xml"]);
        assert_eq!(
            run.code,
            Some(2),
            "clap's own usage errors exit 2 too: {run}"
        );
    }

    #[test]
    fn a_query_without_matching_jobs_says_so() {
        let dir = Dir::new("query-empty");
        fabricated(&dir);
        let run = dir.ok(&["query", "T", "--by", "mu", "--format", "csv"]);
        assert_eq!(
            run.stdout,
            "mu,T,stderr,scatter,replicas,collisions_per_particle,wall_s,steady\n"
        );
        assert_eq!(run.stderr, "note: none of the 12 done jobs measured T\n");
        // A store whose jobs all failed: not "run them", which would run nothing.
        let failed = Dir::new("query-failed");
        failed.write("a.json", &grid("a", 100, 400, "0.1, 1, \"inf\"", 1));
        failed.ok(&["plan", "a.json"]);
        failed
            .raw()
            .execute("UPDATE jobs SET state = 'failed', last_error = 'test'", [])
            .unwrap();
        let run = failed.ok(&["query", "T", "--by", "mu"]);
        assert_eq!(
            run.stderr,
            "note: no job is done: the 3 jobs failed (sweep status gives their errors)\n",
            "{run}"
        );
        // Jobs that measured it, none of which matches every --where (they are all
        // required): the note says so, not that nothing measured it.
        let run = dir.ok(&["query", "lambda", "--by", "mu", "--where", "e=0.123"]);
        assert!(
            run.stderr.starts_with("note: none of the ")
                && run
                    .stderr
                    .ends_with(" that measured lambda matches every --where (e=0.123)\n"),
            "{run}"
        );
    }
}

// Status and export on a planned store.
mod status_export {
    use super::*;

    #[test]
    fn status_counts_jobs_per_state_per_sweep() {
        let dir = Dir::new("status");
        dir.write("a.json", &grid("a", 100, 400, "0.1, 1, \"inf\"", 1));
        dir.write("b.json", &grid("b", 100, 400, "\"inf\"", 1));
        dir.ok(&["plan", "a.json"]);
        dir.ok(&["plan", "b.json"]);
        let run = dir.ok(&["status"]);
        let (table, left) = run.stdout.split_at(run.stdout.find("left:").unwrap_or(0));
        assert_text(
            "sweep  jobs  pending  running  done  failed
a         3        3        0     0       0
b         1        1        0     0       0
(all)     3        3        0     0       0
",
            table,
        );
        // No job has run: the time left comes, as `plan` gives it, from calibration runs of
        // the jobs of each density (their speed is this machine's, so only the form is
        // checked).
        assert!(
            left.starts_with("left: 3 jobs, 6.00e4 collisions, about ")
                && left.contains(" of CPU time (")
                && left.contains(" collisions/s measured on 3 calibration runs (")
                && left.ends_with(")\n")
                && left.lines().count() == 1,
            "{run}"
        );
    }

    /// With nothing running (a run interrupted), the time left is given as `plan` gives it:
    /// CPU time, and the time on every core of this machine, not one job at a time.
    #[test]
    fn status_with_nothing_running_gives_the_time_on_every_core() {
        let dir = Dir::new("status-idle");
        fabricated(&dir);
        dir.write("a.json", &grid("a", 100, 400, "0.1, 1, \"inf\"", 1));
        dir.ok(&["plan", "a.json"]);
        let run = dir.ok(&["status"]);
        let cores = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(3);
        let line = run
            .stdout
            .lines()
            .find(|l| l.starts_with("left: 3 jobs, 6.00e4 collisions, about "))
            .unwrap_or_else(|| panic!("{run}"));
        let on = if cores == 1 {
            "1 core".to_string()
        } else {
            format!("{cores} cores")
        };
        assert!(
            line.contains(" of CPU time (")
                && line.ends_with(&format!(" on {on} with `sweep run --workers {cores}`)")),
            "{line}"
        );
    }

    /// A running job is told by how long its worker has been silent: heartbeats come every
    /// second; after 15 s it is said to be silent, with when `sweep run` would take it over;
    /// after 60 s (a process killed) it is gone, and the work left counts what `sweep run`
    /// will redo: all of it without a checkpoint, not the progress the worker last reported.
    #[test]
    fn status_tells_a_running_job_by_how_long_its_worker_has_been_silent() {
        let dir = Dir::new("status-silent");
        dir.write("a.json", &grid("a", 100, 400, "0.1", 1));
        dir.ok(&["plan", "a.json"]);
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64();
        let status_after = |silent: f64| {
            dir.raw()
                .execute(
                    "UPDATE jobs SET state = 'running', worker = 'w', heartbeat = ?1, \
                     started_at = ?1, progress = 300, wall_s = 2",
                    [now - silent],
                )
                .unwrap();
            dir.ok(&["status"])
        };
        let run = status_after(2.0);
        assert!(run.stdout.contains("worker w, heartbeat 2"), "{run}");
        assert!(!run.stdout.contains("silent"), "{run}");
        let run = status_after(30.0);
        assert!(
            run.stdout.contains(
                "300/400 collisions per particle, worker w, silent for 30 s (stopped? \
                 `sweep run` takes a job over once silent for 60 s by default)"
            ),
            "{run}"
        );
        let run = status_after(600.0);
        for part in [
            "worker w gone (last heartbeat 10 min",
            "at 300/400); `sweep run` takes it over from the start (no checkpoint)",
        ] {
            assert!(run.stdout.contains(part), "{part}\n{run}");
        }
        // 400 collisions per particle of 100 spheres: 2.00e4 collisions, none kept.
        assert!(
            run.stdout.contains("left: 1 job, 2.00e4 collisions"),
            "{run}"
        );
        // A heartbeat 10 minutes ahead (another machine's clock) is one `sweep run` takes
        // over (`Store::claim_job`), and is shown as such.
        let run = status_after(-600.0);
        for part in [
            "worker w gone (last heartbeat ",
            " s in the future, at 300/400); `sweep run` takes it over",
        ] {
            assert!(run.stdout.contains(part), "{part}\n{run}");
        }
        // (30 s ahead when written, a little less by the time `sweep status` reads it: still
        // whole seconds, and within the 60 s after which it would count as gone.)
        let run = status_after(-30.0);
        let running = "300/400 collisions per particle, worker w, heartbeat ";
        assert!(run.stdout.contains(running), "{run}");
        assert!(run.stdout.contains(" s in the future\n"), "{run}");
    }

    #[test]
    fn export_lists_every_job_with_its_results() {
        let dir = Dir::new("export");
        fabricated(&dir);
        let csv = dir.ok(&["export"]).stdout;
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 13, "{csv}");
        let header: Vec<&str> = lines[0].split(',').collect();
        for col in [
            "id",
            "hash",
            "sweeps",
            "e",
            "mu",
            "seed",
            "state",
            "attempts",
            "last_error",
            "results_version",
            "lambda",
            "lambda_stderr",
            "lambda_blocks",
            "steady",
        ] {
            assert!(header.contains(&col), "{col} in {header:?}");
        }
        let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let first: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(
            (first[at("id")], first[at("state")], first[at("mu")]),
            ("1", "done", "inf")
        );
        assert_eq!(first[at("lambda_stderr")], "0.003");
        let version = granular_engine::RESULTS_VERSION.to_string();
        assert_eq!(first[at("results_version")], version);
        let json = dir
            .ok(&["export", "--format", "json", "--sweep", "q"])
            .stdout;
        let list: Vec<Value> = serde_json::from_str(&json).unwrap();
        assert_eq!(list.len(), 12);
        assert_eq!(list[0]["sweeps"], serde_json::json!(["q"]));
        assert_eq!(list[0]["scene"]["mu"], "inf");
        assert_eq!(list[0]["results"]["lambda"]["stderr"], 0.003);
        assert_eq!(list[0]["results"]["steady"]["stderr"], Value::Null);
        assert_eq!(
            list[0]["results_version"],
            serde_json::json!(granular_engine::RESULTS_VERSION)
        );
    }
}

/// A whole number written as a float (`"n": 100.0`, as numpy writes an integer column) is the
/// integer: the same scene and job as `100`; `100.5` is still refused.
#[test]
fn whole_floats_are_the_integers_of_integer_fields() {
    let dir = Dir::new("whole-floats");
    let text = grid("g", 100, 400, "0.1", 1);
    dir.write("f.json", &text.replace(r#""n": 100"#, r#""n": 100.0"#));
    dir.write("i.json", &text);
    dir.ok(&["plan", "f.json"]);
    let run = dir.ok(&["plan", "i.json"]);
    assert!(
        run.stdout.contains("(0 new, 1 already in the store)"),
        "{run}"
    );
    dir.write("h.json", &text.replace(r#""n": 100"#, r#""n": 100.5"#));
    let run = dir.sweep(&["plan", "h.json"]);
    assert_eq!(run.code, Some(2), "{run}");
    assert!(run.stderr.contains("base.n: expected an integer"), "{run}");
}
