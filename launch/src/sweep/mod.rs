//! `tether sweep`: the large-scale study (docs/sweep.md). A grid of missions flown with every
//! policy on the in-process engine, in parallel; runs.csv, summary.csv and SVG plots out.
//!
//! Everything written is a function of the grid alone: seeds come from the cell and the seed
//! index, results are collected in the study's order whatever the threads do, and the files
//! record the canonical command (not the flags as typed), so shards merged give the same bytes
//! as one run.

mod base;
mod cell;
mod checkpoint;
pub(crate) mod diff;
pub(crate) mod grid;
mod plots;
pub(crate) mod record;
mod scenario;
pub(crate) mod stats;
mod study;

use base::FileBase;
pub use base::Given;
use cell::Cell;
use checkpoint::Checkpoint;
use grid::{
    CostModel, Fixed, Grid, Prior, RunSpec, Shard, default_baseline, mission_seed, parse_axis,
    parse_cost_models, parse_policies,
};
use record::Record;
pub(crate) use scenario::cost_bounds;
use scenario::scenario_toml;
use study::Study;

use crate::cli::{Cli, Command, SweepArgs};
use crate::engine::run_mission_with;
use crate::exit::{CliError, EXIT_OK};
use crate::optimum_cmd::Reference;
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use planner_core::optimum;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;
use world_sim::{NullSink, Scenario};

pub const DEFAULT_TARGETS: &str = "10..100:10";
pub const DEFAULT_CAPACITY: &str = "50..500:50";
pub const DEFAULT_RATIO: &str = "0.2..1.0:0.1";
pub const DEFAULT_COST_SCALE: &str = "0.25";
pub const DEFAULT_POLICIES: &str = "paper,offline,reserve,clairvoyant,tether";
/// m, the candidate spacing of a study's optima: `tether optimum`'s.
pub const OPTIMUM_SPACING_M: f64 = optimum::DEFAULT_SPACING_M;

pub fn run(args: &SweepArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    if !args.merge.is_empty() {
        return merge(args, out);
    }
    let grid = grid_of(args).map_err(CliError::Input)?;
    for note in notes(&grid) {
        eprintln!("{note}");
    }
    let shard = match args.shard.as_deref() {
        Some("slurm") => Shard::from_slurm(|k| std::env::var(k).ok()).map_err(CliError::Input)?,
        Some(s) => Shard::parse(s).map_err(CliError::Input)?,
        None => Shard::WHOLE,
    };
    let study = Study::new(&grid, shard);
    // Before minutes of flying: an output folder that cannot be used is known now.
    let checkpoint = prepare_out(&args.out, &study)?;
    if let Some(dir) = &args.write_scenarios {
        write_scenarios(&grid, dir)?;
    }
    let policies = grid.policies.len();
    let runs: Vec<RunSpec> = grid
        .runs()
        .into_iter()
        .filter(|r| shard.takes(r, policies) && !checkpoint.done.contains_key(&r.index))
        .collect();
    let resumed = checkpoint.done.len();
    if resumed > 0 {
        writeln!(
            out,
            "resuming {}: {resumed} runs already flown, {} to go",
            args.out.display(),
            runs.len()
        )?;
    }
    let threads = args.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::Input(format!("--threads: {e}")))?;
    let start = Instant::now();
    let flown = fly_all(&pool, &grid, &runs, Some(&checkpoint)).map_err(CliError::Input)?;
    let wall = start.elapsed().as_secs_f64();
    let mut records: Vec<Record> = checkpoint.done.values().cloned().collect();
    records.extend(flown);
    records.sort_by_key(|r| r.run);
    write_file(&args.out.join("runs.csv"), &runs_csv(&records))?;
    if shard == Shard::WHOLE {
        write_outputs(&grid, &study, &records, &args.out, out)?;
    } else {
        writeln!(
            out,
            "shard {}/{}: wrote {} (merge the shards with tether sweep --merge DIR... --out DIR)",
            shard.k,
            shard.n,
            args.out.join("runs.csv").display()
        )?;
    }
    checkpoint.remove().map_err(CliError::Input)?;
    let missions = runs.len() as f64 / policies as f64;
    writeln!(
        out,
        "{} ({} x {}) in {:.1} s on {} threads: {:.1} missions/s, {:.1} runs/s",
        plural(runs.len(), "run"),
        plural(missions as usize, "mission"),
        plural(policies, "policy"),
        wall,
        pool.current_num_threads(),
        missions / wall,
        runs.len() as f64 / wall
    )?;
    Ok(EXIT_OK)
}

/// Flies `runs` in parallel, each finished one appended to the checkpoint (if any) at once.
pub(crate) fn fly_all(
    pool: &rayon::ThreadPool,
    grid: &Grid,
    runs: &[RunSpec],
    checkpoint: Option<&Checkpoint>,
) -> Result<Vec<Record>, String> {
    let bar = ProgressBar::new(runs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs, {per_sec}, eta {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    // One optimum per mission, whichever policy's run gets there first.
    let references: Vec<OnceLock<Option<Reference>>> =
        (0..grid.missions()).map(|_| OnceLock::new()).collect();
    let per = grid.policies.len();
    let records = pool.install(|| {
        runs.par_iter()
            .map(|r| {
                let rec = fly(grid, r, &references[r.index / per])?;
                if let Some(c) = checkpoint {
                    c.record(&rec)?;
                }
                bar.inc(1);
                Ok(rec)
            })
            .collect::<Result<Vec<Record>, String>>()
    });
    bar.finish_and_clear();
    records
}

/// The files a study writes (and the checkpoint it resumes from).
const STUDY_FILES: [&str; 4] = ["runs.csv", "summary.csv", "paired.csv", checkpoint::FILE];

/// Makes the output folder ready for `study`: a new one gets its study.json; one that holds this
/// very study (an interrupted run) is resumed; one that holds another study's files is refused.
fn prepare_out(dir: &Path, study: &Study) -> Result<Checkpoint, CliError> {
    claim_out(dir, study)?;
    Checkpoint::open(dir).map_err(CliError::Input)
}

/// Claims `dir` for `study`: refuses it when it holds another study's files, else makes sure
/// it exists and holds the study's study.json.
fn claim_out(dir: &Path, study: &Study) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::Input(format!("cannot create {}: {e}", dir.display())))?;
    match Study::read(dir).map_err(CliError::Input)? {
        Some(there) if there == *study => {}
        Some(there) => {
            let what = if there.version != study.version {
                format!("tether {}", there.version)
            } else if there.command != study.command {
                format!("`{}`", there.command)
            } else {
                format!("shard {}", there.shard.as_deref().unwrap_or("none"))
            };
            return Err(CliError::Input(format!(
                "{} holds another study's files ({what}; this is `{}`{}): give another --out, or remove them",
                dir.display(),
                study.command,
                study
                    .shard
                    .as_deref()
                    .map(|s| format!(", shard {s}"))
                    .unwrap_or_default()
            )));
        }
        None => {
            if let Some(f) = STUDY_FILES.iter().find(|f| dir.join(f).exists()) {
                return Err(CliError::Input(format!(
                    "{} holds a {f} without a study.json (another study, or an older version's): give another --out, or remove it",
                    dir.display()
                )));
            }
            write_file(&dir.join(study::FILE), &study.to_text())?;
        }
    }
    Ok(())
}

/// The grid the flags describe (defaults: the paper's study; with `--scenario`, the file's own
/// values).
pub fn grid_of(args: &SweepArgs) -> Result<Grid, String> {
    grid_with_priors(args, None, None)
}

/// As [`grid_of`], with `planner.expected_cost` and `planner.reserve_per_target` set in every
/// mission of a `--scenario` study (`tether compare`'s policy flags).
pub fn grid_with_priors(
    args: &SweepArgs,
    expected_cost: Option<f64>,
    reserve_per_target: Option<f64>,
) -> Result<Grid, String> {
    let given = Given {
        targets: args.targets.is_some(),
        capacity: args.capacity.is_some(),
        ratio: args.ratio.is_some(),
        cost_scale: args.cost_scale.is_some(),
        dt: args.dt.is_some(),
        expected_cost,
        reserve_per_target,
    };
    let base = match &args.scenario {
        Some(path) => {
            if args.area.is_some() {
                return Err("--area: with --scenario the area is the scenario file's".into());
            }
            Some(Box::new(FileBase::load(path, given)?))
        }
        None => None,
    };
    let prior = match (args.prior_bias, args.prior.is_some(), &base) {
        (Some(b), _, _) => Prior::Bias(b),
        (None, true, _) => Prior::None,
        (None, false, Some(_)) => Prior::File,
        (None, false, None) => Prior::Bias(1.0),
    };
    let (area, dt, base_seed) = match &base {
        Some(b) => (
            b.scenario.area.width,
            args.dt.unwrap_or(b.scenario.sim.dt),
            Some(b.scenario.seed),
        ),
        None => (args.area.unwrap_or(50.0), args.dt.unwrap_or(0.1), None),
    };
    let fixed = Fixed {
        area,
        dt,
        prior,
        base_seed,
        tether: grid::TetherKnobs {
            margin: args.tether_margin,
            extend: args.tether_extend,
            shorten: args.tether_shorten,
            patience: args.tether_patience,
            lookahead: args.tether_lookahead,
            prior_weight: args.tether_prior_weight,
            inline_retries: args.tether_inline_retries,
            bound_after: args.tether_bound_after,
        },
    };
    check_fixed(&fixed)?;
    let seeds = args.seeds.unwrap_or(10);
    if seeds == 0 {
        return Err("--seeds must be at least 1".into());
    }
    let policies = parse_policies(args.policy.as_deref().unwrap_or(DEFAULT_POLICIES))?;
    let baseline = args.baseline.unwrap_or_else(|| default_baseline(&policies));
    if !policies.contains(&baseline) {
        return Err(format!(
            "--baseline {baseline} is not among the policies flown (--policy {})",
            policies
                .iter()
                .map(|p| p.as_str())
                .collect::<Vec<_>>()
                .join(",")
        ));
    }
    let mut grid = grid_with(args, base, policies, seeds, fixed)?;
    grid.baseline = baseline;
    check_missions(&grid)?;
    Ok(grid)
}

fn check_fixed(f: &Fixed) -> Result<(), String> {
    for (field, flag, v) in f.tether.given() {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("{flag} must be a non-negative number, got {v}"));
        }
        planner_core::PlannerParams::check_knob(field, v).map_err(|e| e.to_string())?;
    }
    if let Prior::Bias(b) = f.prior
        && !(b.is_finite() && b >= 0.0)
    {
        return Err(format!(
            "--prior-bias must be a non-negative factor, got {b}"
        ));
    }
    if !(f.area.is_finite() && f.area > 0.0) {
        return Err(format!(
            "--area must be a positive number of metres, got {}",
            f.area
        ));
    }
    if !(f.dt.is_finite() && f.dt > 0.0) {
        return Err(format!(
            "--dt must be a positive number of seconds, got {}",
            f.dt
        ));
    }
    Ok(())
}

/// The axes: each as given, else the base file's own value, else the paper study's default.
fn grid_with(
    args: &SweepArgs,
    base: Option<Box<FileBase>>,
    policies: Vec<planner_core::Policy>,
    seeds: u32,
    fixed: Fixed,
) -> Result<Grid, String> {
    let own = base.as_ref().map(|b| b.own_cell());
    let axis = |flag: &str, v: &Option<String>, default: &str, own: Option<f64>| match (v, own) {
        (Some(text), _) => parse_axis(flag, text),
        (None, Some(x)) => Ok(vec![x]),
        (None, None) => parse_axis(flag, default),
    };
    let targets = axis(
        "--targets",
        &args.targets,
        DEFAULT_TARGETS,
        own.map(|c| c.targets as f64),
    )?
    .into_iter()
    .map(|t| {
        if (1.0..=100_000.0).contains(&t) && t.fract() == 0.0 {
            Ok(t as u32)
        } else {
            Err(format!(
                "--targets: {t} is not a whole number of targets in 1..=100000"
            ))
        }
    })
    .collect::<Result<Vec<u32>, String>>()?;
    let capacity = axis(
        "--capacity",
        &args.capacity,
        DEFAULT_CAPACITY,
        own.map(|c| c.capacity),
    )?;
    let ratio = axis("--ratio", &args.ratio, DEFAULT_RATIO, own.map(|c| c.ratio))?;
    let cost_scale = axis(
        "--cost-scale",
        &args.cost_scale,
        DEFAULT_COST_SCALE,
        own.map(|c| c.cost_scale),
    )?;
    for (flag, values) in [("--capacity", &capacity), ("--ratio", &ratio)] {
        if let Some(v) = values.iter().find(|v| **v <= 0.0) {
            return Err(format!("{flag}: {v} must be positive"));
        }
    }
    if let Some(v) = cost_scale.iter().find(|v| **v < 0.0) {
        return Err(format!("--cost-scale: {v} must not be negative"));
    }
    let cost_model = match (&args.cost_model, &base) {
        (Some(_), Some(_)) if args.cost_scale.is_none() => {
            return Err(
                "--cost-model: with --scenario a cost model needs --cost-scale (the file's own \
                 model has no scale to keep the mean of)"
                    .into(),
            );
        }
        (Some(text), _) => parse_cost_models(text)?,
        (None, Some(_)) if args.cost_scale.is_none() => vec![CostModel::File],
        (None, _) => vec![CostModel::Uniform],
    };
    let seed_offset = args.seed_offset.unwrap_or(0);
    if seed_offset.checked_add(seeds).is_none() {
        return Err(format!(
            "--seed-offset {seed_offset} with --seeds {seeds} runs past the last seed index {}",
            u32::MAX
        ));
    }
    Ok(Grid {
        targets,
        capacity,
        ratio,
        cost_scale,
        cost_model,
        seed_offset,
        optimum_spacing: args.optimum_spacing.unwrap_or(OPTIMUM_SPACING_M),
        baseline: default_baseline(&policies),
        seeds,
        policies,
        fixed,
        base,
    })
}

/// Catches a grid the scenario rules or a policy refuse before flying any of it: the first
/// cell's mission under every policy.
fn check_missions(grid: &Grid) -> Result<(), String> {
    let cell = grid.cells()[0];
    for &policy in &grid.policies {
        let text = mission_toml(grid, &cell, 0, 1, policy);
        let s =
            Scenario::from_toml_str(&text, "the sweep's scenario").map_err(|e| e.to_string())?;
        world_sim::limit_args::check_ticks(&s, world_sim::limit_args::MAX_TICKS)?;
        s.params.planner.check_declared().map_err(|e| {
            format!("{e}; in a study, --prior-bias B declares B times the cost model's mean and largest cost")
        })?;
    }
    Ok(())
}

/// Notes on a grid that is flown as given but outside what the paper studied.
pub fn notes(grid: &Grid) -> Vec<String> {
    grid.ratio
        .iter()
        .filter(|r| !(0.2..=1.0).contains(*r))
        .map(|r| {
            format!(
                "note: ratio {r} is outside the paper's range 0.2-1.0 (the UGV {} the UAV); flown as given",
                if *r > 1.0 { "faster than" } else { "far slower than" }
            )
        })
        .collect()
}

/// Flies one run (a mission the planner refuses is a failed run, not an error); `reference`
/// holds the mission's tour, optimum and lower bound (`None`: the mission has no tour) once any
/// of its runs computed them. Every policy's Phase 1 cuts that tour instead of solving the TSP
/// again, and `clairvoyant` flies that optimum when it was computed at the spacing its Phase 1
/// uses, instead of computing it again.
fn fly(
    grid: &Grid,
    r: &RunSpec,
    reference: &OnceLock<Option<Reference>>,
) -> Result<Record, String> {
    let text = mission_toml(grid, &r.cell, r.seed_index, r.seed, r.policy);
    let scenario = Scenario::from_toml_str(&text, &scenario::file_name(&r.cell, r.seed_index))
        .map_err(|e| e.to_string())?;
    let reference = reference
        .get_or_init(|| crate::optimum_cmd::reference(&scenario, grid.optimum_spacing).ok());
    let shared = reference
        .as_ref()
        .filter(|_| grid.optimum_spacing == OPTIMUM_SPACING_M)
        .and_then(|x| x.optimum.as_ref());
    let known = crate::engine::Known {
        optimum: shared,
        tour: reference.as_ref().map(|x| x.order.as_slice()),
    };
    let summary = match run_mission_with(&scenario, &mut NullSink, known) {
        Ok(s) => s,
        Err(e) => world_sim::Summary::unplannable(scenario.params.targets.len(), e.to_string()),
    };
    let times = reference.as_ref().map_or((f64::NAN, f64::NAN), |x| {
        let best = x.optimum.as_ref().map_or(f64::NAN, |o| o.mission_time);
        (best, x.lower_bound)
    });
    Ok(Record::new(
        r,
        grid.fixed.area,
        grid.fixed.dt,
        &summary,
        times,
    ))
}

/// An axis as the shortest text that parses back to the same values.
fn axis_text(values: &[f64]) -> String {
    let list = || {
        values
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    if values.len() >= 3 {
        let step = ((values[1] - values[0]) * 1e9).round() / 1e9;
        let range = format!("{}..{}:{}", values[0], values[values.len() - 1], step);
        if parse_axis("", &range).ok().as_deref() == Some(values) {
            return range;
        }
    }
    list()
}

/// The command that reproduces the study, flags in a fixed order and defaults spelled out (with
/// `--scenario`, only the axes given: the others are the file's).
pub fn canonical_command(g: &Grid) -> String {
    let targets: Vec<f64> = g.targets.iter().map(|&t| t as f64).collect();
    let policies = g
        .policies
        .iter()
        .map(|p| p.as_str())
        .collect::<Vec<_>>()
        .join(",");
    let baseline = if g.baseline == default_baseline(&g.policies) {
        String::new()
    } else {
        format!(" --baseline {}", g.baseline)
    };
    let Some(base) = &g.base else {
        return format!(
            "tether sweep --targets {} --capacity {} --ratio {} --cost-scale {}{} --seeds {}{} --policy {}{baseline} --area {} --dt {}{}",
            axis_text(&targets),
            axis_text(&g.capacity),
            axis_text(&g.ratio),
            axis_text(&g.cost_scale),
            cost_model_flag(g),
            g.seeds,
            seed_offset_flag(g),
            policies,
            g.fixed.area,
            g.fixed.dt,
            prior_flag(g.fixed.prior) + &optimum_spacing_flag(g) + &tether_flags(g),
        );
    };
    let given = base.given;
    let mut s = format!("tether sweep --scenario {}", base.path.display());
    for (on, flag, values) in [
        (given.targets, "--targets", &targets),
        (given.capacity, "--capacity", &g.capacity),
        (given.ratio, "--ratio", &g.ratio),
        (given.cost_scale, "--cost-scale", &g.cost_scale),
    ] {
        if on {
            s.push_str(&format!(" {flag} {}", axis_text(values)));
        }
    }
    s.push_str(&format!(
        "{} --seeds {}{} --policy {policies}{baseline}",
        cost_model_flag(g),
        g.seeds,
        seed_offset_flag(g)
    ));
    if given.dt {
        s.push_str(&format!(" --dt {}", g.fixed.dt));
    }
    s.push_str(&prior_flag(g.fixed.prior));
    s.push_str(&optimum_spacing_flag(g));
    s.push_str(&tether_flags(g));
    s
}

/// ` --tether-margin X --tether-extend Y ...`, those given only.
fn tether_flags(g: &Grid) -> String {
    g.fixed
        .tether
        .given()
        .iter()
        .map(|(_, flag, v)| format!(" {flag} {v}"))
        .collect()
}

/// ` --cost-model A,B`, or nothing for the default (uniform, or a base file's own model), so
/// studies flown before the axis existed keep their command.
fn cost_model_flag(g: &Grid) -> String {
    g.cost_models_given().map_or(String::new(), |models| {
        let names: Vec<&str> = models.iter().map(|m| m.as_str()).collect();
        format!(" --cost-model {}", names.join(","))
    })
}

/// ` --optimum-spacing M`, or nothing for the default.
fn optimum_spacing_flag(g: &Grid) -> String {
    if g.optimum_spacing == OPTIMUM_SPACING_M {
        String::new()
    } else {
        format!(" --optimum-spacing {}", g.optimum_spacing)
    }
}

/// ` --seed-offset K`, or nothing for 0.
fn seed_offset_flag(g: &Grid) -> String {
    match g.seed_offset {
        0 => String::new(),
        k => format!(" --seed-offset {k}"),
    }
}

/// ` --prior-bias B` or ` --prior none`; nothing for a base file's own priors.
fn prior_flag(p: Prior) -> String {
    match p {
        Prior::Bias(b) => format!(" --prior-bias {b}"),
        Prior::None => " --prior none".into(),
        Prior::File => String::new(),
    }
}

/// runs.csv: the header row, then one row per run in the study's order.
pub(crate) fn runs_csv(records: &[Record]) -> String {
    let mut s = record::COLUMNS.join(",");
    s.push('\n');
    for r in records {
        s.push_str(&r.to_csv());
        s.push('\n');
    }
    s
}

/// summary.csv, the plots and the headline table: everything after the runs.
fn write_outputs(
    g: &Grid,
    study: &Study,
    records: &[Record],
    dir: &Path,
    out: &mut dyn std::io::Write,
) -> Result<(), CliError> {
    let command = &study.command;
    let mut s = stats::SUMMARY_COLUMNS.to_string();
    s.push('\n');
    s.push_str(&stats::summary_rows(records, &g.policies, g.baseline));
    write_file(&dir.join("summary.csv"), &s)?;
    let mut p = stats::PAIRED_COLUMNS.to_string();
    p.push('\n');
    p.push_str(&stats::paired_rows(records, &g.policies, g.baseline));
    write_file(&dir.join("paired.csv"), &p)?;
    let footer = format!(
        "tether {} · dt {} s · {}\n{command}",
        protocol::VERSION,
        g.fixed.dt,
        plural(g.missions(), "mission")
    );
    for spec in &plots::PLOTS {
        let svg = plots::plot_svg(records, &g.policies, spec, &footer).map_err(CliError::Input)?;
        write_file(&dir.join(spec.file), &svg)?;
    }
    let table = stats::headline_table(
        &stats::headlines(records, &g.policies, g.baseline),
        g.baseline,
    );
    write!(out, "{table}")?;
    writeln!(
        out,
        "wrote {}/runs.csv, summary.csv, paired.csv and {} plots",
        dir.display(),
        plots::PLOTS.len()
    )?;
    Ok(())
}

/// `1 mission`, `2 missions`; `1 policy`, `2 policies`.
pub fn plural(n: usize, one: &str) -> String {
    match (n, one.strip_suffix('y')) {
        (1, _) => format!("1 {one}"),
        (_, Some(stem)) => format!("{n} {stem}ies"),
        _ => format!("{n} {one}s"),
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text)
        .map_err(|e| CliError::Input(format!("cannot write {}: {e}", path.display())))
}

fn write_scenarios(g: &Grid, dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::Input(format!("cannot create {}: {e}", dir.display())))?;
    for cell in g.cells() {
        for i in g.seed_indices() {
            let seed = mission_seed(&cell, &g.fixed, i);
            let text = mission_toml(g, &cell, i, seed, planner_core::Policy::Paper);
            write_file(&dir.join(scenario::file_name(&cell, i)), &text)?;
        }
    }
    Ok(())
}

/// One shard's folder, read back: its study.json and its runs.
struct ShardFile {
    dir: PathBuf,
    study: Study,
    shard: Shard,
    records: Vec<Record>,
}

/// The records of a runs.csv (`path` names it in errors, with the line).
pub(crate) fn parse_runs(path: &Path, text: &str) -> Result<Vec<Record>, String> {
    let at = |n: usize, m: String| format!("{}:{n}: {m}", path.display());
    let mut lines = text.lines();
    if lines.next() != Some(record::COLUMNS.join(",").as_str()) {
        return Err(at(1, "not the runs.csv header of this version".into()));
    }
    lines
        .enumerate()
        .map(|(i, l)| Record::from_csv(l).map_err(|e| at(i + 2, e)))
        .collect()
}

fn read_shard(given: &Path) -> Result<ShardFile, String> {
    let dir = if given.is_dir() {
        given.to_path_buf()
    } else {
        given.parent().unwrap_or(Path::new(".")).to_path_buf()
    };
    let path = dir.join("runs.csv");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if text.starts_with('#') {
        return Err(format!(
            "{}: an older tether's shard (a `#` preamble before the header): fly it again with tether {}",
            path.display(),
            protocol::VERSION
        ));
    }
    let study = Study::read(&dir)?.ok_or_else(|| {
        format!(
            "{}: no study.json beside runs.csv; not a tether sweep shard",
            dir.display()
        )
    })?;
    let shard = match &study.shard {
        Some(s) => {
            Shard::parse(s).map_err(|e| format!("{}: {e}", dir.join(study::FILE).display()))?
        }
        None => Shard::WHOLE,
    };
    let records = parse_runs(&path, &text)?;
    Ok(ShardFile {
        dir,
        study,
        shard,
        records,
    })
}

/// `--merge DIR...`: the shards' runs, checked complete and of one study, written as one run
/// would have written them.
fn merge(args: &SweepArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let files = args
        .merge
        .iter()
        .map(|d| read_shard(d))
        .collect::<Result<Vec<_>, _>>()
        .map_err(CliError::Input)?;
    let first = &files[0];
    for f in &files[1..] {
        if !f.study.same_study(&first.study) {
            return Err(CliError::Input(format!(
                "{} and {} come from different studies (their study.json differ beyond the shard)",
                first.dir.display(),
                f.dir.display()
            )));
        }
    }
    if first.study.version != protocol::VERSION {
        return Err(CliError::Input(format!(
            "{} was written by tether {}, this is {}",
            first.dir.display(),
            first.study.version,
            protocol::VERSION
        )));
    }
    let n = first.shard.n;
    let mut ks: Vec<u32> = files.iter().map(|f| f.shard.k).collect();
    ks.sort_unstable();
    if files.iter().any(|f| f.shard.n != n) || ks != (1..=n).collect::<Vec<_>>() {
        return Err(CliError::Input(format!(
            "the shards given are {} of a study split {n} ways: give each of 1/{n}..{n}/{n} once",
            ks.iter()
                .map(|k| format!("{k}/{n}"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let argv = first.study.command.split_whitespace();
    let grid = match Cli::try_parse_from(argv) {
        Ok(Cli {
            command: Command::Sweep(a),
        }) => grid_of(&a).map_err(CliError::Input)?,
        _ => {
            return Err(CliError::Input(format!(
                "{}: cannot read its command line",
                first.dir.join(study::FILE).display()
            )));
        }
    };
    if !Study::new(&grid, first.shard).same_study(&first.study) {
        return Err(CliError::Input(format!(
            "{}: the study's scenario file {} changed since the shards were flown",
            first.dir.join(study::FILE).display(),
            grid.base
                .as_ref()
                .map_or(String::new(), |b| b.path.display().to_string())
        )));
    }
    let mut records: Vec<Record> = files.into_iter().flat_map(|f| f.records).collect();
    records.sort_by_key(|r| r.run);
    let total = grid.missions() * grid.policies.len();
    let complete = records.len() == total && records.iter().enumerate().all(|(i, r)| r.run == i);
    if !complete {
        return Err(CliError::Input(format!(
            "the shards hold {} runs where the study has {total} (or some run twice): was a shard cut short?",
            records.len()
        )));
    }
    let study = Study::new(&grid, Shard::WHOLE);
    claim_out(&args.out, &study)?;
    write_file(&args.out.join("runs.csv"), &runs_csv(&records))?;
    write_outputs(&grid, &study, &records, &args.out, out)?;
    Ok(EXIT_OK)
}

/// The scenario text of a mission of `grid` flown with `policy`: from the base file when the
/// study has one, else the built-in square.
pub fn mission_toml(
    grid: &Grid,
    cell: &Cell,
    seed_index: u32,
    seed: u64,
    policy: planner_core::Policy,
) -> String {
    match &grid.base {
        Some(base) => base.mission_toml(cell, &grid.fixed, seed, policy),
        None => scenario_toml(cell, &grid.fixed, seed_index, seed, policy),
    }
}
