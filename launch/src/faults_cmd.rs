//! `tether faults SCENARIO [--seeds N] [--out FILE.csv]`: the fault matrix. Every profile flies
//! the same missions (the scenario under seeds 1..=N) on the in-process engine, every log is
//! checked, and one row per profile says how the missions fared (docs/faults.md).
//!
//! The profiles are built from the scenario's declared radio bound (`comms.max_delay`): one
//! within it, the scenario's own `[faults]` if it has any, then ever further beyond it, so
//! the table shows where the guarantee ends and how gracefully success falls after.

use crate::check::check_events;
use crate::cli::FaultsArgs;
use crate::engine::Lockstep;
use crate::exit::{CliError, EXIT_FAILURE, EXIT_OK};
use crate::input::load_with_faults;
use planner_core::{CommsParams, ticks_covering};
use protocol::faults::{FaultProfile, Link, Outage};
use std::time::Instant;
use world_sim::{MissionStatus, Scenario, VecSink};

/// One row of the matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub profile: String,
    pub within_bound: bool,
    pub runs: usize,
    pub completed: usize,
    /// Runs that ended `failed` (a depletion, an abort, the time limit); `partial` is not one.
    pub failed: usize,
    pub fuel_depletions: u64,
    /// Logs `tether check` finds a violation in (depletions included).
    pub check_failures: usize,
    /// s, over completed runs (NaN: none completed).
    pub mean_mission_time: f64,
    /// s, the same seeds with no faults, over their completed runs.
    pub mean_mission_time_no_faults: f64,
    /// Faults injected per run.
    pub mean_faults: f64,
}

/// What one mission gave.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    completed: bool,
    failed: bool,
    depletions: u64,
    check_ok: bool,
    mission_time: f64,
    faults: u64,
}

/// The profile that uses the whole radio bound, built in ticks of `dt` (the unit
/// `FaultProfile::within_bound` counts in, so it is within at every tick): a quarter of the
/// bound's ticks in delay, a quarter in reordering, the rest in bursts of drops (each costing a
/// re-send period's ticks).
pub fn within_bound_profile(comms: &CommsParams, dt: f64) -> FaultProfile {
    let bound = ticks_covering(comms.max_delay, dt);
    let resend = ticks_covering(comms.resend_period, dt).max(1);
    let quarter = bound / 4;
    let burst = ((bound - 2 * quarter) / resend).min(u32::MAX as u64) as u32;
    let quarter_s = quarter as f64 * dt;
    FaultProfile {
        links: vec![Link::UavToUgv, Link::UgvToUav],
        delay_min: 0.0,
        delay_max: quarter_s,
        drop: if burst > 0 { 0.2 } else { 0.0 },
        burst: Some(burst),
        duplicate: 0.1,
        reorder: if quarter > 0 { 0.1 } else { 0.0 },
        reorder_delay: quarter_s,
        ..FaultProfile::default()
    }
}

/// The profiles of the matrix for a radio bound of `max_delay` s.
pub fn profiles(scenario: &Scenario) -> Vec<(String, FaultProfile)> {
    let comms = scenario.params.comms;
    let m = comms.max_delay;
    let radio = vec![Link::UavToUgv, Link::UgvToUav];
    let mut v = vec![("none".to_string(), FaultProfile::default())];
    if !scenario.faults.is_none() {
        v.push(("scenario".into(), scenario.faults.clone()));
    }
    v.push((
        "radio_within_bound".into(),
        within_bound_profile(&comms, scenario.sim.dt),
    ));
    // Beyond: fixed delays of growing multiples of the bound (at least a second).
    let unit = m.max(1.0);
    for k in [2.0, 4.0, 6.0, 8.0] {
        v.push((
            format!("radio_delay_{k}x"),
            FaultProfile {
                links: radio.clone(),
                delay_min: k * unit,
                delay_max: k * unit,
                ..FaultProfile::default()
            },
        ));
    }
    v.push((
        "radio_drop_50_unbounded".into(),
        FaultProfile {
            links: radio.clone(),
            drop: 0.5,
            burst: None,
            ..FaultProfile::default()
        },
    ));
    // The radio down for 30 times the bound, from early in the mission.
    let from = 20.0;
    let to = from + 30.0 * unit;
    v.push((
        "radio_outage_30x".into(),
        FaultProfile {
            links: Vec::new(),
            outages: radio
                .iter()
                .map(|&link| Outage { link, from, to })
                .collect(),
            ..FaultProfile::default()
        },
    ));
    v.push((
        "world_links_drop_5".into(),
        FaultProfile {
            links: vec![
                Link::WorldToUav,
                Link::WorldToUgv,
                Link::UavToWorld,
                Link::UgvToWorld,
            ],
            drop: 0.05,
            burst: Some(1),
            ..FaultProfile::default()
        },
    ));
    v
}

fn fly(mission: &Scenario, faults: &FaultProfile) -> Result<Outcome, String> {
    let mut s = mission.clone();
    s.faults = FaultProfile {
        seed: None,
        ..faults.clone()
    };
    let mut sink = VecSink::default();
    let mut m = Lockstep::new(&s, &mut sink).map_err(|e| e.to_string())?;
    while !m.tick(&mut sink, None) {}
    let summary = m.summary();
    let report = check_events(std::mem::take(&mut sink.0));
    Ok(Outcome {
        completed: summary.status == MissionStatus::Completed,
        failed: summary.status == MissionStatus::Failed,
        depletions: summary.fuel_depletions,
        check_ok: report.ok(),
        mission_time: summary.mission_time,
        faults: summary.faults_injected,
    })
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

/// Runs the matrix: every profile on every mission (the same scenario under different seeds),
/// on `threads` threads. Rows in profile order; the result does not depend on the thread
/// count. The profiles come from the first mission's bound.
pub fn matrix(missions: &[Scenario], threads: usize) -> Result<Vec<Row>, String> {
    let base = missions.first().ok_or("no missions")?;
    let profiles = profiles(base);
    let seeds = missions.len();
    let jobs: Vec<(usize, usize)> = (0..profiles.len())
        .flat_map(|p| (0..seeds).map(move |s| (p, s)))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<Outcome, String>> = {
        let slots: Vec<std::sync::Mutex<Option<Result<Outcome, String>>>> =
            jobs.iter().map(|_| std::sync::Mutex::new(None)).collect();
        std::thread::scope(|scope| {
            for _ in 0..threads.max(1) {
                scope.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(&(p, seed)) = jobs.get(i) else { break };
                        let r = fly(&missions[seed], &profiles[p].1);
                        *slots[i].lock().expect("no panics while held") = Some(r);
                    }
                });
            }
        });
        slots
            .into_iter()
            .map(|m| m.into_inner().expect("no panics").expect("every job ran"))
            .collect()
    };
    let per = seeds;
    let mut outcomes: Vec<Vec<Outcome>> = Vec::with_capacity(profiles.len());
    for chunk in results.chunks(per.max(1)) {
        outcomes.push(chunk.iter().cloned().collect::<Result<Vec<_>, _>>()?);
    }
    let none = &outcomes[0];
    let dt = base.sim.dt;
    Ok(profiles
        .iter()
        .zip(&outcomes)
        .map(|((name, profile), runs)| Row {
            profile: name.clone(),
            within_bound: profile.within_bound(&base.params.comms, dt),
            runs: runs.len(),
            completed: runs.iter().filter(|o| o.completed).count(),
            failed: runs.iter().filter(|o| o.failed).count(),
            fuel_depletions: runs.iter().map(|o| o.depletions).sum(),
            check_failures: runs.iter().filter(|o| !o.check_ok).count(),
            mean_mission_time: mean(runs.iter().filter(|o| o.completed).map(|o| o.mission_time)),
            mean_mission_time_no_faults: mean(
                none.iter().filter(|o| o.completed).map(|o| o.mission_time),
            ),
            mean_faults: mean(runs.iter().map(|o| o.faults as f64)),
        })
        .collect())
}

const COLUMNS: usize = 10;

const HEADER: [&str; COLUMNS] = [
    "profile",
    "within_bound",
    "runs",
    "completed",
    "failed",
    "fuel_depletions",
    "check_failures",
    "mean_mission_time",
    "mean_mission_time_no_faults",
    "mean_faults",
];

fn cells(r: &Row) -> [String; COLUMNS] {
    let f = |x: f64| {
        if x.is_nan() {
            String::new()
        } else {
            format!("{x:.2}")
        }
    };
    [
        r.profile.clone(),
        r.within_bound.to_string(),
        r.runs.to_string(),
        r.completed.to_string(),
        r.failed.to_string(),
        r.fuel_depletions.to_string(),
        r.check_failures.to_string(),
        f(r.mean_mission_time),
        f(r.mean_mission_time_no_faults),
        f(r.mean_faults),
    ]
}

/// The rows as CSV (header first).
pub fn csv(rows: &[Row]) -> String {
    let mut s = HEADER.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&cells(r).join(","));
        s.push('\n');
    }
    s
}

/// The rows as an aligned table.
pub fn table(rows: &[Row]) -> String {
    let all: Vec<[String; COLUMNS]> = std::iter::once(HEADER.map(String::from))
        .chain(rows.iter().map(cells))
        .collect();
    let widths: Vec<usize> = (0..COLUMNS)
        .map(|c| all.iter().map(|r| r[c].len()).max().unwrap_or(0))
        .collect();
    let mut s = String::new();
    for r in &all {
        let line: Vec<String> = r
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(i, (c, &w))| {
                if i == 0 {
                    format!("{c:<w$}")
                } else {
                    format!("{c:>w$}")
                }
            })
            .collect();
        s.push_str(line.join("  ").trim_end());
        s.push('\n');
    }
    s
}

pub fn run(args: &FaultsArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    if args.seeds == 0 {
        return Err(CliError::Input("--seeds must be at least 1".into()));
    }
    let missions = (1..=args.seeds)
        .map(|seed| {
            load_with_faults(
                &args.scenario,
                Some(seed),
                crate::input::mission_flags!(args),
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let scenario = &missions[0];
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let start = Instant::now();
    let rows = matrix(&missions, threads)
        .map_err(|e| CliError::Input(format!("{}: {e}", args.scenario.display())))?;
    let wall = start.elapsed().as_secs_f64();
    write!(out, "{}", table(&rows))?;
    let runs: usize = rows.iter().map(|r| r.runs).sum();
    writeln!(
        out,
        "# {} missions ({} seeds x {} profiles) in {wall:.1} s; comms.max_delay = {} s, resend_period = {} s",
        runs,
        args.seeds,
        rows.len(),
        scenario.params.comms.max_delay,
        scenario.params.comms.resend_period
    )?;
    if let Some(path) = &args.out {
        std::fs::write(path, csv(&rows))
            .map_err(|e| CliError::Input(format!("cannot write {}: {e}", path.display())))?;
    }
    // The guarantee: within the bound, every mission completes and checks.
    let broken = rows
        .iter()
        .any(|r| r.within_bound && (r.failed > 0 || r.check_failures > 0));
    Ok(if broken { EXIT_FAILURE } else { EXIT_OK })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_within_bound_profile_is_within_at_every_tick() {
        for dt in [0.05, 0.1, 0.25, 0.3] {
            for max_delay in [0.0, 0.1, 0.3, 0.5, 1.0, 2.0, 7.3] {
                for resend_period in [0.05, 0.2, 0.25, 0.5] {
                    let comms = CommsParams {
                        max_delay,
                        resend_period,
                    };
                    let p = within_bound_profile(&comms, dt);
                    assert!(
                        p.within_bound(&comms, dt),
                        "dt {dt}, max_delay {max_delay}, resend {resend_period}: {:?}",
                        p.beyond_bound(&comms, dt)
                    );
                    // It uses the bound: at least half of its ticks go to faults.
                    let bound = ticks_covering(max_delay, dt);
                    let used = 2 * ticks_covering(p.delay_max, dt)
                        + p.burst.unwrap() as u64 * ticks_covering(resend_period, dt).max(1);
                    assert!(
                        used + ticks_covering(resend_period, dt).max(1) > bound,
                        "{p:?}"
                    );
                }
            }
        }
    }
}
