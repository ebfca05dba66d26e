//! SQLite persistence of `sweep`: sweeps, jobs, checkpoints and results.
//!
//! The store knows nothing of physics. Grids, scenes and curves come in and go out as JSON
//! text (validated as JSON, never interpreted), engine state as opaque bytes, statistics as
//! `(name, mean, stderr, …)` rows. The schema, every column and the reasons for it are in
//! `docs/store.md`; the job life cycle is summarised on [`Store::claim_job`].
//!
//! ```text
//!   plan_sweep / add_job ──► pending ──claim_job──► running ──finish_job──► done
//!                            ▲ ▲ ▲                  │  │                       │
//!                release_job │ │ └──fail_job (attempts < max)                  │
//!                            │ └────────────────────┘  └──fail_job (attempts = max)──► failed
//!                            └── requeue_older_results (results deleted) ───┘
//! ```
//!
//! # Locking/Concurrency
//!
//! One [`Store`] is one SQLite connection: it is `Send` but not `Sync`, so open one per thread.
//! Any number of `Store`s, in any number of threads and processes, may use one file at once.
//! The file is in WAL mode, so readers never block the writer nor each other. Every operation
//! that writes more than one row runs in a single `BEGIN IMMEDIATE` transaction (migrations in
//! `BEGIN EXCLUSIVE`), so it takes the write lock up front and either commits whole or leaves
//! nothing behind; a connection that finds the lock taken waits up to [`BUSY_TIMEOUT`] before
//! failing with "database is locked". Claiming a job is one such transaction — select the
//! lowest eligible id, mark it running for this worker — so two workers never claim the same
//! job. Every call that a worker makes about a job it claimed (`heartbeat`, `save_checkpoint`,
//! `finish_job`, `fail_job`, `release_job`, `discard_checkpoint`) checks inside its
//! transaction that the job is still `running` with this worker's name and otherwise writes
//! nothing and returns `false`/`None`: the job was taken over after its heartbeat went stale.
//! Worker names must therefore be unique among live workers on one file; [`worker_id`] makes
//! such names.
//!
//! # Compatibility
//!
//! The schema version is `PRAGMA user_version`; [`SCHEMA_VERSION`] is the number of entries of
//! an append-only list of migrations, and opening an older store upgrades it in place, unless
//! this process cannot write it: then it is read in the schema it has, the columns of later
//! versions reading as NULL (a job's `results_version`: unknown). A store
//! written by a newer program is refused with [`StoreError::NewerSchema`] and not modified.
//! Files that are not SQLite databases ([`StoreError::NotADatabase`]), or SQLite databases of
//! another application (recognised by `PRAGMA application_id`, [`StoreError::NotAStore`]), are
//! refused before anything is written to them. Checkpoint blobs carry the caller's
//! `format_version` and a 64-bit FNV-1a checksum ([`fnv1a64`]) computed here; a blob whose
//! checksum does not match is reported as [`CheckpointStatus::Corrupt`] and discarded, never
//! handed out. The store does not know which engine formats are readable: a caller that cannot
//! decode a valid blob calls [`Store::discard_checkpoint`] and starts over.
//!
//! # Performance
//!
//! All statements go through `prepare_cached`. `synchronous = NORMAL` in WAL mode makes a
//! commit cost a WAL append, not an fsync; an application crash loses nothing committed, a
//! power loss may roll back the last few commits (a job then resumes from its previous
//! checkpoint). Claiming searches only the pending and running rows, through the index
//! `jobs(state, id)`, so done jobs cost it nothing. A checkpoint is written and read
//! whole, and its checksum costs one pass over the bytes (about 1 s/GB); claiming a job with a
//! large checkpoint holds the write lock for that read. SQLite limits one blob to 1 GB.
//! Statistics rows are `WITHOUT ROWID` tables keyed by job, so reading one job's series is a
//! range scan.

#![warn(missing_docs)]

mod checkpoints;
mod error;
mod ids;
mod jobs;
mod migrations;
mod results;
mod status;
mod sweeps;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use rusqlite::{Connection, OpenFlags, MAIN_DB};

pub use checkpoints::{fnv1a64, Checkpoint, CheckpointStatus, NewCheckpoint};
pub use error::{Result, StoreError};
pub use ids::{JobId, JobState, SweepId};
pub use jobs::{Claim, ClaimOrigin, JobRow};
pub use migrations::SCHEMA_VERSION;
pub use results::{Curve, JobResult, Scalar, ScalarRow, SeriesPoint};
pub use status::{StateCounts, Status, SweepStatus};
pub use sweeps::{AddedJobs, PlanOutcome, SweepRow};

/// How long a connection waits for another one's write lock before giving up.
pub const BUSY_TIMEOUT: Duration = Duration::from_secs(10);

/// WAL file size kept after a checkpoint of the WAL (bytes); large checkpoint blobs would
/// otherwise leave a WAL file as large as the largest burst of writes.
const JOURNAL_SIZE_LIMIT: i64 = 64 * 1024 * 1024;

/// A connection to one store file. See the crate documentation for the rules of concurrent use.
#[derive(Debug)]
pub struct Store {
    conn: Connection,
    path: PathBuf,
    /// The schema version of the file: [`SCHEMA_VERSION`] but for an older store read as it
    /// is (one this process cannot write).
    version: u32,
}

impl Store {
    /// Opens the store at `path`, creating the file if it is missing, and brings its schema
    /// up to [`SCHEMA_VERSION`] (a store SQLite opens read-only is read in its own schema).
    ///
    /// Sets WAL journal mode, `synchronous = NORMAL`, `foreign_keys = ON` and a busy timeout
    /// of [`BUSY_TIMEOUT`]. Refuses, without writing to the file, one that is not an SQLite
    /// database ([`StoreError::NotADatabase`]), a database of another application
    /// ([`StoreError::NotAStore`]) and a store of a newer schema
    /// ([`StoreError::NewerSchema`]).
    ///
    /// `path` is always a file's: SQLite's own names `:memory:` (a database in memory) and
    /// `file:…` (a URI) name files of those names here.
    pub fn open(path: impl AsRef<Path>) -> Result<Store> {
        let path = path.as_ref();
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE
            | OpenFlags::SQLITE_OPEN_CREATE
            | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn =
            Connection::open_with_flags(literal(path), flags).map_err(|e| open_error(path, e))?;
        Store::init_or_immutable(conn, path, true)
    }

    /// Opens the store at `path` like [`Store::open`], but only if it is one already: a
    /// missing file is an [`StoreError::Open`] error (it is not created), and an empty file or
    /// an SQLite database without tables is refused with [`StoreError::Uninitialised`],
    /// without writing to it. An older schema is still brought up to [`SCHEMA_VERSION`] where
    /// this process can write the file, and read as it is where it cannot.
    ///
    /// A store that this process cannot write, whose WAL index (`-shm`) does not exist and
    /// whose WAL holds nothing, is read as an immutable file: SQLite would otherwise create
    /// the index next to it, which a read-only directory does not allow (results shared in a
    /// directory others may only read), and which in a directory others may write would be
    /// left behind, owned by the reader, barring the owner's writes. Such a store is
    /// read-only ([`Store::is_read_only`]).
    pub fn open_existing(path: impl AsRef<Path>) -> Result<Store> {
        let path = path.as_ref();
        // As `Store::open`, without SQLITE_OPEN_CREATE.
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn =
            Connection::open_with_flags(literal(path), flags).map_err(|e| open_error(path, e))?;
        Store::init_or_immutable(conn, path, false)
    }

    /// [`Store::init`] of `conn`; when that fails on a store nobody can be writing
    /// ([`nothing_to_share`]), the store read as it is ([`Store::open_immutable`]), and the
    /// first error if that fails too.
    fn init_or_immutable(conn: Connection, path: &Path, create: bool) -> Result<Store> {
        // Read as it is at once when nobody can be writing it: a normal open by a process that
        // cannot write the file would still create the WAL and its index beside it (where the
        // directory lets it), owned by this process, and the store's owner could then no longer
        // open it for writing. The price: a writer that starts while such a read is under way
        // may change the file beneath it, which the read may then report as an error (it
        // writes nothing, and the next read sees the writer's index and reads normally).
        let tried = nothing_to_share(path);
        if tried {
            if let Ok(store) = Store::open_immutable(path) {
                return Ok(store);
            }
        }
        // A writer that closed meanwhile may have left it unshared: then once more, as is. So
        // too for a file this process may write in a directory it may not, where SQLite
        // cannot make the WAL index (`-shm`) a read needs: with none there, nobody is writing.
        match Store::init(conn, path.to_path_buf(), create) {
            Err(e)
                if !tried && (nothing_to_share(path) || (no_index_here(&e) && unshared(path))) =>
            {
                Store::open_immutable(path).map_err(|_| e)
            }
            other => other,
        }
    }

    /// Opens `path` read-only as a file nobody changes (`immutable=1`: no locks, no WAL index).
    fn open_immutable(path: &Path) -> Result<Store> {
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY
            | OpenFlags::SQLITE_OPEN_URI
            | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let uri = format!("file:{}?immutable=1", uri_path(path));
        let conn = Connection::open_with_flags(uri, flags).map_err(|e| open_error(path, e))?;
        Store::init(conn, path.to_path_buf(), false)
    }

    /// Opens a private, empty store in memory (for tests and dry runs).
    pub fn open_in_memory() -> Result<Store> {
        let path = PathBuf::from(":memory:");
        let conn = Connection::open_in_memory().map_err(|e| open_error(&path, e))?;
        Store::init(conn, path, true)
    }

    fn init(mut conn: Connection, path: PathBuf, create: bool) -> Result<Store> {
        let setup = |conn: &mut Connection| -> Result<u32> {
            conn.busy_timeout(BUSY_TIMEOUT)?;
            // Reading the header first detects a non-database before any pragma writes it.
            let found = migrations::check_identity(conn, &path)?;
            if !create && found != migrations::Found::Store {
                return Err(StoreError::Uninitialised {
                    path: path.clone(),
                    empty: found == migrations::Found::EmptyFile,
                });
            }
            // An immutable store keeps the journal mode it has; it cannot be written.
            if !conn.is_readonly(MAIN_DB)? {
                enable_wal(conn)?;
            }
            conn.pragma_update(None, "synchronous", "NORMAL")?;
            conn.pragma_update(None, "journal_size_limit", JOURNAL_SIZE_LIMIT)?;
            // Must be set outside a transaction, so before migrating.
            conn.pragma_update(None, "foreign_keys", true)?;
            // A store this process cannot write is read in the schema it has (its owner's
            // next open brings it up to date); the columns of later versions read as NULL.
            let version = if found == migrations::Found::Store && conn.is_readonly(MAIN_DB)? {
                migrations::check_as_it_is(conn, &path)?
            } else {
                migrations::migrate(conn, migrations::MIGRATIONS, &path)?;
                migrations::check_tables(conn, &path, SCHEMA_VERSION)?;
                SCHEMA_VERSION
            };
            conn.set_prepared_statement_cache_capacity(64);
            Ok(version)
        };
        match setup(&mut conn) {
            Ok(version) => Ok(Store {
                conn,
                path,
                version,
            }),
            Err(StoreError::Sqlite(e)) => Err(open_error(&path, e)),
            Err(e) => Err(e),
        }
    }

    /// The path this store was opened with (`:memory:` for [`Store::open_in_memory`]).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// How long a write waits for another connection's lock from now on ([`BUSY_TIMEOUT`]
    /// after the open), before it fails with "database is locked".
    pub fn set_busy_timeout(&self, wait: Duration) -> Result<()> {
        Ok(self.conn.busy_timeout(wait)?)
    }

    /// Whether SQLite opened the file read-only (it does so silently when the file is not
    /// writable): reads work, every write fails with "attempt to write a readonly database".
    pub fn is_read_only(&self) -> bool {
        self.conn.is_readonly(MAIN_DB).unwrap_or(false)
    }

    /// Checks every page of the file and every index against its table with `PRAGMA
    /// integrity_check` (an index that lost a row would let a second job take the hash, the
    /// identity, of one it no longer finds), every reference to a job or a sweep with `PRAGMA
    /// foreign_key_check`, and every value against the type its column holds (text where a
    /// number belongs, a negative standard error…), without writing: a problem is a
    /// [`StoreError::Damaged`] naming the first one. Reads the whole file, so it takes about
    /// as long as reading the file from disk (the page cache makes repeats cheap): 0.04 s for
    /// a store of 84 done jobs with their series and curves (15 MB), 0.4 s for one of 10^5
    /// planned jobs (54 MB), where `quick_check` (pages only) took 0.03 s and 0.2 s.
    pub fn check_integrity(&self) -> Result<()> {
        let rows = || -> rusqlite::Result<Vec<String>> {
            let mut stmt = self.conn.prepare("PRAGMA integrity_check")?;
            let rows = stmt.query_map([], |r| r.get::<_, String>(0))?;
            rows.collect()
        };
        let damaged = |reason: String| StoreError::Damaged {
            path: self.path.clone(),
            reason,
        };
        match rows() {
            Ok(rows) if rows.len() == 1 && rows[0] == "ok" => {
                self.check_references().map_err(|e| match e {
                    StoreError::Sqlite(e) => open_error(&self.path, e),
                    other => other,
                })?;
                migrations::check_values(&self.conn, &self.path)
            }
            Ok(rows) => {
                // The problems, one a line; the first row starts "*** in database main ***".
                let problems: Vec<&str> = rows
                    .iter()
                    .flat_map(|row| row.lines())
                    .map(str::trim)
                    .filter(|line| !line.is_empty() && !line.starts_with("***"))
                    .collect();
                Err(damaged(match problems.as_slice() {
                    [] => "integrity check failed".to_string(),
                    [one] => one.to_string(),
                    [first, rest @ ..] => format!("{first} (and {} more problems)", rest.len()),
                }))
            }
            Err(e)
                if matches!(
                    e.sqlite_error_code(),
                    Some(rusqlite::ErrorCode::DatabaseCorrupt | rusqlite::ErrorCode::NotADatabase)
                ) =>
            {
                Err(damaged(error::sqlite_message(&e)))
            }
            Err(e) => Err(open_error(&self.path, e)),
        }
    }

    /// `PRAGMA foreign_key_check`: a row that names a job or a sweep the store does not hold
    /// (written with the references unchecked, or left by a damaged page) is
    /// [`StoreError::Damaged`], naming the table and the one it refers to.
    fn check_references(&self) -> Result<()> {
        let mut stmt = self.conn.prepare("PRAGMA foreign_key_check")?;
        let mut rows =
            stmt.query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, String>(2)?)))?;
        let Some((table, parent)) = rows.next().transpose()? else {
            return Ok(());
        };
        let more = rows.count();
        let reason =
            format!("a row of {table} refers to a row of {parent} that the store does not hold");
        Err(StoreError::Damaged {
            path: self.path.clone(),
            reason: if more == 0 {
                reason
            } else {
                format!("{reason} (and {more} more such rows)")
            },
        })
    }
}

/// Whether `path` is a store file this process cannot write, with no WAL index beside it and
/// nothing in its WAL: then nobody is writing it, and it may be read as immutable.
fn nothing_to_share(path: &Path) -> bool {
    // Opening for writing (no truncation, no creation) changes nothing in the file.
    let writable = std::fs::OpenOptions::new().write(true).open(path).is_ok();
    unshared(path) && !writable
}

/// Whether `path` is a file with no WAL index beside it and nothing in its WAL: nobody has it
/// open.
fn unshared(path: &Path) -> bool {
    let beside = |suffix: &str| {
        let mut p = path.as_os_str().to_owned();
        p.push(suffix);
        PathBuf::from(p)
    };
    let wal_empty = std::fs::metadata(beside("-wal")).map_or(true, |m| m.len() == 0);
    path.is_file() && !beside("-shm").exists() && wal_empty
}

/// Whether opening failed as it does where SQLite may not create the files beside the store
/// (its WAL and WAL index): the directory is not this process's to write.
fn no_index_here(e: &StoreError) -> bool {
    let StoreError::Open { cause, .. } = e else {
        return false;
    };
    matches!(
        cause.sqlite_error_code(),
        Some(rusqlite::ErrorCode::ReadOnly | rusqlite::ErrorCode::CannotOpen)
    )
}

/// `path` as the path of an SQLite URI: `%`, `?` and `#` escaped, a relative one from `./`,
/// an absolute one after an empty authority (`//`), so that a path that starts with `//`
/// is not read as naming a host.
fn uri_path(path: &Path) -> String {
    let mut out = if path.is_absolute() {
        "//".to_string()
    } else {
        String::new()
    };
    for c in literal(path).to_string_lossy().chars() {
        match c {
            '%' => out.push_str("%25"),
            '?' => out.push_str("%3f"),
            '#' => out.push_str("%23"),
            c => out.push(c),
        }
    }
    out
}

/// `path` as SQLite is to take it: the file of that name. A relative path is written from
/// `./`, since SQLite gives two names of its own a meaning (`:memory:`, a database in
/// memory, and `file:…`, a URI where URIs are allowed, which `Store::open` does not allow):
/// `--db :memory:` would otherwise plan into memory, say so and keep nothing.
fn literal(path: &Path) -> PathBuf {
    if path.is_relative() {
        Path::new(".").join(path)
    } else {
        path.to_path_buf()
    }
}

/// Switches the file to WAL mode unless it is already (or is in memory).
///
/// Changing the journal mode needs an exclusive lock, and SQLite reports `SQLITE_BUSY` at
/// once instead of calling the busy handler when another connection holds any lock — which
/// happens when several processes open a new file together. So retry until [`BUSY_TIMEOUT`].
fn enable_wal(conn: &Connection) -> rusqlite::Result<()> {
    let mode: String = conn.pragma_query_value(None, "journal_mode", |row| row.get(0))?;
    if mode.eq_ignore_ascii_case("wal") || mode.eq_ignore_ascii_case("memory") {
        return Ok(());
    }
    let deadline = Instant::now() + BUSY_TIMEOUT;
    loop {
        match conn
            .pragma_update_and_check(None, "journal_mode", "WAL", |row| row.get::<_, String>(0))
        {
            Ok(_) => return Ok(()),
            Err(e)
                if e.sqlite_error_code() == Some(rusqlite::ErrorCode::DatabaseBusy)
                    && Instant::now() < deadline =>
            {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => return Err(e),
        }
    }
}

/// Classifies an error met while opening: "not a database" gets its own variant.
fn open_error(path: &Path, e: rusqlite::Error) -> StoreError {
    if e.sqlite_error_code() == Some(rusqlite::ErrorCode::NotADatabase) {
        StoreError::NotADatabase {
            path: path.to_path_buf(),
        }
    } else {
        StoreError::Open {
            path: path.to_path_buf(),
            cause: e,
        }
    }
}

/// A worker name unique among live workers: process id, process start time and `index`,
/// e.g. `"p4242-18f3a2b1c0d-w1"`.
pub fn worker_id(index: usize) -> String {
    static START: OnceLock<u128> = OnceLock::new();
    let start = START.get_or_init(|| {
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_micros())
    });
    format!("p{}-{start:x}-w{index}", std::process::id())
}

/// Wall-clock time in unix seconds, used for the informational timestamps (`created_at`,
/// `saved_at`, `finished_at`). Scheduling times (heartbeats) always come from the caller.
pub(crate) fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Checks that `text` is one well-formed JSON value.
pub(crate) fn check_json(what: impl FnOnce() -> String, text: &str) -> Result<()> {
    serde_json::from_str::<serde::de::IgnoredAny>(text)
        .map(|_| ())
        .map_err(|source| StoreError::InvalidJson {
            what: what(),
            source,
        })
}

/// Checks that `value` is finite and not negative.
pub(crate) fn check_amount(what: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(StoreError::Invalid {
            what,
            reason: format!("must be a finite number >= 0, got {value}"),
        })
    }
}

/// Checks that `value` is not empty.
pub(crate) fn check_nonempty(what: &'static str, value: &str) -> Result<()> {
    if value.is_empty() {
        Err(StoreError::Invalid {
            what,
            reason: "must not be empty".to_string(),
        })
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worker_ids_differ_by_index_and_name_the_process() {
        let a = worker_id(0);
        let b = worker_id(1);
        assert_ne!(a, b);
        assert!(a.starts_with(&format!("p{}-", std::process::id())), "{a}");
        assert_eq!(a, worker_id(0), "stable within a process");
    }

    #[test]
    fn in_memory_store_has_foreign_keys_on() {
        let store = Store::open_in_memory().unwrap();
        let on: bool = store
            .conn
            .pragma_query_value(None, "foreign_keys", |r| r.get(0))
            .unwrap();
        assert!(on);
        assert_eq!(store.path(), Path::new(":memory:"));
    }

    #[test]
    fn a_file_store_has_every_pragma_set() {
        let dir =
            std::env::temp_dir().join(format!("granular-store-pragmas-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("sweep.db");
        let store = Store::open(&path).unwrap();
        let int = |name: &str| -> i64 {
            store
                .conn
                .pragma_query_value(None, name, |r| r.get(0))
                .unwrap()
        };
        assert_eq!(int("foreign_keys"), 1);
        assert_eq!(int("synchronous"), 1, "NORMAL");
        assert_eq!(int("journal_size_limit"), JOURNAL_SIZE_LIMIT);
        assert_eq!(int("busy_timeout"), BUSY_TIMEOUT.as_millis() as i64);
        let mode: String = store
            .conn
            .pragma_query_value(None, "journal_mode", |r| r.get(0))
            .unwrap();
        assert_eq!(mode, "wal");
        drop(store);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn open_existing_refuses_what_is_not_a_store_yet_and_leaves_it_alone() {
        let dir =
            std::env::temp_dir().join(format!("granular-store-existing-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.db");
        assert!(matches!(
            Store::open_existing(&missing),
            Err(StoreError::Open { .. })
        ));
        assert!(!missing.exists(), "not created");

        let empty = dir.join("empty.db");
        std::fs::write(&empty, b"").unwrap();
        let err = Store::open_existing(&empty).unwrap_err();
        assert!(
            matches!(err, StoreError::Uninitialised { empty: true, .. }),
            "{err:?}"
        );
        assert!(
            err.to_string()
                .ends_with("empty.db: not a sweep store (empty file)"),
            "{err}"
        );
        assert_eq!(std::fs::read(&empty).unwrap(), b"");

        let store = Store::open(&empty).unwrap();
        assert!(!store.is_read_only());
        store.check_integrity().unwrap();
        drop(store);
        let store = Store::open_existing(&empty).unwrap();
        store.check_integrity().unwrap();
        drop(store);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The immutable reading of a store that no one can be writing (a read-only file in a
    /// read-only directory, which the tests, run by any user, cannot make): its data read,
    /// every write refused, the file's bytes kept, whatever characters its path holds.
    #[test]
    fn an_immutable_store_reads_and_refuses_writes() {
        let dir =
            std::env::temp_dir().join(format!("granular-store-immutable-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("odd %23 name?#.db");
        {
            let mut store = Store::open(&path).unwrap();
            store.add_sweep("fig6", "{}").unwrap();
        }
        let bytes = std::fs::read(&path).unwrap();
        assert!(!nothing_to_share(&path), "writable by this process");
        let mut store = Store::open_immutable(&path).unwrap();
        assert!(store.is_read_only());
        assert!(store.sweep("fig6").unwrap().is_some());
        assert!(store.add_sweep("fig7", "{}").is_err());
        drop(store);
        // The same file through a path that starts with `//` (no host in its URI).
        let doubled = PathBuf::from(format!("/{}", path.display()));
        let store = Store::open_immutable(&doubled).unwrap();
        assert!(store.sweep("fig6").unwrap().is_some());
        drop(store);
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
        let wal = dir.join("odd %23 name?#.db-wal");
        assert!(std::fs::metadata(&wal).map_or(true, |m| m.len() == 0));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A store of schema 1, which kept no results version: read as it is (immutable, as a
    /// store nobody can write), its done job reads with no version; opened for writing, it is
    /// brought up to date keeping its results, and then its old results can be put back.
    #[test]
    fn a_store_of_schema_1_reads_without_results_versions_and_is_upgraded_when_written() {
        let dir = std::env::temp_dir().join(format!("granular-store-v1-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("v1.db");
        {
            let mut conn = Connection::open(&path).unwrap();
            conn.pragma_update(None, "foreign_keys", true).unwrap();
            migrations::migrate(&mut conn, &migrations::MIGRATIONS[..1], &path).unwrap();
            conn.execute_batch(
                "INSERT INTO jobs (hash, scene, state, attempts, created_at, finished_at, progress)
                     VALUES ('h', '{}', 'done', 1, 0, 1, 100);
                 INSERT INTO scalars VALUES (1, 'T', 2.5, 0.1, 20, 100, 1);",
            )
            .unwrap();
        }
        let store = Store::open_immutable(&path).unwrap();
        assert_eq!(store.version, 1);
        let job = store.job_by_hash("h").unwrap().unwrap();
        assert_eq!((job.state, job.results_version), (JobState::Done, None));
        assert_eq!(store.jobs(None).unwrap(), vec![job.clone()]);
        assert_eq!(store.job_scalars(job.id).unwrap()[0].mean, 2.5);
        drop(store);

        let mut store = Store::open(&path).unwrap();
        assert_eq!(store.version, SCHEMA_VERSION);
        let version: i64 = store
            .conn
            .pragma_query_value(None, "user_version", |r| r.get(0))
            .unwrap();
        assert_eq!(version, i64::from(SCHEMA_VERSION));
        assert_eq!(store.job(job.id).unwrap().unwrap(), job, "kept as it was");
        assert_eq!(store.job_scalars(job.id).unwrap().len(), 1);
        store.check_integrity().unwrap();
        assert_eq!(store.requeue_older_results(None, 1).unwrap(), vec![job.id]);
        assert!(store.job_scalars(job.id).unwrap().is_empty());
        drop(store);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// SQLite's own names are files' names in a URI too, and an absolute path has an empty
    /// authority.
    #[test]
    fn uri_paths_name_files() {
        assert_eq!(uri_path(Path::new(":memory:")), "./:memory:");
        assert_eq!(uri_path(Path::new("file:x.db")), "./file:x.db");
        assert_eq!(uri_path(Path::new("/a/b?#%.db")), "///a/b%3f%23%25.db");
        assert_eq!(uri_path(Path::new("//a/b.db")), "////a/b.db");
    }

    #[test]
    fn check_json_names_what_was_wrong() {
        let err = check_json(|| "scene of job abc".into(), "{\"e\": ").unwrap_err();
        assert!(err.to_string().contains("scene of job abc"), "{err}");
        check_json(|| unreachable!(), "{\"e\": [1, 2.5, \"inf\"]}").unwrap();
        assert!(check_amount("wall_s", f64::NAN).is_err());
        assert!(check_amount("wall_s", -1.0).is_err());
        check_amount("wall_s", 0.0).unwrap();
    }
}
