//! Opening the store of `--db`, with the refusals of the store (not a database, another
//! application's database, a newer schema) turned into usage errors: one line, exit 2, the
//! file untouched.

use std::path::Path;

use anyhow::Result;
use granular_store::{Store, StoreError};

use crate::error::UsageError;

/// Opens the store, creating it if missing (`sweep plan`).
pub fn open_or_create(path: &Path) -> Result<Store> {
    Store::open(path).map_err(classify)
}

/// Opens an existing store; a missing file is a usage error rather than a new empty store.
pub fn open_existing(path: &Path) -> Result<Store> {
    if !path.exists() {
        return Err(UsageError(format!(
            "{}: no such store; plan a sweep first (sweep plan GRID.json --db {})",
            path.display(),
            path.display()
        ))
        .into());
    }
    Store::open(path).map_err(classify)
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

fn classify(e: StoreError) -> anyhow::Error {
    match e {
        StoreError::NotADatabase { .. }
        | StoreError::NotAStore { .. }
        | StoreError::NewerSchema { .. } => UsageError(e.to_string()).into(),
        StoreError::Open { ref cause, .. } => UsageError(format!("{e}: {cause}")).into(),
        other => other.into(),
    }
}
