//! The scenario of one mission of a study, as TOML text: the sweep parses the same text
//! `tether sim` would read from a file, so a row of runs.csv is what `tether sim` gives for the
//! file `--write-scenarios` writes (docs/sweep.md).
//!
//! Fixed for every mission (the paper's vehicles): UAV 2 m/s, 1 fuel unit per metre, 10 s to
//! refuel; UGV turning at 0.4 rad/s; depot in the middle of the square; abandoned targets
//! restart. Processing costs are uniform in [scale * C / 6, scale * C] for tank C (the paper's
//! 2..12 for C = 50 at scale 0.24); the operator declares their mean (`expected_cost`) and
//! their maximum (`reserve_per_target`) as public priors.

use super::grid::{Cell, Fixed, Grid};
use planner_core::Policy;
use std::fmt::Write;

/// m/s, the UAV's speed in every mission (the UGV's is `ratio` times it).
pub const UAV_SPEED: f64 = 2.0;
/// fuel units per metre.
pub const FUEL_PER_METRE: f64 = 1.0;
/// s landed to refuel.
pub const REFUEL_TIME: f64 = 10.0;
/// rad/s, the UGV's turn rate (the paper's Scout 2.0).
pub const UGV_TURN_RATE: f64 = 0.4;
/// The smallest cost as a fraction of the largest.
pub const MIN_COST_SHARE: f64 = 1.0 / 6.0;

/// The scenario text of a mission of `grid` flown with `policy`: from the base file when the
/// study has one, else the built-in square.
pub fn mission_toml(
    grid: &Grid,
    cell: &Cell,
    seed_index: u32,
    seed: u64,
    policy: Policy,
) -> String {
    match &grid.base {
        Some(base) => base.mission_toml(cell, &grid.fixed, seed, policy),
        None => scenario_toml(cell, &grid.fixed, seed_index, seed, policy),
    }
}

/// s, a study mission's time limit: three times the time to hover through every cost at its
/// largest (`max_cost`, fuel units), fly the area's `side` (m) per target and refuel once per
/// target, plus an hour. `speed` m/s, `fuel_per_metre`, `refuel_time` s: the UAV's.
pub fn generous_max_time(
    speed: f64,
    fuel_per_metre: f64,
    refuel_time: f64,
    side: f64,
    targets: f64,
    max_cost: f64,
) -> f64 {
    (3600.0 + 3.0 * targets * (max_cost / (speed * fuel_per_metre) + side / speed + refuel_time))
        .ceil()
}

/// Fuel units, the smallest and largest cost of the uniform model a cell's cost scale gives.
pub fn uniform_costs(cell: &Cell) -> (f64, f64) {
    let max_cost = cell.cost_scale * cell.capacity;
    (max_cost * MIN_COST_SHARE, max_cost)
}

/// The scenario text of a mission of the built-in square flown with `policy`.
pub fn scenario_toml(
    cell: &Cell,
    fixed: &Fixed,
    seed_index: u32,
    seed: u64,
    policy: Policy,
) -> String {
    let c = cell.capacity;
    let (min_cost, max_cost) = uniform_costs(cell);
    let mean_cost = (min_cost + max_cost) / 2.0;
    let a = fixed.area;
    let n = cell.targets as f64;
    let max_time = generous_max_time(UAV_SPEED, FUEL_PER_METRE, REFUEL_TIME, a, n, max_cost);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# tether sweep: targets {}, capacity {}, ratio {}, cost scale {}, seed index {}",
        cell.targets, cell.capacity, cell.ratio, cell.cost_scale, seed_index
    );
    let _ = writeln!(
        s,
        "name = \"sweep-t{}-c{}-r{}-s{}-{}\"",
        cell.targets, cell.capacity, cell.ratio, cell.cost_scale, seed_index
    );
    let _ = writeln!(s, "seed = {seed}");
    let _ = writeln!(s, "depot = [{:?}, {:?}]", a / 2.0, a / 2.0);
    let _ = writeln!(s, "\n[area]\nwidth = {a:?}\nheight = {a:?}");
    let _ = writeln!(
        s,
        "\n[uav]\nspeed = {UAV_SPEED:?}\nfuel_capacity = {c:?}\nfuel_per_metre = {FUEL_PER_METRE:?}\nrefuel_time = {REFUEL_TIME:?}"
    );
    let _ = writeln!(
        s,
        "\n[ugv]\nspeed = {:?}\nturn_rate = {UGV_TURN_RATE:?}\nheading = 0.0",
        cell.ratio * UAV_SPEED
    );
    let _ = writeln!(s, "\n[targets]\nrandom = {}", cell.targets);
    let _ = writeln!(
        s,
        "\n[processing]\nmodel = \"uniform\"\nmin = {min_cost:?}\nmax = {max_cost:?}\non_abandon = \"restart\""
    );
    let _ = writeln!(
        s,
        "\n[planner]\npolicy = \"{policy}\"\nexpected_cost = {:?}\nreserve_per_target = {:?}",
        mean_cost * fixed.prior_bias.unwrap_or(1.0),
        max_cost * fixed.prior_bias.unwrap_or(1.0)
    );
    let _ = writeln!(s, "\n[sim]\ndt = {:?}\nmax_time = {max_time:?}", fixed.dt);
    s
}

/// The file name `--write-scenarios` gives a mission.
pub fn file_name(cell: &Cell, seed_index: u32) -> String {
    format!(
        "t{}-c{}-r{}-s{}-{}.toml",
        cell.targets, cell.capacity, cell.ratio, cell.cost_scale, seed_index
    )
}
