//! Opening the store of `--db`, with the refusals of the store (not a database, another
//! application's database, a newer schema, an empty file where a store must exist, a damaged
//! store) turned into usage errors: one line naming the file, exit 2, the file untouched.
//!
//! Every command also refuses a store with corrupt pages, an index that disagrees with its
//! table, or a reference to a job that is not there (`PRAGMA integrity_check` and
//! `foreign_key_check`, which read every page once: a reading command would otherwise answer
//! from what it can still read, a query over a damaged `jobs` table with "0 done jobs", and a
//! plan would add a second job of a hash the damaged index no longer finds); a store stays
//! small, since the checkpoints of finished jobs are deleted. The commands that write
//! (`plan`, `run`) also refuse a store they cannot write to; the others read it. An SQLite
//! error met later is named with the file by `main` ([`store_failure`]).

use std::path::Path;

use anyhow::Result;
use granular_store::{Store, StoreError};

use crate::error::UsageError;
use crate::scene::{parse_stored, scene_hash};

/// Refuses a `--db` that names a directory (SQLite would say only "unable to open database
/// file").
fn not_a_directory(path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(UsageError(format!(
            "{}: is a directory, not a store file",
            path.display()
        ))
        .into());
    }
    Ok(())
}

/// Opens the store, creating it if missing or empty (`sweep plan`), for writing.
pub fn open_or_create(path: &Path) -> Result<Store> {
    not_a_directory(path)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        let why = match std::fs::metadata(dir) {
            Ok(m) if m.is_dir() => None,
            Ok(_) => Some(format!("{} is not a directory", dir.display())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                Some(format!("no directory {}", dir.display()))
            }
            // Unreadable: SQLite's own error says more.
            Err(_) => None,
        };
        if let Some(why) = why {
            return Err(UsageError(format!(
                "{}: cannot create the store: {why}",
                path.display()
            ))
            .into());
        }
    }
    let store = sound(Store::open(path).map_err(classify)?)?;
    refuse_read_only(&store)?;
    Ok(store)
}

/// Opens an existing store; a missing or empty file, or an SQLite database without tables, is
/// a usage error rather than a new empty store (and is left as it was).
pub fn open_existing(path: &Path) -> Result<Store> {
    not_a_directory(path)?;
    if !path.exists() {
        return Err(UsageError(format!(
            "{}: no such store; plan a sweep first (sweep plan GRID.json --db {})",
            path.display(),
            path.display()
        ))
        .into());
    }
    sound(Store::open_existing(path).map_err(classify)?)
}

/// [`open_existing`] for a command that writes (`sweep run`).
pub fn open_existing_for_writing(path: &Path) -> Result<Store> {
    let store = open_existing(path)?;
    refuse_read_only(&store)?;
    Ok(store)
}

/// An error of an SQLite call made after the store was opened, as `main` prints it: the file
/// named, SQLite's message in one line, and whether the file is at fault (corrupt: bad input,
/// exit 2) rather than the run (a locked database, a full disk: exit 1).
pub fn store_failure(path: &Path, e: &anyhow::Error) -> Option<(String, bool)> {
    let store = e.chain().find_map(|c| c.downcast_ref::<StoreError>())?;
    let said = store.sqlite_message()?;
    Some((
        format!("{}: {said}", path.display()),
        store.is_corrupt_file(),
    ))
}

/// Refuses, for a command that writes, a store that SQLite opened read-only (every write
/// would fail).
fn refuse_read_only(store: &Store) -> Result<()> {
    if store.is_read_only() {
        return Err(UsageError(format!(
            "{}: store is read-only (this process cannot write to it, or to its directory; \
             file left untouched)",
            store.path().display()
        ))
        .into());
    }
    Ok(())
}

/// Refuses a store with corrupt pages or values, or with a job whose scene is not the one
/// its hash names (the hash is the job's identity: a scene edited in the file would run, and
/// be reported, under the identity of another) or is not a valid scene.
fn sound(store: Store) -> Result<Store> {
    store.check_integrity().map_err(classify)?;
    for job in store.jobs(None)? {
        let wrong = if scene_hash(&job.scene) != job.hash {
            Some("is not the scene its hash names".to_string())
        } else {
            parse_stored(&job.scene).err()
        };
        if let Some(why) = wrong {
            return Err(UsageError(first_line(&format!(
                "{}: damaged sweep store: the scene of job {} {why} (file left untouched)",
                store.path().display(),
                job.id
            )))
            .into());
        }
    }
    Ok(store)
}

/// A store error of a `--sweep NAME` query: an unknown name is a usage error listing the
/// sweeps the store has.
pub fn sweep_error(store: &Store, e: StoreError) -> anyhow::Error {
    match e {
        StoreError::UnknownSweep(name) => {
            let names: Vec<String> = match store.sweeps() {
                Ok(list) => list.into_iter().map(|s| s.name).collect(),
                Err(e) => return e.into(),
            };
            UsageError::flag(
                "sweep",
                format!("no sweep named \"{name}\" (known: {})", names.join(", ")),
            )
            .into()
        }
        other => other.into(),
    }
}

/// A refusal of the file becomes a usage error of one line; what SQLite said is cut to its
/// first line (it may quote a whole statement).
fn classify(e: StoreError) -> anyhow::Error {
    let message = match e {
        StoreError::Uninitialised { ref path, .. } => format!(
            "{e}; plan a sweep first (sweep plan GRID.json --db {})",
            path.display()
        ),
        StoreError::NotADatabase { .. }
        | StoreError::NotAStore { .. }
        | StoreError::NewerSchema { .. }
        | StoreError::Damaged { .. } => e.to_string(),
        // Another program holding the store's lock past the busy timeout is not bad input:
        // the same store opens once it lets go (exit 1, as for a lock met later).
        StoreError::Open { .. } if e.is_locked() => return e.into(),
        StoreError::Open { .. } => {
            let cause = e.sqlite_message().unwrap_or_default();
            format!("{e}: {cause}")
        }
        other => return other.into(),
    };
    UsageError(first_line(&message)).into()
}

/// The first line of `text` (a message must never spill onto more lines).
fn first_line(text: &str) -> String {
    text.lines()
        .next()
        .unwrap_or_default()
        .trim_end()
        .to_string()
}
