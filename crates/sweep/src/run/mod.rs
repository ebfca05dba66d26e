//! `sweep run`: see `command.rs`.

mod command;
mod coordinator;
mod handle;

pub use command::{check, run};
