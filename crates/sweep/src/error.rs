//! Errors of bad input: one line naming the flag or field and its value, exit status 2.

use granular_engine::SceneError;

/// Input the user must fix (a flag, a grid file, a store file).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

impl UsageError {
    /// A bad scene from flags: the message names the flag.
    pub fn scene(e: SceneError) -> Self {
        match &e {
            SceneError::OutOfRange {
                field,
                value,
                expected,
            } => UsageError(format!(
                "invalid value '{value}' for --{}: expected {expected}",
                // The scene's `targets` are given one `--target` at a time.
                if *field == "targets" {
                    "target".to_string()
                } else {
                    field.replace('_', "-")
                }
            )),
            _ => UsageError(e.to_string()),
        }
    }

    /// A bad value of one flag.
    pub fn flag(flag: &str, e: impl std::fmt::Display) -> Self {
        UsageError(format!("--{flag}: {e}"))
    }
}
