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

    /// The file is empty, or an SQLite database without any table: not a store yet. Only
    /// [`crate::Store::open_existing`] refuses it ([`crate::Store::open`] makes it a store). It
    /// was not modified.
    #[error(
        "{}: not a sweep store ({})",
        path.display(),
        if *empty { "empty file" } else { "an SQLite database without tables" }
    )]
    Uninitialised {
        /// The file.
        path: PathBuf,
        /// Whether the file has no bytes at all (else it is a database without tables).
        empty: bool,
    },

    /// The file is a sweep store, but a damaged one: its schema does not match its version
    /// (an interrupted setup, a tampered file) or [`crate::Store::check_integrity`] found
    /// corrupt pages. It was not modified.
    #[error("{}: damaged sweep store: {reason} (file left untouched)", path.display())]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What is wrong, one line.
        reason: String,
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

impl StoreError {
    /// What SQLite said, in one line, for the errors that wrap an SQLite error ([`Open`] and
    /// [`Sqlite`]): without the text of the statement it refused nor anything after the first
    /// line. `None` for the other variants.
    ///
    /// [`Open`]: StoreError::Open
    /// [`Sqlite`]: StoreError::Sqlite
    pub fn sqlite_message(&self) -> Option<String> {
        match self {
            StoreError::Open { cause, .. } | StoreError::Sqlite(cause) => {
                Some(sqlite_message(cause))
            }
            _ => None,
        }
    }

    /// SQLite's error code, for the errors that wrap an SQLite error.
    fn sqlite_code(&self) -> Option<rusqlite::ErrorCode> {
        match self {
            StoreError::Open { cause, .. } | StoreError::Sqlite(cause) => cause.sqlite_error_code(),
            _ => None,
        }
    }

    /// Whether another connection held the store's lock past the busy timeout, for the
    /// errors that wrap an SQLite error: the run is at fault (it may try again), not the file.
    pub fn is_locked(&self) -> bool {
        matches!(
            self.sqlite_code(),
            Some(rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked)
        )
    }

    /// Whether SQLite found the file corrupt (or no database at all), for the errors that wrap
    /// an SQLite error: the file is at fault rather than the run.
    pub fn is_corrupt_file(&self) -> bool {
        let text_not_utf8 = match self {
            StoreError::Open { cause, .. } | StoreError::Sqlite(cause) => not_utf8(cause),
            _ => false,
        };
        text_not_utf8
            || matches!(
                self.sqlite_code(),
                Some(rusqlite::ErrorCode::DatabaseCorrupt | rusqlite::ErrorCode::NotADatabase)
            )
    }
}

/// Whether a value read as text is not UTF-8: bytes the store never writes, so a damaged file
/// (a flipped bit) or another program's write.
fn not_utf8(e: &rusqlite::Error) -> bool {
    matches!(
        e,
        rusqlite::Error::Utf8Error(..)
            | rusqlite::Error::FromSqlConversionFailure(_, rusqlite::types::Type::Text, _)
    )
}

/// The first line of what SQLite said, without the SQL of a statement it refused.
pub(crate) fn sqlite_message(e: &rusqlite::Error) -> String {
    if not_utf8(e) {
        return "damaged sweep store: a text value is not UTF-8 (file left untouched)".to_string();
    }
    let text = match e {
        rusqlite::Error::SqliteFailure(_, Some(msg))
        | rusqlite::Error::SqlInputError { msg, .. } => msg.clone(),
        other => other.to_string(),
    };
    text.lines()
        .map(str::trim)
        .find(|line| !line.is_empty())
        .unwrap_or("unknown SQLite error")
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sqlite_messages_are_one_line_without_sql() {
        let conn = rusqlite::Connection::open_in_memory().unwrap();
        conn.execute_batch("CREATE TABLE t (x INTEGER);").unwrap();
        let e = conn
            .execute_batch("\n-- a comment\nCREATE TABLE t (\n    y INTEGER\n);\n")
            .unwrap_err();
        assert_eq!(sqlite_message(&e), "table t already exists");
        let err = StoreError::Open {
            path: PathBuf::from("x.db"),
            cause: e,
        };
        assert_eq!(
            err.sqlite_message().as_deref(),
            Some("table t already exists")
        );
        assert_eq!(StoreError::UnknownSweep("a".into()).sqlite_message(), None);
    }
}
