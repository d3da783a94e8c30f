//! `tether optimum SCENARIO`: the best mission time on the mission's own tour with the true
//! costs (`planner_core::optimum`), its sites and the physical lower bound. Like `clairvoyant`
//! it reads the hidden costs: a yardstick for studies, never something a UAV could fly blind.

use crate::cli::OptimumArgs;
use crate::exit::{CliError, EXIT_OK};
use crate::input::load_scenario;
use planner_core::optimum::{Optimum, OptimumOptions, lower_bound, optimum};
use planner_core::{SegmentOptions, segment_tour, tsp_order};
use world_sim::Scenario;

/// A mission's references, s: the optimum on its tour (`None` when no choice of sites flies
/// it) and the lower bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    pub optimum: Option<Optimum>,
    pub lower_bound: f64,
    /// m, the tour's length.
    pub tour_length: f64,
    /// The TSP tour (targets in the solver's order) Phase 1 solves for the scenario's seed.
    pub order: Vec<usize>,
}

/// The references of `scenario` with candidates every `spacing_m` metres: the tour is the one
/// Phase 1 flies (the scenario's TSP seed), the costs the scenario's hidden ones.
pub fn reference(scenario: &Scenario, spacing_m: f64) -> Result<Reference, String> {
    let params = &scenario.params;
    let options = SegmentOptions {
        seed: scenario.seed,
        tsp_kicks: None,
    };
    params
        .check()
        .map_err(|e| format!("no tour: {}", planner_core::PlanError::from(e)))?;
    // The TSP's own order, which Phase 1 cuts for every policy (a plan's order may be reversed).
    let tour = tsp_order(params, options);
    let plan = segment_tour(params, &tour).map_err(|e| format!("no tour: {e}"))?;
    let costs = scenario.draw_costs();
    let o = OptimumOptions {
        spacing_m,
        dt: scenario.sim.dt,
    };
    let best = match optimum(params, &plan.order, &costs, o) {
        Ok(x) => Some(x),
        Err(planner_core::optimum::OptimumError::Infeasible) => None,
        Err(e) => return Err(e.to_string()),
    };
    Ok(Reference {
        optimum: best,
        lower_bound: lower_bound(params, plan.tour_length, &costs),
        tour_length: plan.tour_length,
        order: tour,
    })
}

pub fn run(args: &OptimumArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let scenario = load_scenario(&args.scenario, args.seed)?;
    let at = |e: String| CliError::Input(format!("{}: {e}", args.scenario.display()));
    let r = reference(&scenario, args.spacing).map_err(at)?;
    if args.json {
        writeln!(out, "{}", json(&r, args.spacing, scenario.sim.dt))?;
        return Ok(EXIT_OK);
    }
    let Some(x) = &r.optimum else {
        writeln!(
            out,
            "no choice of refuel sites flies this tour with these costs (a target may cost more than a tank); lower bound {:.2} s",
            r.lower_bound
        )?;
        return Ok(EXIT_OK);
    };
    writeln!(
        out,
        "optimum {:.2} s ({} ticks of {} s), {} refuel stops; lower bound {:.2} s (+{:.2} %); tour {:.2} m",
        x.mission_time,
        x.ticks,
        scenario.sim.dt,
        x.sites.len(),
        r.lower_bound,
        100.0 * (x.mission_time - r.lower_bound) / r.lower_bound,
        r.tour_length
    )?;
    writeln!(
        out,
        "{:>3}  {:>17}  {:>9}  targets before",
        "k", "site (m)", "arc (m)"
    )?;
    for (k, s) in x.sites.iter().enumerate() {
        writeln!(
            out,
            "{:>3}  {:>17}  {:>9.2}  {}",
            k + 1,
            format!("({:.2}, {:.2})", s.point.x, s.point.y),
            s.arc,
            s.targets_before
        )?;
    }
    Ok(EXIT_OK)
}

/// The `--json` object (docs/cli.md lists its keys).
fn json(r: &Reference, spacing: f64, dt: f64) -> serde_json::Value {
    let x = r.optimum.as_ref();
    serde_json::json!({
        "optimum": x.map(|x| x.mission_time),
        "ticks": x.map(|x| x.ticks),
        "lower_bound": r.lower_bound,
        "tour_length": r.tour_length,
        "refuel_stops": x.map(|x| x.sites.len()),
        "order": x.map(|x| x.order.clone()),
        "sites": x.map(|x| x.sites.iter().map(|s| serde_json::json!({
            "x": s.point.x,
            "y": s.point.y,
            "arc": s.arc,
            "targets_before": s.targets_before,
        })).collect::<Vec<_>>()),
        "spacing": spacing,
        "dt": dt,
    })
}
