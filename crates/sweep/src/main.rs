//! `sweep`: plan, run and query parameter sweeps of sheared granular gases.
//!
//! Exit status: 0 on success (also after a clean Ctrl-C stop of `sweep run`), 1 on failure
//! (including jobs that failed for good), 2 for bad input (flags, grid files, store files),
//! 130 when a second Ctrl-C made `sweep run` quit at once.

/// Large engine arrays (N = 10^5 and more) take many TLB entries with 4 KiB pages; mimalloc
/// asks for transparent huge pages on them (docs/performance.md: +30% at N = 250 000).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod args;
mod bench;
mod cost;
mod db;
mod demo;
mod error;
mod export;
mod grid;
mod outcome;
mod plan;
mod plot;
mod progress;
mod query;
mod run;
mod scene;
mod signals;
mod sim;
mod status;
mod table;
mod worker;

use std::process::ExitCode;

use clap::Parser;

use crate::args::{Cli, Command};
use crate::error::UsageError;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Sim(a) => sim::run(a).map(|()| ExitCode::SUCCESS),
        Command::Bench(a) => bench::run(a).map(|()| ExitCode::SUCCESS),
        Command::Plan(a) => plan::run(a),
        Command::Run(a) => run::run(a),
        Command::Status(a) => status::run(a),
        Command::Query(a) => query::run(a),
        Command::Plot(a) => plot::run(a),
        Command::Export(a) => export::run(a),
        Command::Demo(a) => demo::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            if let Some(ioe) = e.downcast_ref::<std::io::Error>() {
                if ioe.kind() == std::io::ErrorKind::BrokenPipe {
                    return ExitCode::SUCCESS;
                }
            }
            eprintln!("error: {e:#}");
            if e.downcast_ref::<UsageError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
