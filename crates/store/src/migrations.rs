//! The schema: table names and an append-only list of migrations.
//!
//! `PRAGMA user_version` is the number of migrations applied. [`migrate`] applies the missing
//! ones in one `BEGIN EXCLUSIVE` transaction, so concurrent openers of a new file serialise
//! and the second finds nothing to do. Never edit, remove or reorder an entry of
//! [`MIGRATIONS`]: add a new one at the end (and describe it in `docs/store.md`). Entries use
//! literal table names because they are history; the `const`s below are for queries.

use std::path::Path;

use rusqlite::{Connection, OptionalExtension, TransactionBehavior};

use crate::{Result, StoreError};

/// Named parameter grids.
pub(crate) const SWEEPS: &str = "sweeps";
/// One row per distinct canonical scene, with its scheduling state.
pub(crate) const JOBS: &str = "jobs";
/// Which jobs belong to which sweeps (many-to-many).
pub(crate) const SWEEP_JOBS: &str = "sweep_jobs";
/// The latest engine state of an unfinished job.
pub(crate) const CHECKPOINTS: &str = "checkpoints";
/// Steady-state scalars with standard errors.
pub(crate) const SCALARS: &str = "scalars";
/// Statistic and standard error against run time.
pub(crate) const SERIES: &str = "series";
/// Histograms, profiles, correlation functions: JSON payloads.
pub(crate) const CURVES: &str = "curves";

/// `PRAGMA application_id` of a store: "SWEP" in ASCII.
pub(crate) const APPLICATION_ID: i32 = 0x5357_4550;

/// The schema version this code writes (`PRAGMA user_version`): the number of migrations.
pub const SCHEMA_VERSION: u32 = MIGRATIONS.len() as u32;

/// Append-only. Entry `i` takes a store from version `i` to `i + 1`.
pub(crate) const MIGRATIONS: &[&str] = &[
    // 1: the initial schema.
    r#"
PRAGMA application_id = 1398228304;

-- A named parameter grid, as given to `sweep plan`. Planning a name again replaces its grid.
CREATE TABLE sweeps (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE CHECK (name <> ''),
    grid TEXT NOT NULL CHECK (json_valid(grid)),  -- the grid file, JSON, opaque to the store
    created_at REAL NOT NULL,                     -- unix seconds of the first plan
    updated_at REAL NOT NULL                      -- unix seconds of the latest plan
);

-- One simulation: a canonical scene, identified by its hash, and where it is in its life cycle.
CREATE TABLE jobs (
    id INTEGER PRIMARY KEY,                   -- claim order
    hash TEXT NOT NULL UNIQUE CHECK (hash <> ''),  -- identity of the canonical scene
    scene TEXT NOT NULL CHECK (json_valid(scene)), -- the scene, JSON, opaque to the store
    state TEXT NOT NULL DEFAULT 'pending'
        CHECK (state IN ('pending', 'running', 'done', 'failed')),
    attempts INTEGER NOT NULL DEFAULT 0 CHECK (attempts >= 0),  -- starts, see docs/store.md
    released INTEGER NOT NULL DEFAULT 0 CHECK (released IN (0, 1)),  -- pending by release_job
    last_error TEXT,                          -- why the latest attempt failed
    worker TEXT,                              -- the worker holding it, or that last held it
    heartbeat REAL,                           -- unix seconds of the worker's latest sign of life
    created_at REAL NOT NULL,                 -- unix seconds when planned
    started_at REAL,                          -- unix seconds of the latest claim
    finished_at REAL,                         -- unix seconds when it became done or failed
    progress REAL NOT NULL DEFAULT 0,         -- collisions per particle of the current state
    wall_s REAL NOT NULL DEFAULT 0,           -- wall seconds spent on the current state
    CHECK (state <> 'running' OR (worker IS NOT NULL AND heartbeat IS NOT NULL))
);
CREATE INDEX jobs_state_id ON jobs (state, id);

-- Membership of jobs in sweeps: sweeps that share a scene share its job and its result.
CREATE TABLE sweep_jobs (
    sweep_id INTEGER NOT NULL REFERENCES sweeps (id) ON DELETE CASCADE,
    job_id INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    PRIMARY KEY (sweep_id, job_id)
) WITHOUT ROWID;
CREATE INDEX sweep_jobs_job ON sweep_jobs (job_id);

-- The latest engine state of an unfinished job; written with its partial statistics.
CREATE TABLE checkpoints (
    job_id INTEGER PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    blob BLOB NOT NULL,                       -- engine state, opaque bytes
    format_version INTEGER NOT NULL,          -- the engine's version of the blob's format
    checksum INTEGER NOT NULL,                -- FNV-1a 64 of blob, as a two's-complement i64
    collisions_per_particle REAL NOT NULL,    -- progress of the saved state
    wall_s REAL NOT NULL,                     -- wall seconds spent to reach it
    worker TEXT NOT NULL,                     -- who saved it
    saved_at REAL NOT NULL                    -- unix seconds
);

-- Steady-state averages with time-correlation-aware standard errors (partial until done).
CREATE TABLE scalars (
    job_id INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name TEXT NOT NULL,                       -- observable name, e.g. 'lambda', 'kurtosis.Cx'
    mean REAL,                                -- NULL stands for NaN
    stderr REAL,                              -- NULL stands for NaN (too few blocks)
    blocks INTEGER NOT NULL,                  -- blocks behind stderr
    collisions_per_particle REAL NOT NULL,    -- run length behind the estimate
    wall_s REAL NOT NULL,                     -- wall seconds behind the estimate
    PRIMARY KEY (job_id, name)
) WITHOUT ROWID;

-- A statistic and its standard error against run time: the error-versus-cost curve.
CREATE TABLE series (
    job_id INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    idx INTEGER NOT NULL CHECK (idx >= 0),    -- position in the series
    collisions_per_particle REAL NOT NULL,
    wall_s REAL NOT NULL,
    mean REAL,                                -- NULL stands for NaN
    stderr REAL,                              -- NULL stands for NaN
    PRIMARY KEY (job_id, name, idx)
) WITHOUT ROWID;

-- Histograms, VDFs, profiles, g(r), correlations: one JSON document each, read whole.
CREATE TABLE curves (
    job_id INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    payload TEXT NOT NULL CHECK (json_valid(payload)),
    PRIMARY KEY (job_id, name)
);
"#,
    // 2: which version of the caller's estimators made a done job's results.
    r#"
-- Set when the job is done; NULL while it is not, and for jobs done before this column was
-- added (their version is unknown).
ALTER TABLE jobs ADD COLUMN results_version INTEGER CHECK (results_version >= 0);
"#,
];

/// What [`check_identity`] found in a file it let through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Found {
    /// No bytes at all (a new file, or one created empty).
    EmptyFile,
    /// An SQLite database without any schema object, nor an application id or version.
    NoTables,
    /// A store of this schema version or an older one.
    Store,
}

/// Refuses files that are not (yet) stores of a version this code knows, before anything is
/// written to them, and says what it found in the others. A fresh file (no header, or no
/// schema at all) passes; a file with our application id whose version and schema disagree
/// (version 0 with tables: an interrupted or tampered setup; a version without tables) is
/// damaged, and migrating it would fail half-way or stack a schema on one it cannot see.
pub(crate) fn check_identity(conn: &mut Connection, path: &Path) -> Result<Found> {
    // One read transaction: another process may be migrating the file right now, and the
    // values must come from one snapshot (all before or all after its commit).
    let tx = conn.transaction()?;
    let application_id: i32 = tx.pragma_query_value(None, "application_id", |r| r.get(0))?;
    let user_version: i64 = tx.pragma_query_value(None, "user_version", |r| r.get(0))?;
    let tables: i64 = tx.query_row("SELECT count(*) FROM sqlite_master", [], |r| r.get(0))?;
    let pages: i64 = tx.pragma_query_value(None, "page_count", |r| r.get(0))?;
    tx.commit()?;
    let fresh = application_id == 0 && user_version == 0 && tables == 0;
    if fresh {
        return Ok(if pages == 0 {
            Found::EmptyFile
        } else {
            Found::NoTables
        });
    }
    if application_id != APPLICATION_ID || user_version < 0 {
        return Err(StoreError::NotAStore {
            path: path.to_path_buf(),
            application_id,
            user_version,
            tables,
        });
    }
    check_version(user_version, path)?;
    match (user_version, tables) {
        // Only our application id set: nothing else was written, as good as fresh.
        (0, 0) => Ok(Found::NoTables),
        (0, _) => Err(StoreError::Damaged {
            path: path.to_path_buf(),
            reason: format!("user_version 0 but {tables} schema objects"),
        }),
        (_, 0) => Err(StoreError::Damaged {
            path: path.to_path_buf(),
            reason: format!("user_version {user_version} but no tables"),
        }),
        _ => Ok(Found::Store),
    }
}

/// Every table of the current schema.
const TABLES: [&str; 7] = [
    SWEEPS,
    JOBS,
    SWEEP_JOBS,
    CHECKPOINTS,
    SCALARS,
    SERIES,
    CURVES,
];

/// The columns of `table` in `conn`, in order: name and declared type.
fn columns(conn: &Connection, table: &str) -> Result<Vec<(String, String)>> {
    let mut stmt = conn.prepare("SELECT name, type FROM pragma_table_info(?1) ORDER BY cid")?;
    let rows = stmt.query_map([table], |r| Ok((r.get(0)?, r.get(1)?)))?;
    Ok(rows.collect::<rusqlite::Result<_>>()?)
}

/// Refuses a store whose tables are not those of schema `version` (the current one after
/// [`migrate`], an older one for a store read as it is, [`check_as_it_is`]): a
/// table missing, or a column missing, added, renamed or retyped; or whose indexes or
/// triggers are not ([`objects_differ`]). Its queries would fail
/// later with "no such table" or "no such column" and the SQL of the query, some commands
/// after others had written to it. The columns expected are those the migrations make in an
/// empty database.
pub(crate) fn check_tables(conn: &Connection, path: &Path, version: u32) -> Result<()> {
    let damaged = |reason: String| StoreError::Damaged {
        path: path.to_path_buf(),
        reason,
    };
    let mut reference = Connection::open_in_memory()?;
    migrate(
        &mut reference,
        &MIGRATIONS[..version as usize],
        Path::new(":memory:"),
    )?;
    for table in TABLES {
        let found = columns(conn, table)?;
        if found.is_empty() {
            return Err(damaged(format!("table {table} is missing")));
        }
        let expected = columns(&reference, table)?;
        if found != expected {
            let names = |c: &[(String, String)]| {
                c.iter()
                    .map(|(n, t)| format!("{n} {t}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let missing = expected.iter().find(|c| !found.contains(c));
            let extra = found.iter().find(|c| !expected.contains(c));
            return Err(damaged(match (missing, extra) {
                (Some((n, t)), _) => format!("table {table} lacks column {n} {t}"),
                (None, Some((n, t))) => format!("table {table} has an unknown column {n} {t}"),
                (None, None) => format!(
                    "table {table} has its columns in another order ({})",
                    names(&found)
                ),
            }));
        }
    }
    match objects_differ(conn, &reference)? {
        Some(reason) => Err(damaged(reason)),
        None => Ok(()),
    }
}

/// A schema object: type, name, table and SQL text.
type Object = (String, String, String, Option<String>);

/// The named objects of a schema other than tables (indexes, views, triggers) and SQLite's
/// own.
fn other_objects(conn: &Connection) -> Result<Vec<Object>> {
    let mut stmt = conn.prepare(
        "SELECT type, name, tbl_name, sql FROM sqlite_master
         WHERE type <> 'table' AND name NOT LIKE 'sqlite_%' ORDER BY type, name",
    )?;
    let rows = stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))?;
    Ok(rows.collect::<rusqlite::Result<_>>()?)
}

/// The reason to refuse a store whose own indexes are not those of `reference` (one dropped
/// or redefined: claims and queries would still work, slowly, or not as planned), or that
/// has a trigger (which could change what the store writes), if any. A table, index or view
/// of the user's own beside ours is left alone.
fn objects_differ(conn: &Connection, reference: &Connection) -> Result<Option<String>> {
    let found = other_objects(conn)?;
    for ours in other_objects(reference)? {
        match found.iter().find(|o| o.0 == ours.0 && o.1 == ours.1) {
            None => return Ok(Some(format!("{} {} is missing", ours.0, ours.1))),
            Some(o) if *o != ours => {
                return Ok(Some(format!(
                    "{} {} is not as its version makes it",
                    ours.0, ours.1
                )))
            }
            Some(_) => {}
        }
    }
    Ok(found
        .iter()
        .find(|o| o.0 == "trigger")
        .map(|t| format!("trigger {} on {} is not ours", t.1, t.2)))
}

/// Refuses a store with a value that its column cannot hold: text or a blob where a number
/// belongs, a fraction where an integer does, a number where text does (SQLite keeps what it
/// is given, whatever the declared type), a negative count of blocks or a negative standard
/// error. Such a value was not written by this program; reading it would fail later, with
/// SQLite's words, some commands after others had written to the store. Names the first such
/// value by table, column and row. One pass over each table.
pub(crate) fn check_values(conn: &Connection, path: &Path) -> Result<()> {
    for table in TABLES {
        let mut stmt =
            conn.prepare("SELECT name, type, \"notnull\" FROM pragma_table_info(?1) ORDER BY cid")?;
        let cols: Vec<(String, String, bool)> = stmt
            .query_map([table], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))?
            .collect::<rusqlite::Result<_>>()?;
        let rules: Vec<(String, String)> = cols
            .iter()
            .map(|(name, ty, notnull)| {
                let types = match ty.as_str() {
                    "INTEGER" => "'integer'",
                    "REAL" => "'integer', 'real'",
                    "TEXT" => "'text'",
                    _ => "'blob'",
                };
                let null = if *notnull { "" } else { ", 'null'" };
                let mut bad = format!("typeof(\"{name}\") NOT IN ({types}{null})");
                if name == "blocks" || name == "stderr" {
                    bad = format!("({bad} OR \"{name}\" < 0)");
                }
                (name.clone(), bad)
            })
            .collect();
        let any = rules
            .iter()
            .map(|r| r.1.as_str())
            .collect::<Vec<_>>()
            .join(" OR ");
        let row_of = if cols.iter().any(|c| c.0 == "job_id") {
            "job_id"
        } else {
            "id"
        };
        let any_bad: bool = conn.query_row(
            &format!("SELECT EXISTS (SELECT 1 FROM {table} WHERE {any})"),
            [],
            |r| r.get(0),
        )?;
        if !any_bad {
            continue;
        }
        for (name, bad) in &rules {
            let hit: Option<(rusqlite::types::Value, String, String)> = conn
                .query_row(
                    &format!(
                        "SELECT \"{row_of}\", typeof(\"{name}\"), substr(quote(\"{name}\"), 1, 24)
                         FROM {table} WHERE {bad} LIMIT 1"
                    ),
                    [],
                    |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
                )
                .optional()?;
            if let Some((row, kind, value)) = hit {
                let row = match row {
                    rusqlite::types::Value::Integer(i) => i.to_string(),
                    other => format!("{other:?}"),
                };
                return Err(StoreError::Damaged {
                    path: path.to_path_buf(),
                    reason: format!(
                        "{table}.{name} of {row_of} {row} holds {kind} {value}, which no store \
                         of this version holds there"
                    ),
                });
            }
        }
    }
    Ok(())
}

fn check_version(found: i64, path: &Path) -> Result<()> {
    if found > i64::from(SCHEMA_VERSION) {
        Err(StoreError::NewerSchema {
            path: path.to_path_buf(),
            found,
            supported: i64::from(SCHEMA_VERSION),
        })
    } else {
        Ok(())
    }
}

/// Checks the tables of a store that this process cannot write, and so cannot bring up to
/// date, against the schema of its own version, and returns that version. Version and tables
/// are read in one transaction, so that an owner migrating the file meanwhile is seen whole
/// or not at all; a version newer than this code's is [`StoreError::NewerSchema`].
pub(crate) fn check_as_it_is(conn: &mut Connection, path: &Path) -> Result<u32> {
    let tx = conn.transaction()?;
    let found: i64 = tx.pragma_query_value(None, "user_version", |r| r.get(0))?;
    check_version(found, path)?;
    let version = u32::try_from(found).map_err(|_| StoreError::Invalid {
        what: "user_version",
        reason: format!("{found} is out of range"),
    })?;
    check_tables(&tx, path, version)?;
    tx.commit()?;
    Ok(version)
}

/// Applies the entries of `migrations` that `conn` lacks, in one exclusive transaction.
/// `foreign_keys` must already be on (the pragma is ignored inside a transaction). A store
/// already at the latest version is only read (no lock is taken: a reader opening it does not
/// wait for another process's write).
pub(crate) fn migrate(conn: &mut Connection, migrations: &[&str], path: &Path) -> Result<()> {
    let current: i64 = conn.pragma_query_value(None, "user_version", |r| r.get(0))?;
    if current == migrations.len() as i64 {
        return Ok(());
    }
    let tx = conn.transaction_with_behavior(TransactionBehavior::Exclusive)?;
    let found: i64 = tx.pragma_query_value(None, "user_version", |r| r.get(0))?;
    let known = migrations.len();
    // Re-checked here: another process may have migrated since `check_identity`.
    if found > known as i64 {
        return Err(StoreError::NewerSchema {
            path: path.to_path_buf(),
            found,
            supported: known as i64,
        });
    }
    let applied = usize::try_from(found).map_err(|_| StoreError::Invalid {
        what: "user_version",
        reason: format!("{found} is negative"),
    })?;
    if applied < known {
        for migration in &migrations[applied..] {
            tx.execute_batch(migration)?;
        }
        tx.pragma_update(None, "user_version", known as i64)?;
    }
    tx.commit()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn version(conn: &Connection) -> i64 {
        conn.pragma_query_value(None, "user_version", |r| r.get(0))
            .unwrap()
    }

    #[test]
    fn migrate_twice() {
        let mut conn = Connection::open_in_memory().unwrap();
        conn.pragma_update(None, "foreign_keys", true).unwrap();
        let path = Path::new(":memory:");
        migrate(&mut conn, MIGRATIONS, path).unwrap();
        assert_eq!(version(&conn), i64::from(SCHEMA_VERSION));
        migrate(&mut conn, MIGRATIONS, path).unwrap();
        assert_eq!(version(&conn), i64::from(SCHEMA_VERSION));
        let app: i32 = conn
            .pragma_query_value(None, "application_id", |r| r.get(0))
            .unwrap();
        assert_eq!(app, APPLICATION_ID);
        check_identity(&mut conn, path).unwrap();
    }

    #[test]
    fn every_table_const_names_a_table() {
        let mut conn = Connection::open_in_memory().unwrap();
        migrate(&mut conn, MIGRATIONS, Path::new(":memory:")).unwrap();
        for table in TABLES {
            let n: i64 = conn
                .query_row(
                    "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?1",
                    [table],
                    |r| r.get(0),
                )
                .unwrap();
            assert_eq!(n, 1, "table {table}");
        }
    }

    #[test]
    fn newer_schema_is_refused_and_left_alone() {
        let mut conn = Connection::open_in_memory().unwrap();
        let path = Path::new(":memory:");
        migrate(&mut conn, MIGRATIONS, path).unwrap();
        let newer = i64::from(SCHEMA_VERSION) + 1;
        conn.pragma_update(None, "user_version", newer).unwrap();
        let err = migrate(&mut conn, MIGRATIONS, path).unwrap_err();
        assert!(
            matches!(err, StoreError::NewerSchema { found, supported, .. }
                if found == newer && supported == i64::from(SCHEMA_VERSION)),
            "{err:?}"
        );
        assert!(matches!(
            check_identity(&mut conn, path),
            Err(StoreError::NewerSchema { .. })
        ));
        assert_eq!(version(&conn), newer);
    }

    #[test]
    fn a_later_migration_applies_on_top_of_an_older_store() {
        let mut conn = Connection::open_in_memory().unwrap();
        let path = Path::new(":memory:");
        migrate(&mut conn, MIGRATIONS, path).unwrap();
        let mut extended = MIGRATIONS.to_vec();
        extended.push("CREATE TABLE later (x INTEGER);");
        migrate(&mut conn, &extended, path).unwrap();
        assert_eq!(version(&conn), extended.len() as i64);
        conn.execute("INSERT INTO later (x) VALUES (1)", [])
            .unwrap();
    }

    #[test]
    fn a_failing_migration_leaves_the_version_unchanged() {
        let mut conn = Connection::open_in_memory().unwrap();
        let path = Path::new(":memory:");
        migrate(&mut conn, MIGRATIONS, path).unwrap();
        let mut broken = MIGRATIONS.to_vec();
        broken.push("CREATE TABLE half (x INTEGER); CREATE TABLE jobs (y INTEGER);");
        assert!(migrate(&mut conn, &broken, path).is_err());
        assert_eq!(version(&conn), i64::from(SCHEMA_VERSION));
        let half: i64 = conn
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE name = 'half'",
                [],
                |r| r.get(0),
            )
            .unwrap();
        assert_eq!(half, 0, "the failed migration was rolled back whole");
    }

    fn identity(conn: &mut Connection) -> Result<Found> {
        check_identity(conn, Path::new("s.db"))
    }

    #[test]
    fn fresh_files_are_told_apart_from_stores() {
        let mut conn = Connection::open_in_memory().unwrap();
        assert_eq!(identity(&mut conn).unwrap(), Found::EmptyFile);
        conn.execute_batch("CREATE TABLE t (x INTEGER); DROP TABLE t;")
            .unwrap();
        assert_eq!(identity(&mut conn).unwrap(), Found::NoTables);
        migrate(&mut conn, MIGRATIONS, Path::new(":memory:")).unwrap();
        assert_eq!(identity(&mut conn).unwrap(), Found::Store);
        check_tables(&conn, Path::new("s.db"), SCHEMA_VERSION).unwrap();
    }

    #[test]
    fn a_store_whose_version_and_schema_disagree_is_damaged() {
        let mut conn = Connection::open_in_memory().unwrap();
        migrate(&mut conn, MIGRATIONS, Path::new(":memory:")).unwrap();
        conn.pragma_update(None, "user_version", 0).unwrap();
        let err = identity(&mut conn).unwrap_err();
        assert!(matches!(err, StoreError::Damaged { .. }), "{err:?}");
        let text = err.to_string();
        assert!(
            text.starts_with("s.db: damaged sweep store: user_version 0 but "),
            "{text}"
        );
        assert_eq!(text.lines().count(), 1, "{text}");
        assert_eq!(version(&conn), 0, "left alone");

        conn.pragma_update(None, "user_version", 1).unwrap();
        conn.execute_batch("DROP TABLE curves;").unwrap();
        let err = check_tables(&conn, Path::new("s.db"), SCHEMA_VERSION).unwrap_err();
        assert_eq!(
            err.to_string(),
            "s.db: damaged sweep store: table curves is missing (file left untouched)"
        );

        let mut bare = Connection::open_in_memory().unwrap();
        bare.pragma_update(None, "application_id", APPLICATION_ID)
            .unwrap();
        assert_eq!(identity(&mut bare).unwrap(), Found::NoTables);
        bare.pragma_update(None, "user_version", 1).unwrap();
        assert!(matches!(
            identity(&mut bare),
            Err(StoreError::Damaged { .. })
        ));
    }

    #[test]
    fn a_foreign_database_is_not_a_store() {
        let mut conn = Connection::open_in_memory().unwrap();
        conn.execute_batch("CREATE TABLE photos (id INTEGER PRIMARY KEY);")
            .unwrap();
        let err = check_identity(&mut conn, Path::new("photos.db")).unwrap_err();
        assert!(
            matches!(err, StoreError::NotAStore { tables: 1, .. }),
            "{err:?}"
        );
        assert!(err.to_string().starts_with("photos.db: "), "{err}");
    }
}
