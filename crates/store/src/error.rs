//! The store's error type.
//!
//! Messages are one line and name the file for errors about the file itself. Underlying
//! errors are exposed through [`std::error::Error::source`], not repeated in the message, so
//! print the whole chain (`{:#}` with anyhow) to see them.

use std::path::PathBuf;

use crate::SweepId;

/// `Result` with [`StoreError`].
pub type Result<T, E = StoreError> = std::result::Result<T, E>;

/// Everything that can go wrong in the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The file exists but is not an SQLite database (for example a text file). It was not
    /// modified.
    #[error("{}: not an SQLite database (file left untouched)", path.display())]
    NotADatabase {
        /// The file.
        path: PathBuf,
    },

    /// The file is an SQLite database, but of some other application. It was not modified.
    #[error(
        "{}: an SQLite database but not a sweep store (application_id {application_id:#x}, \
         user_version {user_version}, {tables} schema objects; file left untouched)",
        path.display()
    )]
    NotAStore {
        /// The file.
        path: PathBuf,
        /// Its `PRAGMA application_id`.
        application_id: i32,
        /// Its `PRAGMA user_version`.
        user_version: i64,
        /// How many entries its `sqlite_master` has.
        tables: i64,
    },

    /// The store was written by a newer program with a schema this one does not know. It was
    /// not modified.
    #[error(
        "{}: store schema version {found} is newer than the newest this program knows \
         ({supported}); use a newer version of the program",
        path.display()
    )]
    NewerSchema {
        /// The file.
        path: PathBuf,
        /// Its `PRAGMA user_version`.
        found: i64,
        /// [`crate::SCHEMA_VERSION`].
        supported: i64,
    },

    /// The file could not be opened or set up (missing directory, permissions, corruption…).
    #[error("{}: cannot open store", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// What SQLite said.
        #[source]
        cause: rusqlite::Error,
    },

    /// No sweep has this name.
    #[error("no sweep named {0:?} in the store")]
    UnknownSweep(String),

    /// No sweep has this id.
    #[error("no sweep with id {0} in the store")]
    UnknownSweepId(SweepId),

    /// A job with this hash exists with a different scene: the hash is not the identity of
    /// the canonical scene (a hash collision or a non-canonical serialisation).
    #[error("job hash {hash} is already stored with a different scene")]
    HashConflict {
        /// The hash.
        hash: String,
    },

    /// A text that must be JSON is not.
    #[error("invalid JSON in {what}")]
    InvalidJson {
        /// Which text, e.g. `scene of job 3f2a…`.
        what: String,
        /// The parse error, with line and column.
        #[source]
        source: serde_json::Error,
    },

    /// An argument is out of range (a negative or non-finite time, an empty name…).
    #[error("invalid {what}: {reason}")]
    Invalid {
        /// Which argument.
        what: &'static str,
        /// What is wrong with it.
        reason: String,
    },

    /// Any other SQLite error ("database is locked" after the busy timeout, disk full…).
    #[error(transparent)]
    Sqlite(#[from] rusqlite::Error),
}
