//! `tether bench online`: the online planner's decision cost per tick, the cost of a take-off's
//! re-plan, and the in-process engine's speed, on the paper scenario, a 100-target one and a
//! 20,000-target one. Prints measured figures only.

use crate::cli::BenchOnlineArgs;
use crate::engine::{Decision, Lockstep};
use crate::exit::CliError;
use crate::input::load_scenario;
use planner_core::Policy;
use std::time::Instant;
use world_sim::{NullSink, Scenario};

/// The 100-target benchmark mission: one big tank (500 units over a 50 x 50 m area), so single
/// segments hold up to all 100 targets and every decision scans a long segment; costs up to 40
/// units per target so the site backtracks often.
pub const HUNDRED: &str = r#"
name = "bench-100"
seed = 3
depot = [25.0, 25.0]
[area]
width = 50.0
height = 50.0
[uav]
speed = 2.0
fuel_capacity = 500.0
fuel_per_metre = 1.0
refuel_time = 10.0
[ugv]
speed = 1.0
turn_rate = 0.4
[targets]
random = 100
[processing]
model = "uniform"
min = 0.0
max = 40.0
[sim]
dt = 0.05
max_time = 100000.0
"#;

/// The coverage benchmark mission: 20,000 targets over a square kilometre, where one tank holds
/// hundreds of targets and the paper's rule defers every remaining target at many take-offs
/// (docs/phase2.md), so a decision whose cost grew with the segment or the tour would show.
pub const TWENTY_THOUSAND: &str = r#"
name = "bench-20000"
seed = 7
depot = [500.0, 500.0]
[area]
width = 1000.0
height = 1000.0
[uav]
speed = 5.0
fuel_capacity = 500.0
fuel_per_metre = 1.0
refuel_time = 10.0
[ugv]
speed = 2.0
turn_rate = 0.5
[targets]
random = 20000
[processing]
model = "uniform"
min = 0.0
max = 2.0
[sim]
dt = 0.1
max_time = 1000000.0
"#;

pub fn run(args: &BenchOnlineArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let paper = load_scenario(&args.scenario, None)?;
    let hundred =
        Scenario::from_toml_str(HUNDRED, "bench-100").expect("the built-in scenario is valid");
    let large = Scenario::from_toml_str(TWENTY_THOUSAND, "bench-20000")
        .expect("the built-in scenario is valid");
    let scenarios = [
        ("paper", &paper),
        ("100 targets", &hundred),
        ("20k targets", &large),
    ];
    writeln!(
        out,
        "online planner and in-process engine, release build, {} s per figure",
        args.seconds
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "decision cost per tick (UAV agent step, planner included):"
    )?;
    writeln!(
        out,
        "{:<12} {:>9} {:>8} {:>8} {:>8} {:>8} {:>10}",
        "scenario", "ticks", "p50 ns", "p99 ns", "p99.9", "max ns", "segment"
    )?;
    for (name, s) in scenarios {
        decision_costs(name, s, args.seconds, out)?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "re-plan at a take-off, 100 targets (the decision that starts a segment):"
    )?;
    writeln!(
        out,
        "{:<17} {:>9} {:>9} {:>9} {:>9}",
        "policy", "take-offs", "mean µs", "p99 µs", "max µs"
    )?;
    take_offs(&hundred, args.seconds, out)?;
    writeln!(out)?;
    writeln!(
        out,
        "engine speed, no event log (Phase 1 included in missions/s, not in ticks/s):"
    )?;
    writeln!(
        out,
        "{:<12} {:>8} {:>12} {:>12} {:>10}",
        "scenario", "missions", "ticks/s", "missions/s", "phase1 ms"
    )?;
    for (name, s) in scenarios {
        engine_speed(name, s, args.seconds, out)?;
    }
    Ok(crate::exit::EXIT_OK)
}

fn decision_costs(
    name: &str,
    s: &Scenario,
    seconds: f64,
    out: &mut dyn std::io::Write,
) -> Result<(), CliError> {
    let (decisions, largest) = fly_timed(name, s, seconds)?;
    let mut samples: Vec<u32> = decisions.iter().map(|d| d.ns).collect();
    samples.sort_unstable();
    let q = |p: f64| samples[((samples.len() - 1) as f64 * p) as usize];
    writeln!(
        out,
        "{name:<12} {:>9} {:>8} {:>8} {:>8} {:>8} {:>10}",
        samples.len(),
        q(0.5),
        q(0.99),
        q(0.999),
        samples.last().copied().unwrap_or(0),
        format!("{largest} tgts")
    )?;
    Ok(())
}

/// Missions of `s` under successive seeds for `seconds`, every UAV decision timed; with the
/// largest Phase 1 segment met (targets).
fn fly_timed(name: &str, s: &Scenario, seconds: f64) -> Result<(Vec<Decision>, usize), CliError> {
    let mut decisions = Vec::new();
    let start = Instant::now();
    let mut seed = s.seed;
    let mut largest = 0;
    while start.elapsed().as_secs_f64() < seconds {
        let mut sc = s.clone();
        sc.seed = seed;
        seed += 1;
        let mut m = Lockstep::new(&sc, &mut NullSink)
            .map_err(|e| CliError::Input(format!("{name}: {e}")))?;
        largest = largest.max(m.largest_segment());
        while !m.tick(&mut NullSink, Some(&mut decisions)) {}
    }
    Ok((decisions, largest))
}

/// Take-offs on the 100-target mission, each policy: the decision that starts a segment
/// (Case 5 for every policy, and `tether`'s re-cut of the tour ahead, with the cost model's
/// true mean declared as its prior and without one).
fn take_offs(
    hundred: &Scenario,
    seconds: f64,
    out: &mut dyn std::io::Write,
) -> Result<(), CliError> {
    let mean_cost = crate::sweep::cost_bounds(&hundred.processing).0;
    let runs: [(&str, Policy, Option<f64>); 3] = [
        ("paper", Policy::Paper, None),
        ("tether", Policy::Tether, Some(mean_cost)),
        ("tether, no prior", Policy::Tether, None),
    ];
    for (label, policy, prior) in runs {
        let mut s = hundred.clone();
        s.params.planner.policy = policy;
        s.params.planner.expected_cost = prior;
        let (decisions, _) = fly_timed(label, &s, seconds)?;
        let mut ns: Vec<u32> = decisions
            .iter()
            .filter(|d| d.take_off)
            .map(|d| d.ns)
            .collect();
        ns.sort_unstable();
        let n = ns.len().max(1);
        let mean = ns.iter().map(|&x| x as f64).sum::<f64>() / n as f64;
        let q = |p: f64| {
            ns.get(((ns.len().max(1) - 1) as f64 * p) as usize)
                .copied()
                .unwrap_or(0)
        };
        writeln!(
            out,
            "{label:<17} {:>9} {:>9.1} {:>9.1} {:>9.1}",
            ns.len(),
            mean / 1e3,
            q(0.99) as f64 / 1e3,
            ns.last().copied().unwrap_or(0) as f64 / 1e3
        )?;
    }
    Ok(())
}

fn engine_speed(
    name: &str,
    s: &Scenario,
    seconds: f64,
    out: &mut dyn std::io::Write,
) -> Result<(), CliError> {
    let (mut missions, mut ticks) = (0u64, 0u64);
    let (mut tick_time, mut phase1_time) = (0.0f64, 0.0f64);
    let start = Instant::now();
    while start.elapsed().as_secs_f64() < seconds {
        let t0 = Instant::now();
        let mut m =
            Lockstep::new(s, &mut NullSink).map_err(|e| CliError::Input(format!("{name}: {e}")))?;
        let t1 = Instant::now();
        while !m.tick(&mut NullSink, None) {}
        let t2 = Instant::now();
        phase1_time += (t1 - t0).as_secs_f64();
        tick_time += (t2 - t1).as_secs_f64();
        ticks += m.summary().ticks;
        missions += 1;
    }
    writeln!(
        out,
        "{name:<12} {missions:>8} {:>12.3e} {:>12.1} {:>10.3}",
        ticks as f64 / tick_time,
        missions as f64 / (tick_time + phase1_time),
        phase1_time * 1e3 / missions as f64
    )?;
    Ok(())
}
