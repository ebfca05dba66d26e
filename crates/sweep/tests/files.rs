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

    #[test]
    fn a_store_of_a_newer_schema_is_refused_and_left_untouched() {
        let dir = Dir::new("store-newer");
        dir.write("g.json", &grid("g", 100, 400, "0.1", 1));
        dir.ok(&["plan", "g.json"]);
        let raw = dir.raw();
        raw.pragma_update(None, "user_version", 99).unwrap();
        raw.execute_batch("PRAGMA wal_checkpoint(TRUNCATE);")
            .unwrap();
        drop(raw);
        let before = std::fs::read(dir.file("sweep.db")).unwrap();
        for args in COMMANDS {
            let run = dir.sweep(args);
            assert_eq!(run.code, Some(2), "{run}");
            assert!(
                run.stderr
                    .starts_with("error: sweep.db: store schema version 99 is newer than"),
                "{run}"
            );
            assert_eq!(run.stderr.lines().count(), 1, "{run}");
        }
        assert_eq!(std::fs::read(dir.file("sweep.db")).unwrap(), before);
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
            (&["--workers", "0"], "error: --workers: expected at least 1, got 0\n"),
            (
                &["--stale-after", "2"],
                "error: --stale-after: expected a number of seconds ≥ 5 (heartbeats come every 1 s), got 2\n",
            ),
            (&["--checkpoint-every=-1"], "error: --checkpoint-every: expected a number of seconds ≥ 0, got -1\n"),
            (&["--max-attempts", "0"], "error: --max-attempts: expected at least 1, got 0\n"),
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
    }
}
