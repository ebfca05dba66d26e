//! Opening store files: creation, pragmas, and refusing files that are not ours.

mod common;

use std::sync::{Arc, Barrier};

use common::TempDir;
use granular_store::{Store, StoreError, SCHEMA_VERSION};
use rusqlite::Connection;

#[test]
fn open_creates_a_missing_file_in_wal_mode_and_keeps_data() {
    let dir = TempDir::new("create");
    let path = dir.db();
    assert!(!path.exists());
    {
        let mut store = Store::open(&path).unwrap();
        assert_eq!(store.path(), path);
        store.add_sweep("fig6", "{}").unwrap();
    }
    assert!(path.exists());
    let raw = Connection::open(&path).unwrap();
    let mode: String = raw
        .pragma_query_value(None, "journal_mode", |r| r.get(0))
        .unwrap();
    assert_eq!(mode, "wal");
    let version: i64 = raw
        .pragma_query_value(None, "user_version", |r| r.get(0))
        .unwrap();
    assert_eq!(version, i64::from(SCHEMA_VERSION));
    drop(raw);
    let store = Store::open(&path).unwrap();
    assert!(store.sweep("fig6").unwrap().is_some());
}

#[test]
fn a_text_file_is_not_a_database_and_is_left_untouched() {
    let dir = TempDir::new("text");
    let path = dir.path().join("notes.txt");
    let text = "these are my notes, not a database\n".repeat(40);
    std::fs::write(&path, &text).unwrap();
    let err = Store::open(&path).unwrap_err();
    assert!(matches!(err, StoreError::NotADatabase { .. }), "{err:?}");
    let message = err.to_string();
    assert!(message.contains(&path.display().to_string()), "{message}");
    assert!(!message.contains('\n'), "one line: {message}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
}

#[test]
fn a_newer_schema_is_refused_and_left_untouched() {
    let dir = TempDir::new("newer");
    let path = dir.db();
    drop(Store::open(&path).unwrap());
    let newer = i64::from(SCHEMA_VERSION) + 5;
    Connection::open(&path)
        .unwrap()
        .pragma_update(None, "user_version", newer)
        .unwrap();
    let err = Store::open(&path).unwrap_err();
    match &err {
        StoreError::NewerSchema {
            found, supported, ..
        } => {
            assert_eq!(*found, newer);
            assert_eq!(*supported, i64::from(SCHEMA_VERSION));
        }
        other => panic!("expected NewerSchema, got {other:?}"),
    }
    assert!(
        err.to_string().contains(&path.display().to_string()),
        "{err}"
    );
    let version: i64 = Connection::open(&path)
        .unwrap()
        .pragma_query_value(None, "user_version", |r| r.get(0))
        .unwrap();
    assert_eq!(version, newer);
}

#[test]
fn another_applications_database_is_refused_and_left_untouched() {
    let dir = TempDir::new("foreign");
    let path = dir.path().join("photos.db");
    Connection::open(&path)
        .unwrap()
        .execute_batch("CREATE TABLE photos (id INTEGER PRIMARY KEY); PRAGMA user_version = 3;")
        .unwrap();
    let err = Store::open(&path).unwrap_err();
    assert!(matches!(err, StoreError::NotAStore { .. }), "{err:?}");
    assert!(err.to_string().contains("photos.db"), "{err}");
    let tables: i64 = Connection::open(&path)
        .unwrap()
        .query_row("SELECT count(*) FROM sqlite_master", [], |r| r.get(0))
        .unwrap();
    assert_eq!(tables, 1);
}

#[test]
fn a_missing_directory_is_an_open_error_naming_the_path() {
    let dir = TempDir::new("missing");
    let path = dir.path().join("no/such/dir/sweep.db");
    let err = Store::open(&path).unwrap_err();
    assert!(matches!(err, StoreError::Open { .. }), "{err:?}");
    assert!(err.to_string().contains("no/such/dir/sweep.db"), "{err}");
    let cause = std::error::Error::source(&err).expect("the SQLite error is the source");
    assert!(!cause.to_string().is_empty());
}

#[test]
fn concurrent_opens_of_a_fresh_file_all_succeed() {
    let dir = TempDir::new("fresh");
    let path = dir.db();
    let barrier = Arc::new(Barrier::new(8));
    let handles: Vec<_> = (0..8)
        .map(|i| {
            let (path, barrier) = (path.clone(), Arc::clone(&barrier));
            std::thread::spawn(move || {
                barrier.wait();
                let mut store = Store::open(&path).unwrap();
                store.add_sweep(&format!("sweep{i}"), "{}").unwrap();
            })
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
    let store = Store::open(&path).unwrap();
    assert_eq!(store.sweeps().unwrap().len(), 8);
}

/// A store whose tables lost, gained or renamed a column is refused at open, before any
/// command writes to it, naming the table and the column; the file keeps its bytes.
#[test]
fn a_store_with_altered_columns_is_damaged_and_left_untouched() {
    let cases = [
        (
            "ALTER TABLE jobs DROP COLUMN wall_s",
            "table jobs lacks column wall_s REAL",
        ),
        (
            "ALTER TABLE scalars RENAME COLUMN stderr TO se",
            "table scalars lacks column stderr REAL",
        ),
        (
            "ALTER TABLE curves ADD COLUMN note TEXT",
            "table curves has an unknown column note TEXT",
        ),
    ];
    for (k, (sql, reason)) in cases.into_iter().enumerate() {
        let dir = TempDir::new(&format!("columns{k}"));
        let path = dir.db();
        {
            let mut store = Store::open(&path).unwrap();
            store.add_sweep("fig6", "{}").unwrap();
        }
        Connection::open(&path).unwrap().execute_batch(sql).unwrap();
        let before = std::fs::read(&path).unwrap();
        for open in [Store::open, Store::open_existing] {
            let err = open(&path).unwrap_err();
            assert!(matches!(err, StoreError::Damaged { .. }), "{sql}: {err:?}");
            let message = err.to_string();
            assert!(message.contains(reason), "{sql}: {message}");
            assert_eq!(message.lines().count(), 1, "{message}");
        }
        assert_eq!(std::fs::read(&path).unwrap(), before, "{sql}: bytes kept");
    }
}
