//! Bad store files and bad flags, through the real binary: a file that is not a store, another
//! application's database, a store of a newer schema, a missing store, and `sweep run` flags
//! out of range. Each gives a one-line error, exit status 2, and leaves every file as it was.

mod util;

use util::{grid, Dir};

/// The store of a directory exists.
fn has_store(dir: &Dir) -> bool {
    dir.file("sweep.db").exists()
}

// Store files that are not stores, or are newer than this program.
mod store_files {
    use super::*;

    const COMMANDS: &[&[&str]] = &[
        &["plan", "g.json"],
        &["run"],
        &["status"],
        &["query", "lambda", "--by", "mu"],
        &["export"],
    ];

    #[test]
    fn a_file_that_is_not_a_store_is_refused_and_left_untouched() {
        let dir = Dir::new("store-not-sqlite");
        dir.write("g.json", &grid("g", 100, 400, "0.1", 1));
        dir.write("sweep.db", "my notes, not a database\n");
        for args in COMMANDS {
            let run = dir.sweep(args);
            assert_eq!(run.code, Some(2), "{run}");
            assert_eq!(
                run.stderr, "error: sweep.db: not an SQLite database (file left untouched)\n",
                "{run}"
            );
        }
        let text = std::fs::read_to_string(dir.file("sweep.db")).unwrap();
        assert_eq!(text, "my notes, not a database\n");
    }

    #[test]
    fn another_applications_database_is_refused() {
        let dir = Dir::new("store-foreign");
        dir.write("g.json", &grid("g", 100, 400, "0.1", 1));
        let raw = rusqlite::Connection::open(dir.file("sweep.db")).unwrap();
        raw.execute_batch("CREATE TABLE notes (text TEXT);")
            .unwrap();
        drop(raw);
        let before = std::fs::read(dir.file("sweep.db")).unwrap();
        let run = dir.sweep(&["plan", "g.json"]);
        assert_eq!(run.code, Some(2), "{run}");
        assert!(
            run.stderr
                .starts_with("error: sweep.db: an SQLite database but not a sweep store"),
            "{run}"
        );
        assert_eq!(std::fs::read(dir.file("sweep.db")).unwrap(), before);
    }

    /// A planned store in a new directory, tampered with by `sql` (then checkpointed into the
    /// file), every command refused on it with exit 2 and a stderr that `check` accepts, and
    /// the file's bytes kept.
    fn refused_after(name: &str, sql: &str, check: impl Fn(&str) -> bool) {
        let dir = Dir::new(name);
        dir.write("g.json", &grid("g", 100, 400, "0.1", 1));
        dir.ok(&["plan", "g.json"]);
        let raw = dir.raw();
        raw.execute_batch(&format!("{sql}; PRAGMA wal_checkpoint(TRUNCATE);"))
            .unwrap();
        drop(raw);
        let before = std::fs::read(dir.file("sweep.db")).unwrap();
        for args in COMMANDS {
            let run = dir.sweep(args);
            assert_eq!(run.code, Some(2), "{run}");
            assert!(check(&run.stderr), "{run}");
            assert_eq!(run.stderr.lines().count(), 1, "{run}");
        }
        assert_eq!(std::fs::read(dir.file("sweep.db")).unwrap(), before);
    }

    #[test]
    fn a_store_of_a_newer_schema_is_refused_and_left_untouched() {
        refused_after("store-newer", "PRAGMA user_version = 99", |err| {
            err.starts_with("error: sweep.db: store schema version 99 is newer than")
        });
    }

    #[test]
    fn a_store_with_an_altered_table_is_refused_and_left_untouched() {
        refused_after(
            "store-columns",
            "ALTER TABLE jobs DROP COLUMN wall_s",
            |err| {
                err == "error: sweep.db: damaged sweep store: table jobs lacks column wall_s REAL \
                        (file left untouched)\n"
            },
        );
    }

    #[test]
    fn commands_other_than_plan_need_an_existing_store() {
        let dir = Dir::new("store-missing");
        for args in &COMMANDS[1..] {
            let run = dir.sweep(args);
            assert_eq!(run.code, Some(2), "{run}");
            assert_eq!(
                run.stderr,
                "error: sweep.db: no such store; plan a sweep first (sweep plan GRID.json --db sweep.db)\n"
            );
        }
        assert!(!has_store(&dir));
    }
}

// Flags of `sweep run` that are refused before anything runs.
mod run_flags {
    use super::*;

    #[test]
    fn bad_run_flags_are_usage_errors() {
        let dir = Dir::new("run-flags");
        dir.write("g.json", &grid("g", 100, 400, "0.1", 1));
        dir.ok(&["plan", "g.json"]);
        let cases: &[(&[&str], &str)] = &[
            (&["--workers", "0"], "error: --workers: expected 1 to 1024, got 0\n"),
            (&["--workers", "100000"], "error: --workers: expected 1 to 1024, got 100000\n"),
            (&["--workers", "-1"], "error: --workers: expected 1 to 1024, got -1\n"),
            (
                &["--workers", "abc"],
                "error: invalid value 'abc' for '--workers <K>': expected a whole number, got abc\n",
            ),
            (
                &["--workers", "2.5"],
                "error: invalid value '2.5' for '--workers <K>': expected a whole number, got 2.5\n",
            ),
            (&["--bogus"], "error: unexpected argument '--bogus' found\n"),
            (
                &["--stale-after", "2"],
                "error: --stale-after: expected a finite number of seconds ≥ 5 (heartbeats come every 1 s), got 2\n",
            ),
            (
                &["--stale-after", "inf"],
                "error: --stale-after: expected a finite number of seconds ≥ 5 (heartbeats come every 1 s), got inf\n",
            ),
            (&["--checkpoint-every=-1"], "error: --checkpoint-every: expected a number of seconds ≥ 0 (or inf), got -1\n"),
            (&["--checkpoint-every", "nan"], "error: --checkpoint-every: expected a number of seconds ≥ 0 (or inf), got NaN\n"),
            // A leading hyphen that is no number is the flag's value too, named as such.
            (&["--checkpoint-every", "-inf"], "error: --checkpoint-every: expected a number of seconds ≥ 0 (or inf), got -inf\n"),
            (
                &["--stale-after", "-inf"],
                "error: --stale-after: expected a finite number of seconds ≥ 5 (heartbeats come every 1 s), got -inf\n",
            ),
            (
                &["--workers", "--db"],
                "error: invalid value '--db' for '--workers <K>': expected a whole number, got --db\n",
            ),
            (&["--max-attempts", "0"], "error: --max-attempts: expected 1 to 4294967295, got 0\n"),
            (&["--max-attempts", "-1"], "error: --max-attempts: expected 1 to 4294967295, got -1\n"),
            (
                &["--checkpoint-every", "30s"],
                "error: invalid value '30s' for '--checkpoint-every <SECONDS>': expected a number, got 30s\n",
            ),
        ];
        for (flags, want) in cases {
            let mut args = vec!["run"];
            args.extend_from_slice(flags);
            let run = dir.sweep(&args);
            assert_eq!(run.code, Some(2), "{run}");
            assert_eq!(run.stderr, *want, "{run}");
        }
        assert_eq!(
            dir.store().status().unwrap().counts.pending,
            1,
            "nothing ran"
        );
        // An interval beyond what the clock holds means never (it panicked before), and a
        // staleness beyond SQLite's timeout waits an hour for locks at most (it panicked too).
        let run = dir.sweep(&["run", "--checkpoint-every", "1e30", "--stale-after", "1e20"]);
        assert_eq!(run.code, Some(0), "{run}");
        assert_eq!(dir.store().status().unwrap().counts.done, 1, "{run}");
    }
}

// Input that used to be taken, or said in many lines: each is now one line, exit status 2, and
// nothing written.
mod refused {
    use super::*;

    /// One line on stderr, exit status 2.
    fn refused(run: &util::Run) {
        assert_eq!(run.code, Some(2), "{run}");
        assert_eq!(run.stderr.lines().count(), 1, "{run}");
    }

    #[test]
    fn demo_with_a_bad_flag_plans_nothing() {
        let dir = Dir::new("demo-flag");
        let run = dir.sweep(&["demo", "--workers", "0"]);
        refused(&run);
        assert!(run.stderr.contains("--workers"), "{run}");
        assert!(
            !has_store(&dir),
            "the demo planned before checking its flags"
        );
    }

    #[test]
    fn parser_errors_are_one_line() {
        let dir = Dir::new("parser-lines");
        for args in [
            &["query", "lambda"][..],
            &["bench", "--warmup", "-1"],
            &["plot", "vdf", "--job", "-1", "-o", "x.svg"],
            &["frobnicate"],
        ] {
            let run = dir.sweep(args);
            refused(&run);
        }
        let run = dir.sweep(&["query", "lambda"]);
        assert_eq!(
            run.stderr,
            "error: the following required arguments were not provided: --by <PARAM>\n"
        );
        assert!(!has_store(&dir));
    }

    #[test]
    fn flags_that_would_be_ignored_are_refused() {
        let dir = Dir::new("ignored-flags");
        for list in [",", ""] {
            let run = dir.sweep(&["sim", "--observables", list]);
            refused(&run);
            assert_eq!(
                run.stderr,
                format!(
                    "error: invalid value '{list}' for --observables: expected observable names or all\n"
                ),
                "{run}"
            );
        }
        dir.write("g.json", &grid("g", 100, 40, "0.1", 1));
        dir.ok(&["plan", "g.json"]);
        for extra in [&["--where", "mu=0.1"][..], &["--sweep", "g"]] {
            let mut args = vec!["plot", "vdf", "--job", "1", "-o", "v.svg"];
            args.extend_from_slice(extra);
            let run = dir.sweep(&args);
            refused(&run);
            assert!(run.stderr.contains("--job names the jobs"), "{run}");
            assert!(!dir.file("v.svg").exists());
        }
        // Nothing to draw: one line that says why.
        let run = dir.sweep(&["plot", "lambda", "--by", "mu", "-o", "l.svg"]);
        refused(&run);
        assert_eq!(
            run.stderr,
            "error: plot: nothing to draw: no job is done yet (sweep status tells what is left; \
             sweep run runs it)\n",
            "{run}"
        );
    }

    #[test]
    fn grids_the_engine_cannot_start_or_finish_are_refused_at_plan() {
        let dir = Dir::new("plan-limits");
        let base = grid("g", 100, 400, "0.1", 1);
        let cases = [
            (
                base.replace(r#""phi": 0.01"#, r#""phi": 0.7"#),
                "phi: no non-overlapping initial configuration of 100 spheres at phi = 0.7 \
                 (their lattice start holds them up to phi = 0.6856)",
            ),
            (
                base.replace(r#""phi": 0.01"#, r#""phi": 1e-300"#),
                "base.phi: expected a number in [1e-6, 0.74), got 1e-300",
            ),
            (
                base.replace(r#""replicas": 1"#, r#""replicas": 1000000000"#),
                "replicas: 1000000000 replicas × grid points (1) make more than 1000000 jobs",
            ),
            (
                base.replace(r#""e": 0.9"#, r#""e": 0.9, "e": 0.5"#),
                "base.e: given twice; give each field once",
            ),
            // More spheres than the engine takes: refused here, not by a failed allocation
            // in a worker that leaves the job running.
            (
                base.replace(r#""n": 100"#, r#""n": 1000000000000"#),
                "base.n: expected an integer in [2, 10^8], got 1000000000000",
            ),
            // A long list is checked for repeats in one pass (it took minutes before).
            (
                base.replace(
                    r#""mu": [0.1]"#,
                    &format!(
                        r#""mu": [{}, 7]"#,
                        (0..200_000)
                            .map(|i| format!("{}", i as f64 * 1e-3))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ),
                "grid.mu[200000]: 7 repeats grid.mu[7000]; give each value once",
            ),
        ];
        for (text, want) in cases {
            dir.write("g.json", &text);
            let run = dir.sweep(&["plan", "g.json"]);
            refused(&run);
            assert!(run.stderr.contains(want), "want {want}\n{run}");
            assert!(!has_store(&dir));
        }
    }

    #[test]
    fn a_damaged_curve_is_a_damaged_store_where_it_is_read() {
        let dir = Dir::new("damaged-curve");
        let text = grid("g", 100, 200, "0.1", 1).replace("[\"T\", \"lambda\"]", "[\"T\", \"vdf\"]");
        dir.write("g.json", &text);
        dir.ok(&["plan", "g.json"]);
        dir.ok(&["run", "--workers", "1"]);
        dir.ok(&["plot", "vdf", "--job", "1", "-o", "v.svg"]);
        dir.ok(&["export", "--format", "json", "--curves"]);
        // Valid JSON, but no curve: as a hand edit or another program would leave it.
        let raw = dir.raw();
        let changed = raw
            .execute("UPDATE curves SET payload = '[1,2]' WHERE name = 'vdf'", [])
            .unwrap();
        assert_eq!(changed, 1);
        raw.execute_batch("PRAGMA wal_checkpoint(TRUNCATE);")
            .unwrap();
        drop(raw);
        let before = std::fs::read(dir.file("sweep.db")).unwrap();
        for args in [
            &["plot", "vdf", "--job", "1", "-o", "w.svg"][..],
            &["export", "--format", "json", "--curves"],
        ] {
            let run = dir.sweep(args);
            refused(&run);
            assert!(
                run.stderr
                    .starts_with("error: sweep.db: damaged sweep store: curve vdf of job 1: ")
                    && run.stderr.ends_with(" (file left untouched)\n"),
                "{run}"
            );
            assert!(run.stdout.is_empty(), "{run}");
        }
        assert!(!dir.file("w.svg").exists());
        assert_eq!(std::fs::read(dir.file("sweep.db")).unwrap(), before);
    }

    #[test]
    fn bad_filters_jobs_and_targets_are_named() {
        let dir = Dir::new("named");
        dir.write("g.json", &grid("g", 100, 200, "0.1", 1));
        dir.ok(&["plan", "g.json"]);
        dir.ok(&["run", "--workers", "1"]);
        let before = std::fs::read(dir.file("sweep.db")).unwrap();
        std::fs::create_dir(dir.file("dir.svg")).unwrap();
        let cases: [(&[&str], &str); 13] = [
            (
                &["plot", "lambda", "--by", "mu", "-o", "dir.svg"],
                "error: --output: dir.svg: is a directory\n",
            ),
            (
                &["plot", "lambda", "--by", "mu", "-o", "none/x.svg"],
                "error: --output: none/x.svg: no directory none\n",
            ),
            (
                &["query", "lambda", "--by", "mu", "--where", "e=abc"],
                "error: --where: e=abc: e takes a number\n",
            ),
            (
                &["query", "lambda", "--by", "mu", "--where", "mu=nan"],
                "error: --where: mu=nan: mu takes a number ≥ 0 or inf\n",
            ),
            (
                &["plot", "vdf", "--job", "99", "-o", "x.svg"],
                "error: --job: no job 99 in sweep.db (ids as in `sweep export`)\n",
            ),
            (
                &["sim", "--target", "lambda=-1"],
                "error: invalid value '-1' for --target: expected a standard error > 0\n",
            ),
            (
                &["sim", "--target", "bogus=1"],
                "error: invalid value 'bogus=1' for --target: unknown observable \"bogus\"",
            ),
            (
                &["sim", "--target", "tail_xmax.Cx=0.1"],
                "error: invalid value 'tail_xmax.Cx' for --target: expected the name of a scalar \
                 observable with a standard error\n",
            ),
            (
                &["sim", "--target", "lambda=0.1", "--target", "lambda=0.2"],
                "error: invalid value 'lambda=0.2' for --target: lambda has a target already\n",
            ),
            (
                &["sim", "--phi", "1%"],
                "error: invalid value '1%' for '--phi <PHI>': expected a number, got 1%\n",
            ),
            (
                &["sim", "--cell-size", "big"],
                "error: invalid value 'big' for '--cell-size <WIDTH>': expected a number of diameters or auto, got big\n",
            ),
            (
                // N = 1000 at φ = 0.01: L = (1000π/0.06)^(1/3) = 37.411.
                &["sim", "--cell-size", "40"],
                "error: invalid value '40' for --cell-size: expected a number ≤ the box edge L = 37.411\n",
            ),
            (
                &["query", "lambda", "--by", "mu", "--where", "vdf_reference=cels"],
                "error: --where: vdf_reference=cels: expected \"profile\" or \"cells\", got \"cels\"\n",
            ),
        ];
        for (args, want) in cases {
            let run = dir.sweep(args);
            refused(&run);
            assert!(run.stderr.starts_with(want), "want {want}\n{run}");
        }
        assert!(!dir.file("x.svg").exists());
        assert_eq!(std::fs::read(dir.file("sweep.db")).unwrap(), before);
        // `steady`, every row's flag, can also be asked for as the statistic.
        let steady = dir.ok(&["query", "steady", "--by", "mu", "--format", "csv"]);
        let rows: Vec<&str> = steady.stdout.lines().collect();
        assert_eq!(rows.len(), 2, "{steady}");
        assert!(rows[1].starts_with("0.1,"), "{steady}");
        // Its column is `mean`, so that no two columns share a name (pandas would rename one).
        let header: Vec<&str> = rows[0].split(',').collect();
        assert_eq!(header[..2], ["mu", "mean"], "{steady}");
        let mut names = header.clone();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), header.len(), "{steady}");
        // In the table a diagnostic's standard error, which it has none of, reads `-`.
        let table = dir.ok(&["query", "steady", "--by", "mu"]);
        let row = table
            .stdout
            .lines()
            .find(|l| l.trim_start().starts_with("0.1 "));
        let cells: Vec<&str> = row.expect("a row at mu=0.1").split_whitespace().collect();
        assert_eq!(cells[2..4], ["-", "-"], "{table}");
    }
}

// Output to a reader that has gone away.
mod closed_stdout {
    use super::*;

    /// A command whose reader closed the pipe (`sweep sim … | head -c 0`) ends quietly with
    /// status 0, as the store commands do, rather than panicking.
    #[test]
    fn sim_and_bench_end_quietly_when_the_reader_goes_away() {
        let dir = Dir::new("closed-stdout");
        for args in [
            &["sim", "--n", "100", "--collisions", "20", "--discard", "5"][..],
            &[
                "bench",
                "--scene",
                "dense",
                "--n",
                "1000",
                "--warmup",
                "1",
                "--measure",
                "1",
                "--rounds",
                "1",
            ],
        ] {
            let mut child = dir.spawn(args);
            drop(child.stdout.take());
            let run = util::finish(child, args);
            assert_eq!(run.code, Some(0), "{run}");
            assert!(!run.stderr.contains("panicked"), "{run}");
        }
    }
}
