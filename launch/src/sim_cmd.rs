//! `tether sim SCENARIO [--seed N] [--events FILE.jsonl] [--svg FILE.svg] [--html FILE.html]
//! [--policy P]`: one mission in-process.

use crate::cli::SimArgs;
use crate::drawn::Drawn;
use crate::engine::run_mission;
use crate::events_out::JsonlSink;
use crate::exit::{CliError, EXIT_FAILURE, EXIT_OK};
use crate::input::load_with_faults;
use std::time::Instant;
use world_sim::{MissionStatus, NullSink, Scenario, Summary, SummaryLine};

pub fn run(args: &SimArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let scenario = load_with_faults(
        &args.scenario,
        args.seed,
        crate::input::mission_flags!(args),
    )?;
    for w in scenario.bound_warnings() {
        eprintln!("tether: {w}");
    }
    let start = Instant::now();
    let drawn = Drawn::new(args.events.as_deref(), &args.draw);
    drawn.check(&args.scenario)?;
    let events = drawn.log_path();
    let summary = match &events {
        Some(path) => {
            logged(&scenario, path, &args.scenario).inspect_err(|_| drawn.abandon(path))?
        }
        None => mission(&scenario, &mut NullSink, &args.scenario)?,
    };
    let wall_ms = start.elapsed().as_secs_f64() * 1e3;
    writeln!(out, "{}", SummaryLine::new(summary.clone(), wall_ms))?;
    if let Some(log) = &events {
        drawn.finish(log)?;
    }
    Ok(if summary.status == MissionStatus::Completed {
        EXIT_OK
    } else {
        EXIT_FAILURE
    })
}

/// The mission with its log written to `path`.
fn logged(
    scenario: &Scenario,
    path: &std::path::Path,
    origin: &std::path::Path,
) -> Result<Summary, CliError> {
    let file = std::fs::File::create(path)
        .map_err(|e| CliError::Input(format!("cannot create event log {}: {e}", path.display())))?;
    let mut sink = JsonlSink::new(file);
    let s = mission(scenario, &mut sink, origin)?;
    sink.finish()
        .map_err(|e| CliError::Input(format!("cannot write event log {}: {e}", path.display())))?;
    Ok(s)
}

fn mission(
    scenario: &Scenario,
    sink: &mut dyn world_sim::EventSink,
    path: &std::path::Path,
) -> Result<Summary, CliError> {
    run_mission(scenario, sink).map_err(|e| CliError::Input(format!("{}: {e}", path.display())))
}
