//! The command-line grammar. Names here are contracts (docs/cli.md): add, never rename.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "tether",
    version,
    about = "Online planning for a fuel-constrained UAV with a mobile refuelling UGV"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Phase 1: plan the tour and its refuel sites for a scenario.
    Plan(PlanArgs),
    /// Fly a mission in-process (world, UAV and UGV in lockstep) and print its summary.
    Sim(SimArgs),
    /// Fly a mission as three processes (world, UAV, UGV) over Zenoh on this machine.
    Run(RunArgs),
    /// Run the world process of a distributed mission (docs/cli.md, "Processes").
    World(world_sim::shell::WorldArgs),
    /// Run an agent process of a distributed mission.
    #[command(subcommand)]
    Agent(AgentKind),
    /// The study: a grid of missions flown with every policy; runs.csv, summary.csv, plots.
    Sweep(SweepArgs),
    /// How two studies of the same missions differ (say, at two ticks), policy by policy.
    SweepDiff(SweepDiffArgs),
    /// Compare policies on your own scenario: N missions of it, flown by each policy, paired.
    Compare(CompareArgs),
    /// Draw a mission's picture (SVG) from its event log.
    Render(RenderArgs),
    /// Write a self-contained HTML page that replays a mission from its event log.
    Replay(ReplayArgs),
    /// Write a mission's event log as an MCAP file with ROS 2 messages (Foxglove, ros2 bag).
    Export(ExportArgs),
    /// The fault matrix: fly a scenario under fault profiles within and beyond its radio bound.
    Faults(FaultsArgs),
    /// Check an event log against the rules of the mission it records.
    Check(CheckArgs),
    /// The best mission time on the mission's tour with the true (hidden) costs, its refuel
    /// sites and the physical lower bound: the yardstick studies report gaps against.
    Optimum(OptimumArgs),
    /// Solve a TSPLIB EUC_2D instance and print one JSON line.
    Tsp(TspArgs),
    /// Benchmarks that print measured figures.
    Bench(BenchArgs),
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Scenario file (TOML, see docs/scenario.md).
    pub scenario: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    #[command(flatten)]
    pub policy: world_sim::PolicyArgs,
}

#[derive(Debug, Args)]
pub struct SimArgs {
    /// Scenario file (TOML, see docs/scenario.md).
    pub scenario: PathBuf,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write the event log (JSON Lines, docs/events.md) to this file.
    #[arg(long)]
    pub events: Option<PathBuf>,
    #[command(flatten)]
    pub faults: world_sim::FaultArgs,
    #[command(flatten)]
    pub limits: world_sim::LimitArgs,
    #[command(flatten)]
    pub policy: world_sim::PolicyArgs,
    #[command(flatten)]
    pub draw: DrawArgs,
}

/// What `sim` and `run` draw from the mission's log once it has ended (`crate::drawn`).
#[derive(Debug, Clone, Default, Args)]
pub struct DrawArgs {
    /// Also draw the mission picture (SVG, as `tether render`) to this file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Also write the replay page (HTML, as `tether replay`) to this file.
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
pub enum AgentKind {
    /// The UAV agent.
    Uav(protocol::cli::AgentArgs),
    /// The UGV agent.
    Ugv(protocol::cli::AgentArgs),
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario file (TOML, see docs/scenario.md).
    pub scenario: PathBuf,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// lockstep: deterministic, every tick waits for all; realtime: the world follows the clock.
    #[arg(long, value_enum, default_value = "lockstep")]
    pub mode: protocol::wire::Mode,
    /// Real-time factor in realtime mode (1 = real time, 10 = ten times faster).
    #[arg(long, default_value_t = 1.0, value_parser = protocol::cli::rtf)]
    pub rtf: f64,
    /// Write the event log (JSON Lines) to this file (the world process writes it).
    #[arg(long)]
    pub events: Option<PathBuf>,
    /// Mission id (default: one unique to this run, so parallel runs never cross).
    #[arg(long)]
    pub mission: Option<String>,
    /// Realtime only: SIGKILL a process at a sim time, ROLE@T with ROLE world, uav or ugv
    /// (repeatable). A scripted death does not stop the run.
    #[arg(long, value_name = "ROLE@T")]
    pub kill: Vec<String>,
    /// Realtime only: start a new ugv-agent at a sim time, ugv@T (killing the old one if it
    /// still runs). It resynchronises from the world and the UAV.
    #[arg(long, value_name = "ROLE@T")]
    pub restart: Vec<String>,
    /// Seconds each process waits for the others to appear; in real time also how long a lost
    /// ugv-agent has to be replaced before the mission ends.
    #[arg(long, default_value_t = 30.0, value_parser = protocol::cli::timeout_seconds)]
    pub join_timeout: f64,
    #[command(flatten)]
    pub faults: world_sim::FaultArgs,
    #[command(flatten)]
    pub limits: world_sim::LimitArgs,
    #[command(flatten)]
    pub ros2: protocol::ros2_bus::Ros2Args,
    #[command(flatten)]
    pub policy: world_sim::PolicyArgs,
    #[command(flatten)]
    pub draw: DrawArgs,
}

#[derive(Debug, Args)]
pub struct FaultsArgs {
    /// Scenario file (TOML); its [comms] bound shapes the profiles, its [faults] is a row.
    pub scenario: PathBuf,
    /// Missions per profile: the scenario under seeds 1..=N.
    #[arg(long, default_value_t = 200)]
    pub seeds: u64,
    /// Also write the table as CSV to this file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub faults: world_sim::FaultArgs,
    #[command(flatten)]
    pub limits: world_sim::LimitArgs,
    #[command(flatten)]
    pub policy: world_sim::PolicyArgs,
}

/// `tether compare` (docs/cli.md): a one-cell `sweep --scenario`, with the policy flags of
/// `sim`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario file (TOML, see docs/scenario.md).
    pub scenario: PathBuf,
    /// Missions: the scenario under N seeds, drawn as `tether sweep --scenario` draws them.
    #[arg(long, default_value_t = 10)]
    pub seeds: u32,
    /// Policies, comma-separated [default: paper,offline,reserve,clairvoyant,tether; reserve
    /// only when the scenario or --reserve-per-target/--expected-cost declare its reserve].
    #[arg(long, value_name = "LIST")]
    pub policy: Option<String>,
    /// The policy the others are paired against [default: paper if flown, else the first].
    #[arg(long, value_name = "POLICY")]
    pub baseline: Option<planner_core::Policy>,
    /// Fuel units: the declared prior on a target's processing cost (overrides
    /// planner.expected_cost).
    #[arg(long, value_name = "FUEL")]
    pub expected_cost: Option<f64>,
    /// Fuel units Phase 1 sets aside per target under `reserve` (overrides
    /// planner.reserve_per_target).
    #[arg(long, value_name = "FUEL")]
    pub reserve_per_target: Option<f64>,
    /// Also write the table as CSV to this file.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Also write every run (runs.csv's columns, with each mission's seed) to this file.
    #[arg(long, value_name = "FILE")]
    pub runs: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `tether sweep` (docs/sweep.md). Axes take lists and ranges: 10,50,100 or 10..100:10.
#[derive(Debug, Default, Args)]
pub struct SweepArgs {
    /// Target counts [default: 10..100:10].
    #[arg(long, conflicts_with = "merge")]
    pub targets: Option<String>,
    /// UAV fuel capacities, fuel units [default: 50..500:50].
    #[arg(long, conflicts_with = "merge")]
    pub capacity: Option<String>,
    /// UGV speed / UAV speed [default: 0.2..1.0:0.1].
    #[arg(long, conflicts_with = "merge")]
    pub ratio: Option<String>,
    /// Largest processing cost as a fraction of the tank [default: 0.25].
    #[arg(long, conflicts_with = "merge")]
    pub cost_scale: Option<String>,
    /// Hidden cost models, comma-separated: uniform, exponential, lognormal, bimodal, each
    /// with the uniform model's mean at the cost scale (docs/sweep.md) [default: uniform].
    #[arg(long, conflicts_with = "merge")]
    pub cost_model: Option<String>,
    /// Missions per cell [default: 10].
    #[arg(long, conflicts_with = "merge")]
    pub seeds: Option<u32>,
    /// The first mission's seed index in each cell: a study with --seed-offset 10 --seeds 10
    /// flies missions 10..19, none of those of the default 0..9 [default: 0].
    #[arg(long, value_name = "K", conflicts_with = "merge")]
    pub seed_offset: Option<u32>,
    /// Policies, comma-separated [default: paper,offline,reserve,clairvoyant,tether].
    #[arg(long, conflicts_with = "merge")]
    pub policy: Option<String>,
    /// The policy the others are paired against [default: paper if flown, else the first].
    #[arg(long, value_name = "POLICY", conflicts_with = "merge")]
    pub baseline: Option<planner_core::Policy>,
    /// A scenario file as the base of every mission: the axes given override its fields, the
    /// others keep the file's values (docs/sweep.md).
    #[arg(long, value_name = "FILE", conflicts_with = "merge")]
    pub scenario: Option<PathBuf>,
    /// m, side of the square area [default: 50].
    #[arg(long, conflicts_with = "merge")]
    pub area: Option<f64>,
    /// s per tick [default: 0.1].
    #[arg(long, conflicts_with = "merge")]
    pub dt: Option<f64>,
    /// The declared priors (planner.expected_cost, planner.reserve_per_target) as a multiple
    /// of the true mean and maximum cost [default: 1].
    #[arg(long, conflicts_with_all = ["merge", "prior"])]
    pub prior_bias: Option<f64>,
    /// `none`: declare no prior at all (no planner.expected_cost or planner.reserve_per_target,
    /// as in a user's own scenario; with --scenario the file's are removed).
    #[arg(long, value_name = "none", value_parser = ["none"], conflicts_with = "merge")]
    pub prior: Option<String>,
    /// m, the candidate spacing of each mission's optimum (runs.csv's `optimum`; tether
    /// optimum --spacing) [default: 0.25].
    #[arg(long, value_name = "M", value_parser = positive_metres, conflicts_with = "merge")]
    pub optimum_spacing: Option<f64>,
    /// `tether`'s cut margin for every mission (planner.tether_margin; docs/policies.md)
    /// [default: the file's, else 1.3].
    #[arg(long, value_name = "X", conflicts_with = "merge")]
    pub tether_margin: Option<f64>,
    /// `tether`'s budget multiple for moving the site on, for every mission
    /// (planner.tether_extend; 0: never) [default: the file's, else 2].
    #[arg(long, value_name = "X", conflicts_with = "merge")]
    pub tether_extend: Option<f64>,
    /// `tether`'s budget multiple for moving the site back early, for every mission
    /// (planner.tether_shorten; 0: never) [default: the file's, else 1.3].
    #[arg(long, value_name = "X", conflicts_with = "merge")]
    pub tether_shorten: Option<f64>,
    /// s: `tether`'s patience for the UGV when it moves the site on, for every mission
    /// (planner.tether_patience) [default: the file's, else a quarter of the refuel time, 2.5].
    #[arg(long, value_name = "S", conflicts_with = "merge")]
    pub tether_patience: Option<f64>,
    /// s: how much sooner a nearer site must be predicted than the furthest for `tether` to
    /// move its site on less far, for every mission (planner.tether_lookahead; 0: always the
    /// furthest) [default: the file's, else half the refuel time, 5].
    #[arg(long, value_name = "S", conflicts_with = "merge")]
    pub tether_lookahead: Option<f64>,
    /// Observed targets `tether` counts the declared prior as when it learns its cost
    /// estimate, for every mission (planner.tether_prior_weight; 0: the prior only until the
    /// first target finishes) [default: the file's, else 4].
    #[arg(long, value_name = "N", conflicts_with = "merge")]
    pub tether_prior_weight: Option<f64>,
    /// Abandonments of a target `tether` retries inside an ordinary segment before the paper's
    /// retry on the target, for every mission (planner.tether_inline_retries, a whole number;
    /// 0: on the target from the first) [default: the file's, else 1].
    #[arg(long, value_name = "N", conflicts_with = "merge")]
    pub tether_inline_retries: Option<f64>,
    /// Targets `tether` must see finish before the largest cost among them caps its budget per
    /// target when it moves the site on, where no largest cost is declared, for every mission
    /// (planner.tether_bound_after, a whole number; 0: no cap) [default: the file's, else 3].
    #[arg(long, value_name = "N", conflicts_with = "merge")]
    pub tether_bound_after: Option<f64>,
    /// Output folder.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Fly only the K-th of N shares of the runs: K/N (1-based), or `slurm` for this task's
    /// share of a Slurm job array; writes study.json and runs.csv only.
    #[arg(long, value_name = "K/N", conflicts_with = "merge")]
    pub shard: Option<String>,
    /// Combine shard folders (each with its study.json and runs.csv) into the files one run
    /// writes.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    pub merge: Vec<PathBuf>,
    /// Also write each mission's scenario file here (fly one with tether sim FILE --policy P).
    #[arg(long, value_name = "DIR", conflicts_with = "merge")]
    pub write_scenarios: Option<PathBuf>,
}

/// `tether sweep-diff` (docs/sweep.md, "Comparing two studies").
#[derive(Debug, Args)]
pub struct SweepDiffArgs {
    /// The first study: its folder, or its runs.csv.
    pub a: PathBuf,
    /// The second study, of the same grid and seeds (it may differ in --dt, the priors or the
    /// tether knobs, which do not change the missions).
    pub b: PathBuf,
    /// Also write the table as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
}

/// `tether optimum` (docs/cli.md). It reads the scenario's hidden costs, as `clairvoyant`
/// does: a reference for studies, not a plan a UAV could make.
#[derive(Debug, Args)]
pub struct OptimumArgs {
    /// Scenario file (TOML, see docs/scenario.md).
    pub scenario: PathBuf,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// m, the largest gap between candidate refuel sites along an edge.
    #[arg(long, default_value_t = planner_core::optimum::DEFAULT_SPACING_M, value_parser = positive_metres)]
    pub spacing: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// A flag that must be a positive, finite number of metres.
pub fn positive_metres(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("{s:?} is not a positive number of metres")),
    }
}

/// `tether replay` (docs/replay.md).
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Event log (JSON Lines) of a mission.
    pub events: PathBuf,
    /// HTML file to write.
    #[arg(short, long)]
    pub out: PathBuf,
}

/// `tether export` (docs/ros2.md).
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// Event log (JSON Lines) of a mission.
    pub events: PathBuf,
    /// MCAP file to write (ROS 2 profile: ros2msg schemas, CDR messages, log time = mission
    /// time).
    #[arg(short, long)]
    pub out: PathBuf,
}

/// `tether render` (docs/render.md).
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Event log (JSON Lines) of a mission.
    pub events: PathBuf,
    /// SVG file to write.
    #[arg(short, long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Event log (JSON Lines).
    pub events: PathBuf,
    /// Also hold the log to tether's own tick model: every state line exactly `dt` apart, a
    /// tick's burn exact, processing counted in whole ticks, the UGV still under a landed UAV
    /// (docs/events.md). Without it the physics is judged by inequalities over each interval,
    /// so a log from any implementation of the same rules passes.
    #[arg(long)]
    pub strict: bool,
}

#[derive(Debug, Args)]
pub struct TspArgs {
    /// TSPLIB file with EDGE_WEIGHT_TYPE EUC_2D.
    pub file: PathBuf,
    /// Wall-clock budget in ms; without it the deterministic mission budget is used.
    #[arg(long)]
    pub time_ms: Option<u64>,
    /// Seed of the search's kicks.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub which: BenchKind,
}

#[derive(Debug, Subcommand)]
pub enum BenchKind {
    /// TSP quality and time on every TSPLIB instance with a known optimum.
    Tsp(BenchTspArgs),
    /// Online planner decision cost per tick and in-process engine speed.
    Online(BenchOnlineArgs),
    /// Zenoh round trip between two processes, lockstep ticks/s of tether run, peak RSS.
    Transport(BenchTransportArgs),
    /// The echoing end of `bench transport` (started by it).
    #[command(hide = true)]
    Pong(PongArgs),
}

#[derive(Debug, Args)]
pub struct BenchTransportArgs {
    /// Round trips to time (after 100 to warm up).
    #[arg(long, default_value_t = 5000)]
    pub pings: u64,
}

#[derive(Debug, Args)]
pub struct PongArgs {
    #[command(flatten)]
    pub net: protocol::cli::NetArgs,
    #[arg(long)]
    pub count: u64,
}

#[derive(Debug, Args)]
pub struct BenchOnlineArgs {
    /// The paper-sized scenario to measure (built-in 100- and 20,000-target ones are measured too).
    #[arg(long, default_value = "scenarios/paper.toml")]
    pub scenario: PathBuf,
    /// Seconds of measurement per figure.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
}

#[derive(Debug, Args)]
pub struct BenchTspArgs {
    /// Folder of .tsp files and optimal.txt.
    #[arg(default_value = "../shared/tsplib")]
    pub dir: PathBuf,
    /// Wall-clock budget per instance with n <= 200, ms.
    #[arg(long, default_value_t = 180)]
    pub small_ms: u64,
    /// Wall-clock budget per instance with n > 200, ms.
    #[arg(long, default_value_t = 900)]
    pub large_ms: u64,
    /// Seed of the search's kicks.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also run the deterministic mission budget on instances with n <= this.
    #[arg(long, default_value_t = 101)]
    pub mission_max_n: usize,
}
