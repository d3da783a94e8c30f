//! `tether compare SCENARIO [--seeds N] [--policy LIST] [--baseline P]`: the question a user
//! asks of their own mission — which policy should I fly? — answered as a one-cell study: the
//! scenario under N seeds (drawn as `tether sweep --scenario` draws them, so the two fly the
//! same missions), each flown by every policy, paired against the baseline (docs/cli.md).

use crate::cli::{CompareArgs, SweepArgs};
use crate::exit::{CliError, EXIT_OK};
use crate::input::load_scenario;
use crate::sweep::grid::Grid;
use crate::sweep::stats::{Headline, Stat, headline_table, headlines};
use crate::sweep::{DEFAULT_POLICIES, fly_all, grid_with_priors, plural, runs_csv};
use planner_core::Policy;
use std::fmt::Write as _;
use std::time::Instant;

pub fn run(args: &CompareArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    if args.seeds == 0 {
        return Err(CliError::Input("--seeds must be at least 1".into()));
    }
    // The priors flags as `sim` checks them; what they leave says whether `reserve` can fly.
    let mut probe = load_scenario(&args.scenario, None)?;
    world_sim::PolicyArgs {
        policy: None,
        expected_cost: args.expected_cost,
        reserve_per_target: args.reserve_per_target,
        ..Default::default()
    }
    .apply(&mut probe)
    .map_err(CliError::Input)?;
    let reserve_declared = probe.params.planner.reserve().is_some();
    let (grid, left_out) = grid(args, reserve_declared).map_err(CliError::Input)?;
    let threads = args.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::Input(format!("--threads: {e}")))?;
    let runs = grid.runs();
    let start = Instant::now();
    let records = fly_all(&pool, &grid, &runs, None).map_err(CliError::Input)?;
    let wall = start.elapsed().as_secs_f64();
    let h = headlines(&records, &grid.policies, grid.baseline);
    writeln!(
        out,
        "{}: {} x {}, paired against {}{}",
        args.scenario.display(),
        plural(grid.missions(), "mission"),
        plural(grid.policies.len(), "policy"),
        grid.baseline,
        if args.baseline.is_some() {
            " (--baseline)"
        } else {
            ""
        }
    )?;
    if let Some(note) = left_out {
        writeln!(out, "{note}")?;
    }
    write!(out, "{}", headline_table(&h, grid.baseline))?;
    let write = |path: &std::path::Path, text: String| {
        std::fs::write(path, text)
            .map_err(|e| CliError::Input(format!("cannot write {}: {e}", path.display())))
    };
    if let Some(path) = &args.out {
        write(path, table_csv(&h, grid.baseline))?;
    }
    if let Some(path) = &args.runs {
        write(path, runs_csv(&records))?;
    }
    writeln!(
        out,
        "{} in {wall:.1} s; one mission again: tether sim {} --seed SEED --policy POLICY{}",
        plural(runs.len(), "run"),
        args.scenario.display(),
        if args.runs.is_some() {
            " (seeds in --runs)"
        } else {
            " (seeds: add --runs FILE)"
        }
    )?;
    Ok(EXIT_OK)
}

/// The study: the scenario as its own one cell, with the policy flags applied to every
/// mission. With no `--policy`, `reserve` is left out (and said so) when nothing declares its
/// reserve.
fn grid(args: &CompareArgs, reserve_declared: bool) -> Result<(Grid, Option<String>), String> {
    let (policies, note) = match &args.policy {
        Some(p) => (p.clone(), None),
        None if reserve_declared => (DEFAULT_POLICIES.to_string(), None),
        None => {
            let others: Vec<&str> = DEFAULT_POLICIES
                .split(',')
                .filter(|p| *p != Policy::Reserve.as_str())
                .collect();
            let note = "note: reserve left out: it needs --reserve-per-target FUEL or \
                        --expected-cost FUEL (or planner.reserve_per_target in the scenario)";
            (others.join(","), Some(note.to_string()))
        }
    };
    let sweep = SweepArgs {
        scenario: Some(args.scenario.clone()),
        seeds: Some(args.seeds),
        policy: Some(policies),
        baseline: args.baseline,
        ..SweepArgs::default()
    };
    let grid = grid_with_priors(&sweep, args.expected_cost, args.reserve_per_target)?;
    Ok((grid, note))
}

pub const TABLE_COLUMNS: &str = "policy,runs,completed,success_rate,fuel_depletions,\
mission_time_mean,mission_time_ci95,baseline,paired_missions,\
mission_time_vs_baseline_mean,mission_time_vs_baseline_ci95,\
mission_time_vs_baseline_pct_mean,mission_time_vs_baseline_pct_ci95,\
completed_only_this,completed_only_baseline";

/// The table as CSV: one row per policy; a blank field where there is no figure (a CI of one
/// mission, the baseline against itself).
fn table_csv(h: &[Headline], baseline: Policy) -> String {
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:.6}")
        } else {
            String::new()
        }
    };
    let mean_ci =
        |s: Option<Stat>| s.map_or([String::new(), String::new()], |s| [f(s.mean), f(s.ci95)]);
    let mut s = format!("{TABLE_COLUMNS}\n");
    for x in h {
        let [t, tci] = mean_ci(x.mission_time);
        let [d, dci] = mean_ci(x.vs_base);
        let [p, pci] = mean_ci(x.vs_base_pct);
        let n = x.vs_base.map_or(String::new(), |s| s.n.to_string());
        let _ = writeln!(
            s,
            "{},{},{},{},{},{t},{tci},{baseline},{n},{d},{dci},{p},{pci},{},{}",
            x.policy,
            x.runs,
            x.completed,
            f(x.success_rate),
            x.depletions,
            x.only_this,
            x.only_base
        );
    }
    s
}
