//! `tether bench ...`: commands that measure and print figures (never asserted by tests).

use crate::cli::{BenchArgs, BenchKind, BenchTspArgs};
use crate::exit::{CliError, EXIT_OK, read_input};
use crate::tsp_cmd::{load, solve_timed};
use std::path::Path;

pub fn run(args: &BenchArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    match &args.which {
        BenchKind::Tsp(a) => bench_tsp(a, out),
        BenchKind::Online(a) => crate::bench_online::run(a, out),
        BenchKind::Transport(a) => crate::bench_transport::run(a, out),
        BenchKind::Pong(a) => Ok(crate::bench_transport::pong(a)),
    }
}

/// `name : optimum` lines, as in TSPLIB's optimal.txt.
pub fn parse_optima(text: &str, origin: &Path) -> Result<Vec<(String, f64)>, CliError> {
    let mut v = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let parsed = line.split_once(':').and_then(|(name, opt)| {
            let opt: f64 = opt.trim().parse().ok()?;
            (opt > 0.0).then(|| (name.trim().to_string(), opt))
        });
        match parsed {
            Some(p) => v.push(p),
            None => {
                return Err(CliError::Input(format!(
                    "{}:{}: expected `name : optimum`, got {line:?}",
                    origin.display(),
                    i + 1
                )));
            }
        }
    }
    Ok(v)
}

fn bench_tsp(args: &BenchTspArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let opt_path = args.dir.join("optimal.txt");
    let optima = parse_optima(&read_input(&opt_path, "optimum list")?, &opt_path)?;
    let mut rows = Vec::new();
    for (name, optimum) in optima {
        let file = args.dir.join(format!("{name}.tsp"));
        if !file.exists() {
            continue;
        }
        let inst = load(&file)?;
        rows.push((name, inst, optimum));
    }
    if rows.is_empty() {
        return Err(CliError::Input(format!(
            "no .tsp file in {} has an optimum in optimal.txt",
            args.dir.display()
        )));
    }
    rows.sort_by_key(|r| r.1.points.len());

    writeln!(
        out,
        "wall-clock budget: {} ms for n <= 200, {} ms above; seed {}",
        args.small_ms, args.large_ms, args.seed
    )?;
    writeln!(
        out,
        "{:<10} {:>5} {:>9} {:>9} {:>7} {:>8}",
        "name", "n", "optimum", "length", "gap %", "ms"
    )?;
    let mut gaps = Vec::new();
    for (name, inst, optimum) in &rows {
        let n = inst.points.len();
        let budget = if n <= 200 {
            args.small_ms
        } else {
            args.large_ms
        };
        let (r, ms) = solve_timed(inst, Some(budget), args.seed);
        let gap = (r.length / optimum - 1.0) * 100.0;
        gaps.push(gap);
        writeln!(
            out,
            "{name:<10} {n:>5} {optimum:>9} {:>9} {gap:>7.2} {ms:>8.1}",
            r.length
        )?;
    }
    let mission: Vec<_> = rows
        .iter()
        .filter(|r| r.1.points.len() <= args.mission_max_n)
        .collect();
    if !mission.is_empty() {
        writeln!(out)?;
        writeln!(
            out,
            "deterministic mission budget (the kicks a mission uses, no clock):"
        )?;
        writeln!(
            out,
            "{:<10} {:>5} {:>7} {:>9} {:>7} {:>8}",
            "name", "n", "kicks", "length", "gap %", "ms"
        )?;
        let mut mgaps = Vec::new();
        for (name, inst, optimum) in mission {
            let (r, ms) = solve_timed(inst, None, args.seed);
            let gap = (r.length / optimum - 1.0) * 100.0;
            mgaps.push(gap);
            writeln!(
                out,
                "{name:<10} {:>5} {:>7} {:>9} {gap:>7.2} {ms:>8.2}",
                inst.points.len(),
                r.kicks,
                r.length
            )?;
        }
        writeln!(
            out,
            "mission budget mean gap: {:.2} % over {} instances",
            mean(&mgaps),
            mgaps.len()
        )?;
        writeln!(out)?;
    }
    writeln!(
        out,
        "mean gap: {:.2} % over {} instances",
        mean(&gaps),
        gaps.len()
    )?;
    Ok(EXIT_OK)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}
