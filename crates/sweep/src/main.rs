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

use clap::error::ErrorKind;
use clap::Parser;

use crate::args::{Cli, Command};
use crate::error::UsageError;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return parse_error(&e),
    };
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
            // An SQLite error met after the store was opened: named with the file, in one
            // line; a corrupt file is bad input.
            if let Some((said, corrupt)) = db_of(&cli.command)
                .filter(|_| e.downcast_ref::<UsageError>().is_none())
                .and_then(|path| db::store_failure(path, &e))
            {
                eprintln!("error: {said}");
                return ExitCode::from(if corrupt { 2 } else { 1 });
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

/// The store file of a command, if it has one.
fn db_of(command: &Command) -> Option<&std::path::Path> {
    let db = match command {
        Command::Sim(_) | Command::Bench(_) => return None,
        Command::Plan(a) => &a.db,
        Command::Run(a) => &a.db,
        Command::Status(a) => &a.db,
        Command::Query(a) => &a.db,
        Command::Plot(a) => &a.db,
        Command::Export(a) => &a.db,
        Command::Demo(a) => &a.db,
    };
    Some(&db.db)
}

/// A flag the parser refused, said in one line (exit status 2), like every other bad input:
/// clap's message without its usage block and tips, the missing arguments joined onto it.
/// Help and version are printed whole (and the help when no command is given, exit 2).
fn parse_error(e: &clap::Error) -> ExitCode {
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        // `sweep` alone: the help, as an error.
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            return ExitCode::from(2);
        }
        _ => {}
    }
    eprintln!("{}", one_line(&e.to_string()));
    ExitCode::from(2)
}

/// The lines of a clap message before its usage block, without tips, joined by spaces.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty() && !l.starts_with("tip:"))
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::one_line;

    #[test]
    fn parser_messages_become_one_line() {
        let missing = "error: the following required arguments were not provided:\n  --by <PARAM>\n\nUsage: sweep query --by <PARAM> <STAT>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line(missing),
            "error: the following required arguments were not provided: --by <PARAM>"
        );
        let tip = "error: unexpected argument '-x' found\n\n  tip: to pass '-x' as a value, use '-- -x'\n\nUsage: sweep run [OPTIONS]\n";
        assert_eq!(one_line(tip), "error: unexpected argument '-x' found");
    }
}
