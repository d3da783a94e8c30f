//! `tether plan SCENARIO [--json]`: Phase 1 for a scenario, as a table or one JSON object.

use crate::cli::PlanArgs;
use crate::exit::{CliError, EXIT_OK};
use crate::input::load_scenario;
use planner_core::online::flyable_phase1;
use planner_core::policy::{Oracle, phase1_budget};
use planner_core::{Plan, SegmentOptions};
use world_sim::Scenario;

pub fn run(args: &PlanArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let mut scenario = load_scenario(&args.scenario, args.seed)?;
    args.policy.apply(&mut scenario).map_err(CliError::Input)?;
    let options = SegmentOptions {
        seed: scenario.seed,
        tsp_kicks: None,
    };
    // An offline tool: the clairvoyant reference may see the costs here, as in `sim`.
    let oracle = scenario.draw_costs();
    let fail =
        |e: planner_core::PlanError| CliError::Input(format!("{}: {e}", args.scenario.display()));
    // What `sim` and `run` refuse is refused here too, with their error: a plan the online
    // planner cannot fly.
    let plan = flyable_phase1(
        &scenario.params,
        options,
        scenario.sim.dt,
        Some(Oracle::costs(&oracle)),
        None,
    )
    .map_err(fail)?;
    let budget = phase1_budget(&scenario.params, Some(&oracle))
        .map_err(|e| fail(planner_core::PlanError::from(e)))?;
    let budgets = segment_budgets(&plan, &budget);
    if args.json {
        writeln!(out, "{}", plan_json(&plan, &budgets))?;
    } else {
        write_table(&scenario, &plan, &budgets, out)?;
    }
    Ok(EXIT_OK)
}

/// Fuel units the policy sets aside, per segment, for processing its targets: the part of
/// `z_k` its budget already spends (0 for `paper`, whose segments keep all their slack).
fn segment_budgets(plan: &Plan, budget: &[f64]) -> Vec<f64> {
    plan.segments
        .iter()
        .map(|s| s.targets.iter().map(|&t| budget[t]).sum())
        .collect()
}

/// The `--json` object (docs/cli.md lists its keys). `budgets`: fuel units per segment.
pub fn plan_json(plan: &Plan, budgets: &[f64]) -> serde_json::Value {
    serde_json::json!({
        "tour_length": plan.tour_length,
        "ugv_length": plan.ugv_length,
        "uav_range": plan.uav_range,
        "uav_endurance": plan.uav_endurance,
        "refuel_stops": plan.refuel_stops(),
        "order": plan.order,
        "segments": plan.segments.iter().zip(budgets).map(|(s, b)| serde_json::json!({
            "start": [s.start.x, s.start.y],
            "end": [s.end.x, s.end.y],
            "targets": s.targets,
            "length": s.length,
            "slack": s.slack,
            "budget": b,
            "ugv_hop": s.ugv_hop,
            "ugv_time": s.ugv_time,
        })).collect::<Vec<_>>(),
    })
}

fn write_table(
    scenario: &Scenario,
    plan: &Plan,
    budgets: &[f64],
    out: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    let fpm = scenario.params.uav.fuel_per_metre;
    writeln!(
        out,
        "scenario {:?}: {} targets, UAV range U = {:.2} m, endurance {:.2} s",
        scenario.name,
        scenario.params.targets.len(),
        plan.uav_range,
        plan.uav_endurance
    )?;
    writeln!(
        out,
        "tour {:.2} m, UGV path {:.2} m, {} segments ({} refuel stops)",
        plan.tour_length,
        plan.ugv_length,
        plan.segments.len(),
        plan.refuel_stops()
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "{:>3}  {:>17}  {:>17}  {:>8}  {:>8}  {:>10}  {:>8}  {:>8}  targets",
        "k", "start (m)", "end (m)", "U_k (m)", "z_k (m)", "budget (m)", "hop (m)", "hop (s)"
    )?;
    for (k, (s, b)) in plan.segments.iter().zip(budgets).enumerate() {
        let targets = s
            .targets
            .iter()
            .map(|t| t.to_string())
            .collect::<Vec<_>>()
            .join(" ");
        writeln!(
            out,
            "{:>3}  {:>17}  {:>17}  {:>8.2}  {:>8.2}  {:>10.2}  {:>8.2}  {:>8.2}  {}",
            k + 1,
            format!("({:.2}, {:.2})", s.start.x, s.start.y),
            format!("({:.2}, {:.2})", s.end.x, s.end.y),
            s.length,
            s.slack,
            b / fpm,
            s.ugv_hop,
            s.ugv_time,
            if targets.is_empty() {
                "-".to_string()
            } else {
                targets
            }
        )?;
    }
    Ok(())
}
