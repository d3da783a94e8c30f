//! `tether tsp FILE.tsp`: one instance, one JSON line.

use crate::cli::TspArgs;
use crate::exit::{CliError, EXIT_OK, read_input};
use planner_core::tsp::{self, StopRule, TspResult, TsplibEuc2d};
use planner_core::tsplib::{TsplibInstance, parse_tsplib};
use std::path::Path;
use std::time::{Duration, Instant};

/// Reads and parses a TSPLIB file, naming the file in errors.
pub fn load(path: &Path) -> Result<TsplibInstance, CliError> {
    let text = read_input(path, "TSPLIB file")?;
    parse_tsplib(&text).map_err(|e| CliError::Input(format!("{}: {e}", path.display())))
}

/// Solves with a wall-clock budget (`Some(ms)`) or the deterministic mission budget.
/// Returns the result and the elapsed milliseconds (parse excluded).
pub fn solve_timed(inst: &TsplibInstance, time_ms: Option<u64>, seed: u64) -> (TspResult, f64) {
    let start = Instant::now();
    let metric = TsplibEuc2d::new(&inst.points);
    let result = match time_ms {
        Some(ms) => {
            let deadline = start + Duration::from_millis(ms);
            let mut stop = |_| Instant::now() >= deadline;
            tsp::solve(&metric, seed, StopRule::Callback(&mut stop))
        }
        None => tsp::solve(
            &metric,
            seed,
            StopRule::Kicks(tsp::mission_kicks(inst.points.len())),
        ),
    };
    (result, start.elapsed().as_secs_f64() * 1e3)
}

pub fn run(args: &TspArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let inst = load(&args.file)?;
    let (result, ms) = solve_timed(&inst, args.time_ms, args.seed);
    let line = serde_json::json!({
        "name": inst.name,
        "n": inst.points.len(),
        "length": result.length,
        "ms": (ms * 1000.0).round() / 1000.0,
        "kicks": result.kicks,
    });
    writeln!(out, "{line}")?;
    Ok(EXIT_OK)
}
