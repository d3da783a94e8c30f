//! The scenario of one mission of a study, as TOML text: the sweep parses the same text
//! `tether sim` would read from a file, so a row of runs.csv is what `tether sim` gives for the
//! file `--write-scenarios` writes (docs/sweep.md).
//!
//! Fixed for every mission (the paper's vehicles): UAV 2 m/s, 1 fuel unit per metre, 10 s to
//! refuel; UGV turning at 0.4 rad/s; depot in the middle of the square; abandoned targets
//! restart. Processing costs are uniform in [scale * C / 6, scale * C] for tank C (the paper's
//! 2..12 for C = 50 at scale 0.24), or another model with the same mean (`--cost-model`); the
//! operator declares their mean (`expected_cost`) and their largest value
//! (`reserve_per_target`) as public priors, unless the study declares none.

use super::cell::{Cell, CostModel, Fixed, Prior};
use planner_core::Policy;
use std::fmt::Write;
use toml::{Table, Value};
use world_sim::ProcessingModel;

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
/// The log-normal model's sigma (of the cost's logarithm).
pub const LOGNORMAL_SIGMA: f64 = 0.75;
/// The bimodal model's chance of its high cost.
pub const BIMODAL_P_HIGH: f64 = 0.5;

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

/// The hidden cost model of a cell: its cost model with the uniform model's mean at the cell's
/// cost scale. Bimodal is a fair coin between the uniform model's two ends; exponential and
/// log-normal have no largest cost (a draw beyond the tank makes its target unserviceable).
pub fn processing_model(cell: &Cell) -> ProcessingModel {
    let (min, max) = uniform_costs(cell);
    let mean = (min + max) / 2.0;
    match cell.cost_model {
        CostModel::Uniform | CostModel::File => ProcessingModel::Uniform { min, max },
        CostModel::Exponential => ProcessingModel::Exponential { mean },
        CostModel::Lognormal => ProcessingModel::Lognormal {
            mean,
            sigma: LOGNORMAL_SIGMA,
        },
        CostModel::Bimodal => ProcessingModel::Bimodal {
            low: min,
            high: max,
            p_high: BIMODAL_P_HIGH,
        },
    }
}

/// A scenario's `[processing]` table for `model` (`on_abandon` as the scenario spells it).
pub fn processing_table(model: &ProcessingModel, on_abandon: &str) -> Table {
    let mut t = Table::new();
    let mut put = |k: &str, v: Value| {
        t.insert(k.into(), v);
    };
    match model {
        ProcessingModel::Uniform { min, max } => {
            put("model", "uniform".into());
            put("min", Value::Float(*min));
            put("max", Value::Float(*max));
        }
        ProcessingModel::Exponential { mean } => {
            put("model", "exponential".into());
            put("mean", Value::Float(*mean));
        }
        ProcessingModel::Lognormal { mean, sigma } => {
            put("model", "lognormal".into());
            put("mean", Value::Float(*mean));
            put("sigma", Value::Float(*sigma));
        }
        ProcessingModel::Bimodal { low, high, p_high } => {
            put("model", "bimodal".into());
            put("low", Value::Float(*low));
            put("high", Value::Float(*high));
            put("p_high", Value::Float(*p_high));
        }
        ProcessingModel::Fixed { values } => {
            put("model", "fixed".into());
            put(
                "values",
                Value::Array(values.iter().map(|v| Value::Float(*v)).collect()),
            );
        }
    }
    put("on_abandon", on_abandon.into());
    t
}

/// The declared priors of a mission with hidden cost `model`: expected cost and reserve per
/// target, fuel units (`None`: the file's own, or none declared).
pub fn declared_priors(model: &ProcessingModel, prior: Prior) -> Option<(f64, f64)> {
    match prior {
        Prior::Bias(bias) => {
            let (mean, max) = cost_bounds(model);
            Some((bias * mean, bias * max))
        }
        Prior::File | Prior::None => None,
    }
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
    let model = processing_model(cell);
    let max_cost = cost_bounds(&model).1;
    let a = fixed.area;
    let n = cell.targets as f64;
    let max_time = generous_max_time(UAV_SPEED, FUEL_PER_METRE, REFUEL_TIME, a, n, max_cost);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# tether sweep: targets {}, capacity {}, ratio {}, cost scale {}, cost model {}, seed index {}",
        cell.targets, cell.capacity, cell.ratio, cell.cost_scale, cell.cost_model, seed_index
    );
    let _ = writeln!(
        s,
        "name = \"sweep-{}\"",
        file_name(cell, seed_index).trim_end_matches(".toml")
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
    let _ = write!(
        s,
        "\n[processing]\n{}",
        toml::to_string(&processing_table(&model, "restart")).expect("a TOML table prints")
    );
    let _ = writeln!(s, "\n[planner]\npolicy = \"{policy}\"");
    if let Some((expected, reserve)) = declared_priors(&model, fixed.prior) {
        let _ = writeln!(
            s,
            "expected_cost = {expected:?}\nreserve_per_target = {reserve:?}"
        );
    }
    for (field, _, v) in fixed.tether.given() {
        let _ = writeln!(s, "{field} = {v:?}");
    }
    let _ = writeln!(s, "\n[sim]\ndt = {:?}\nmax_time = {max_time:?}", fixed.dt);
    s
}

/// The file name `--write-scenarios` gives a mission (the cost model named when not uniform).
pub fn file_name(cell: &Cell, seed_index: u32) -> String {
    let model = match cell.cost_model {
        CostModel::Uniform | CostModel::File => String::new(),
        m => format!("-{m}"),
    };
    format!(
        "t{}-c{}-r{}-s{}{model}-{}.toml",
        cell.targets, cell.capacity, cell.ratio, cell.cost_scale, seed_index
    )
}

/// The cost model's mean and the largest cost the priors declare, fuel units (an exponential
/// or log-normal model has no largest: its 99th percentile stands in).
pub fn cost_bounds(model: &ProcessingModel) -> (f64, f64) {
    match model {
        ProcessingModel::Uniform { min, max } => ((min + max) / 2.0, *max),
        ProcessingModel::Exponential { mean } => (*mean, mean * 100f64.ln()),
        // The 99th percentile: exp(mu + 2.326 sigma), mu = ln(mean) - sigma^2 / 2.
        ProcessingModel::Lognormal { mean, sigma } => (
            *mean,
            (mean.ln() - sigma * sigma / 2.0 + 2.326 * sigma).exp(),
        ),
        ProcessingModel::Bimodal { low, high, p_high } => (
            low + (high - low) * p_high,
            if *p_high > 0.0 { *high } else { *low },
        ),
        ProcessingModel::Fixed { values } => {
            let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
            (mean, values.iter().cloned().fold(0.0, f64::max))
        }
    }
}
