//! `sweep demo`: the first thing to try, `sweep plan sweeps/quick.json`, `sweep run` and
//! `sweep query lambda --by mu` in one command. The quick grid is built into the program, so
//! the demo runs from any directory.

use std::io::Write;
use std::process::ExitCode;

use anyhow::Result;

use crate::args::{DbArgs, DemoArgs, QueryArgs, QueryFormat, RunArgs};
use crate::{plan, query, run};

/// `sweeps/quick.json`.
const QUICK: &str = include_str!("../../../sweeps/quick.json");

/// `sweep demo`.
pub fn run(args: &DemoArgs) -> Result<ExitCode> {
    let (text, planned) = match &args.grid {
        Some(path) => plan::read(path)?,
        None => (
            QUICK.to_string(),
            plan::parse("sweeps/quick.json (built in)", QUICK)?,
        ),
    };
    let db = || DbArgs {
        db: args.db.db.clone(),
    };
    let run_args = RunArgs {
        db: db(),
        workers: Some(args.workers),
        checkpoint_every: 30.0,
        stale_after: 60.0,
        max_attempts: 3,
        redo_older: false,
        // The quick sweep alone, whatever else the store holds.
        sweep: Some(planned.name.clone()),
    };
    // A bad flag writes nothing: checked before the plan goes into the store.
    run::check(&run_args)?;
    plan::store(&text, &planned, &args.db.db)?;
    let ran = run::run(&run_args)?;
    if ran != ExitCode::SUCCESS {
        return Ok(ran);
    }
    writeln!(std::io::stdout())?;
    query::run(&QueryArgs {
        stat: "lambda".to_string(),
        by: "mu".to_string(),
        filters: Vec::new(),
        sweep: Some(planned.name.clone()),
        format: QueryFormat::Table,
        db: db(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_quick_grid_plans() {
        let plan = plan::parse("quick", QUICK).unwrap();
        assert_eq!(plan.name, "quick");
        assert_eq!(plan.jobs.len(), 8);
        assert!(plan.jobs.iter().any(|j| j.scene.mu.is_infinite()));
    }
}
