//! `tether check EVENTS.jsonl`: checks an event log against the rules of the mission it
//! records, from the log alone (docs/events.md is the contract). It shares no state or code with
//! the planner except the UGV's motion model (`ugv_time_to_go`), which is part of the spec.
//!
//! Exit 0 when every rule holds, 1 when something is violated, 2 when the file cannot be read
//! or is not a log.

use crate::cli::CheckArgs;
use crate::exit::{CliError, EXIT_FAILURE, EXIT_OK, read_input};
use crate::trace::parse_log;
use nalgebra::Point2;
use planner_core::AbandonRule;
use planner_core::{Pose, UgvParams, normalize_angle, ugv_time_moving};
use protocol::{Event, LogLine, MissionStatus, UavMode};
use std::collections::BTreeMap;

/// Slack on float comparisons: m, fuel units, s.
const TOL: f64 = 1e-6;

pub fn run(args: &CheckArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let text = read_input(&args.events, "event log")?;
    let lines =
        parse_log(&text).map_err(|e| CliError::Input(format!("{}: {e}", args.events.display())))?;
    let report = check_log_with(&lines, args.strict);
    report.write(out)?;
    Ok(if report.ok() { EXIT_OK } else { EXIT_FAILURE })
}

/// Checks a log held in memory as the world emitted it (`VecSink`), strictly: it comes from
/// tether's own engine.
pub fn check_events(events: Vec<(f64, Event)>) -> Report {
    let lines: Vec<LogLine> = events
        .into_iter()
        .map(|(t, event)| LogLine { t, event })
        .collect();
    check_log_with(&lines, true)
}

/// Checks a log of tether's own engine, with the exact per-tick rules (`--strict`).
pub fn check_log(lines: &[LogLine]) -> Report {
    check_log_with(lines, true)
}

/// The rules of docs/events.md, by the name a violation is reported under.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Rule {
    /// The log's shape: first and last lines, known targets, nothing after the end.
    Structure,
    /// One state line per tick, `dt` apart.
    Ticks,
    UavSpeed,
    FuelBurn,
    FuelDepletion,
    Refuel,
    UgvSpeed,
    Processing,
    Unserviceable,
    /// The paper's invariant, the UAV's side: the site within its fuel along the segment.
    InvariantUav,
    /// The paper's invariant, the UGV's side: the site within the UAV's endurance.
    InvariantUgv,
    Coverage,
    Home,
    Status,
}

impl Rule {
    pub fn as_str(self) -> &'static str {
        match self {
            Rule::Structure => "structure",
            Rule::Ticks => "ticks",
            Rule::UavSpeed => "uav_speed",
            Rule::FuelBurn => "fuel_burn",
            Rule::FuelDepletion => "fuel_depletion",
            Rule::Refuel => "refuel",
            Rule::UgvSpeed => "ugv_speed",
            Rule::Processing => "processing",
            Rule::Unserviceable => "unserviceable",
            Rule::InvariantUav => "invariant_uav",
            Rule::InvariantUgv => "invariant_ugv",
            Rule::Coverage => "coverage",
            Rule::Home => "home",
            Rule::Status => "status",
        }
    }
}

/// What the checker found.
#[derive(Debug, Default)]
pub struct Report {
    /// Violations by rule, with the first few examples.
    pub violations: BTreeMap<&'static str, (usize, Vec<String>)>,
    pub ticks: usize,
    pub events: usize,
    pub processed: usize,
    pub unserviceable: usize,
    /// What `mission_end` says.
    pub status: Option<MissionStatus>,
}

impl Report {
    pub fn ok(&self) -> bool {
        self.violations.is_empty()
    }

    fn flag(&mut self, rule: Rule, what: String) {
        let e = self.violations.entry(rule.as_str()).or_default();
        e.0 += 1;
        if e.1.len() < 5 {
            e.1.push(what);
        }
    }

    pub fn total(&self) -> usize {
        self.violations.values().map(|v| v.0).sum()
    }

    fn write(&self, out: &mut dyn std::io::Write) -> std::io::Result<()> {
        for (rule, (count, examples)) in &self.violations {
            writeln!(out, "VIOLATION {rule}: {count} time(s)")?;
            for e in examples {
                writeln!(out, "  {e}")?;
            }
        }
        if self.ok() {
            writeln!(
                out,
                "check: ok: {} ticks, {} events, mission {}, {} targets processed, {} justly unserviceable",
                self.ticks,
                self.events,
                self.status.map_or("unfinished", |s| s.as_str()),
                self.processed,
                self.unserviceable
            )
        } else {
            writeln!(
                out,
                "check: FAILED: {} violation(s) of {} rule(s)",
                self.total(),
                self.violations.len()
            )
        }
    }
}

/// The mission's public parameters, as `mission_start` records them.
struct Spec {
    dt: f64,
    depot: Point2<f64>,
    targets: Vec<Point2<f64>>,
    uav_speed: f64,
    capacity: f64,
    fuel_per_metre: f64,
    reserve: f64,
    refuel_time: f64,
    ugv: UgvParams,
    radius: f64,
    resume: bool,
}

impl Spec {
    /// The spec `mission_start` records (`None`: the event is another kind).
    fn from_start(e: &Event) -> Option<Spec> {
        let Event::MissionStart {
            dt,
            depot,
            targets,
            uav,
            ugv,
            rendezvous_radius,
            on_abandon,
            ..
        } = e
        else {
            return None;
        };
        Some(Spec {
            dt: *dt,
            depot: Point2::new(depot[0], depot[1]),
            targets: targets.iter().map(|t| Point2::new(t[0], t[1])).collect(),
            uav_speed: uav.speed,
            capacity: uav.fuel_capacity,
            fuel_per_metre: uav.fuel_per_metre,
            reserve: uav.reserve,
            refuel_time: uav.refuel_time,
            ugv: UgvParams {
                accel: ugv.accel,
                pose_noise: ugv.pose_noise,
                lag: ugv.lag,
                ..UgvParams::instant(ugv.speed, ugv.turn_rate, ugv.heading)
            },
            radius: *rendezvous_radius,
            resume: *on_abandon == AbandonRule::Resume,
        })
    }

    fn burn(&self) -> f64 {
        self.uav_speed * self.fuel_per_metre
    }
}

#[derive(Clone, Copy)]
struct UavState {
    t: f64,
    p: Point2<f64>,
    fuel: f64,
    mode: UavMode,
}

/// Everything the checker tracks while reading the log in order.
struct Walk {
    spec: Spec,
    uav: Option<UavState>,
    ugv: Option<Pose>,
    prev_uav: Option<UavState>,
    prev_ugv: Option<Pose>,
    /// m/s: the speed the last `ugv` line logged (an external robot's), if it did.
    ugv_speed: Option<f64>,
    site: Option<Point2<f64>>,
    segment: u32,
    /// Targets of the current segment still to be processed, in order.
    seg_targets: Vec<usize>,
    /// Per target: ticks processed in the current attempt, and in all attempts.
    attempt_ticks: Vec<u64>,
    total_ticks: Vec<u64>,
    /// Per target: seconds processed in earlier attempts; when the current one began.
    earlier_time: Vec<f64>,
    started_at: Option<f64>,
    /// Processing events since the last UAV state line (the mode may have changed between).
    changed: bool,
    /// The last `refuel_done` (s).
    refuel_done_at: Option<f64>,
    /// The exact per-tick rules too (`--strict`).
    strict: bool,
    processing: Option<usize>,
    done: Vec<bool>,
    unserviceable: Vec<bool>,
    landed_at: Option<f64>,
    refuelled: bool,
    /// A landing (UAV state turned `landed`) not yet followed by its `refuel_start`.
    touchdown: Option<f64>,
    /// A `failsafe` was logged: the world landed the UAV where it was.
    failsafe: bool,
    ended: bool,
}

/// Checks every rule of docs/events.md on a parsed log; `strict` adds the engine's own tick
/// model to the physics.
pub fn check_log_with(lines: &[LogLine], strict: bool) -> Report {
    let mut r = Report {
        events: lines.len(),
        ..Report::default()
    };
    let Some(first) = lines.first() else {
        r.flag(Rule::Structure, "the log is empty".into());
        return r;
    };
    let Some(spec) = Spec::from_start(&first.event) else {
        r.flag(
            Rule::Structure,
            "the first line is not mission_start".into(),
        );
        return r;
    };
    let costs = match lines.last().map(|l| &l.event) {
        Some(Event::MissionEnd { costs, status, .. }) => {
            r.status = Some(*status);
            costs.clone()
        }
        _ => {
            r.flag(Rule::Structure, "the last line is not mission_end".into());
            return r;
        }
    };
    let n = spec.targets.len();
    if costs.len() != n {
        r.flag(
            Rule::Structure,
            format!("mission_end lists {} costs for {n} targets", costs.len()),
        );
        return r;
    }
    let mut w = Walk::new(spec, strict);
    let mut tick_t: Option<f64> = None;
    for line in &lines[1..] {
        if w.ended {
            r.flag(
                Rule::Structure,
                format!("t={}: a line after mission_end", line.t),
            );
            break;
        }
        if let Event::Uav { .. } = line.event {
            // A new tick: the previous one is complete, check its invariant.
            if let Some(t) = tick_t {
                w.invariant(t, &mut r);
            }
            tick_t = Some(line.t);
            r.ticks += 1;
        }
        w.event(line, &costs, &mut r);
    }
    if let Some(t) = tick_t {
        w.invariant(t, &mut r);
    }
    w.finish(&costs, &mut r);
    r
}

impl Walk {
    /// At the start: the UAV landed at the depot with a full tank.
    fn new(spec: Spec, strict: bool) -> Self {
        let n = spec.targets.len();
        Walk {
            earlier_time: vec![0.0; n],
            started_at: None,
            changed: false,
            refuel_done_at: None,
            strict,
            spec,
            uav: None,
            ugv: None,
            prev_uav: None,
            prev_ugv: None,
            ugv_speed: None,
            site: None,
            segment: 0,
            seg_targets: Vec::new(),
            attempt_ticks: vec![0; n],
            total_ticks: vec![0; n],
            processing: None,
            done: vec![false; n],
            unserviceable: vec![false; n],
            landed_at: Some(0.0),
            refuelled: true,
            touchdown: None,
            failsafe: false,
            ended: false,
        }
    }

    /// Whether the UAV is on target `tg` at time `t`: at its last state line, or (not strict)
    /// within a flight of the time since.
    fn at_target(&self, tg: usize, t: f64) -> bool {
        self.uav
            .is_some_and(|u| (u.p - self.spec.targets[tg]).norm() <= TOL + self.reach(u, t))
    }

    /// Metres the UAV may have flown since its state line `u` by `t` (0 when strict: events
    /// come at a tick's state).
    fn reach(&self, u: UavState, t: f64) -> f64 {
        if self.strict {
            0.0
        } else {
            (t - u.t).max(0.0) * self.spec.uav_speed
        }
    }

    fn event(&mut self, line: &LogLine, costs: &[f64], r: &mut Report) {
        let t = line.t;
        match &line.event {
            Event::MissionStart { .. } => {
                r.flag(Rule::Structure, format!("t={t}: a second mission_start"))
            }
            &Event::Uav { x, y, fuel, mode } => {
                let now = UavState {
                    t,
                    p: Point2::new(x, y),
                    fuel,
                    mode,
                };
                self.uav_state(now, r)
            }
            &Event::Ugv {
                x,
                y,
                heading,
                speed,
            } => {
                self.ugv_speed = speed;
                self.ugv_state(t, Pose::new(Point2::new(x, y), heading), r)
            }
            Event::Plan { segments } => {
                if let Some(first) = segments.first() {
                    self.segment = first.segment;
                    self.seg_targets = first.targets.clone();
                    self.site = Some(Point2::new(first.end[0], first.end[1]));
                }
            }
            Event::SiteUpdate { segment, x, y, .. } => {
                self.segment = *segment;
                self.site = Some(Point2::new(*x, *y));
            }
            Event::TargetDeferred {
                target,
                from_segment,
                ..
            } => {
                if *from_segment == self.segment {
                    self.seg_targets.retain(|x| x != target);
                }
            }
            Event::ProcessingStart { .. }
            | Event::ProcessingAbandoned { .. }
            | Event::ProcessingSkipped { .. }
            | Event::ProcessingDone { .. }
            | Event::TargetUnserviceable { .. } => self.processing_event(t, &line.event, costs, r),
            Event::RefuelStart { x, y } => self.refuel_start(t, Point2::new(*x, *y), r),
            Event::RefuelDone => self.refuel_done(t, r),
            // Its kind and link are typed: an unknown one does not parse.
            Event::Fault { .. } => {}
            // The robot's breach is judged from the ugv lines it produced, like any motion.
            Event::UgvFault { .. } => {}
            Event::Failsafe { .. } => self.failsafe = true,
            Event::MissionEnd { .. } => self.ended = true,
        }
    }

    /// A UAV state line: speed, fuel burn, depletion, take-off only when refuelled.
    fn uav_state(&mut self, now: UavState, r: &mut Report) {
        let t = now.t;
        if let Some(prev) = self.uav {
            self.uav_tick(prev, now, r);
            self.touchdown_state(prev, now, r);
        }
        if now.fuel < -TOL || (now.mode != UavMode::Landed && now.fuel <= 0.0) {
            r.flag(
                Rule::FuelDepletion,
                format!("t={t}: fuel {} while {:?}", now.fuel, now.mode),
            );
        }
        if self.landed_at.is_some() && now.mode != UavMode::Landed {
            // Take-off: only with a full tank.
            if !self.refuelled {
                r.flag(Rule::Refuel, format!("t={t}: took off before refuel_done"));
            }
            self.landed_at = None;
        }
        self.prev_uav = self.uav;
        self.uav = Some(now);
    }

    /// A landing is on the UGV (its `refuel_start` at the same time, or since the line before),
    /// home at the end, or the failsafe's; one that took off again without a refuel is none.
    fn touchdown_state(&mut self, prev: UavState, now: UavState, r: &mut Report) {
        if now.mode != UavMode::Landed
            && let Some(at) = self.touchdown.take()
        {
            r.flag(
                Rule::Refuel,
                format!("t={at}: the UAV landed without a refuel_start (away from the UGV)"),
            );
        }
        // A refuel_start since the line before (a flying one: `landed_at` was cleared there).
        let on_ugv = self.landed_at.is_some();
        if prev.mode != UavMode::Landed && now.mode == UavMode::Landed && !on_ugv {
            self.touchdown = Some(now.t);
        }
    }

    /// The rules between two consecutive UAV state lines.
    fn uav_tick(&mut self, prev: UavState, now: UavState, r: &mut Report) {
        let s = &self.spec;
        let t = now.t;
        let gap = t - prev.t;
        let ticks_ok = if self.strict {
            (gap - s.dt).abs() <= TOL
        } else {
            gap > 0.0 && gap <= s.dt + TOL
        };
        if !ticks_ok {
            let want = if self.strict { "dt is" } else { "at most dt," };
            r.flag(
                Rule::Ticks,
                format!(
                    "t={t}: uav state {gap} s after the previous one, {want} {}",
                    s.dt
                ),
            );
        }
        self.uav_motion(prev, now, r);
        self.uav_fuel(prev, now, r);
        if prev.mode == UavMode::Processing
            && let Some(tg) = self.processing
        {
            self.attempt_ticks[tg] += 1;
            self.total_ticks[tg] += 1;
        }
        self.changed = false;
    }

    /// At most `speed` between two state lines; not at all while landed or processing (strict:
    /// the earlier line's mode holds for the whole tick; otherwise only when both lines show it
    /// and nothing happened between).
    fn uav_motion(&self, prev: UavState, now: UavState, r: &mut Report) {
        let s = &self.spec;
        let t = now.t;
        let still = |m: UavMode| {
            if self.strict {
                prev.mode == m
            } else {
                prev.mode == m && now.mode == m && !self.changed
            }
        };
        let moved = (now.p - prev.p).norm();
        let limit = if still(UavMode::Landed) {
            0.0
        } else {
            s.uav_speed * (now.t - prev.t)
        };
        if moved > limit + TOL {
            r.flag(
                Rule::UavSpeed,
                format!("t={t}: moved {moved:.6} m in a tick, limit {limit:.6} m"),
            );
        }
        if still(UavMode::Processing) && moved > TOL {
            r.flag(Rule::UavSpeed, format!("t={t}: moved while processing"));
        }
    }

    /// The burn between two state lines: strict, exactly the rate for a tick flown and nothing
    /// landed; otherwise at least the rate for the time surely airborne (both lines airborne,
    /// no refuel between) and at most it for the time possibly airborne, counted from a
    /// `refuel_done` between (the tank full then).
    fn uav_fuel(&self, prev: UavState, now: UavState, r: &mut Report) {
        let s = &self.spec;
        let t = now.t;
        let tol = TOL * s.capacity.max(1.0);
        if self.strict {
            let expected = if prev.mode == UavMode::Landed {
                if self.refuelled && (now.fuel - s.capacity).abs() <= TOL {
                    s.capacity
                } else {
                    prev.fuel
                }
            } else {
                prev.fuel - s.burn() * s.dt
            };
            if (now.fuel - expected).abs() > tol {
                r.flag(
                    Rule::FuelBurn,
                    format!(
                        "t={t}: fuel {} after {}, expected {expected}",
                        now.fuel, prev.fuel
                    ),
                );
            }
            return;
        }
        let refuelled = self
            .refuel_done_at
            .filter(|&rd| rd > prev.t + TOL && rd <= t + TOL);
        let (base, from) = refuelled.map_or((prev.fuel, prev.t), |rd| (s.capacity, rd));
        let window = (t - from).max(0.0);
        let airborne = |m: UavMode| m != UavMode::Landed;
        let surely = airborne(prev.mode) && airborne(now.mode) && refuelled.is_none();
        let possibly =
            !(prev.mode == UavMode::Landed && now.mode == UavMode::Landed) || refuelled.is_some();
        let low = if surely { s.burn() * window } else { 0.0 };
        let high = if possibly { s.burn() * window } else { 0.0 };
        let burnt = base - now.fuel;
        if burnt < low - tol || burnt > high + tol {
            r.flag(
                Rule::FuelBurn,
                format!(
                    "t={t}: burnt {burnt} since {from} s, between {low} and {high} expected (fuel {} from {base})",
                    now.fuel
                ),
            );
        }
    }

    /// A UGV state line: within its limits unless the UAV sits on it (then still).
    fn ugv_state(&mut self, t: f64, now: Pose, r: &mut Report) {
        let s = &self.spec;
        if let (Some(prev), Some(u)) = (self.ugv, self.prev_uav) {
            let motion = |a: Pose, b: Pose| {
                (
                    (b.position - a.position).norm(),
                    normalize_angle(b.heading - a.heading).abs(),
                )
            };
            let (moved, turned) = motion(prev, now);
            let before = self.prev_ugv.map_or((0.0, 0.0), |p| motion(p, prev));
            // The engine holds the UGV still under a landed UAV; any implementation keeps it
            // within its limits (with its declared noise, and coasting to a stop).
            let still = self.strict && u.mode == UavMode::Landed;
            let (dl, tl) = s.ugv.tick_allowance(s.dt, still, before);
            if moved > dl + TOL || turned > tl + TOL {
                r.flag(Rule::UgvSpeed, format!(
                    "t={t}: UGV moved {moved:.6} m and turned {turned:.6} rad in a tick (limits {dl:.6} m, {tl:.6} rad)"
                ));
            }
        }
        self.prev_ugv = self.ugv;
        self.ugv = Some(now);
    }

    /// processing_start, _abandoned, _skipped, _done and target_unserviceable.
    fn processing_event(&mut self, t: f64, e: &Event, costs: &[f64], r: &mut Report) {
        let (Event::ProcessingStart { target }
        | Event::ProcessingAbandoned { target }
        | Event::ProcessingSkipped { target }
        | Event::ProcessingDone { target, .. }
        | Event::TargetUnserviceable { target, .. }) = *e
        else {
            return;
        };
        if target >= costs.len() {
            r.flag(Rule::Structure, format!("t={t}: unknown target {target}"));
            return;
        }
        self.changed = true;
        match *e {
            Event::ProcessingStart { .. } => self.processing_start(t, target, r),
            Event::ProcessingAbandoned { .. } => {
                if self.processing != Some(target) {
                    r.flag(
                        Rule::Processing,
                        format!("t={t}: abandoned {target}, which was not being processed"),
                    );
                }
                if !self.spec.resume {
                    self.total_ticks[target] = 0;
                    self.earlier_time[target] = 0.0;
                } else if let Some(s0) = self.started_at {
                    self.earlier_time[target] += t - s0;
                }
                self.processing = None;
                self.started_at = None;
            }
            // An attempt that never began: the target must not be in processing.
            Event::ProcessingSkipped { .. } => {
                if self.processing == Some(target) {
                    r.flag(
                        Rule::Processing,
                        format!("t={t}: skipped {target}, which was being processed"),
                    );
                }
            }
            Event::ProcessingDone { cost, .. } => self.processing_done(t, target, cost, costs, r),
            _ => self.unserviceable(t, target, costs, r),
        }
    }

    fn processing_start(&mut self, t: f64, target: usize, r: &mut Report) {
        if !self.at_target(target, t) {
            r.flag(
                Rule::Processing,
                format!("t={t}: processing_start of {target} away from it"),
            );
        }
        // Strict: the tick's state line shows the processing it starts; otherwise it may start
        // between lines.
        if self.strict && self.uav.is_none_or(|u| u.mode != UavMode::Processing) {
            r.flag(
                Rule::Processing,
                format!("t={t}: processing_start of {target} while not processing"),
            );
        }
        self.processing = Some(target);
        self.attempt_ticks[target] = 0;
        self.started_at = Some(t);
    }

    fn processing_done(&mut self, t: f64, tg: usize, cost: f64, costs: &[f64], r: &mut Report) {
        self.dwell(t, tg, costs[tg], r);
        if (cost - costs[tg]).abs() > TOL {
            r.flag(
                Rule::Processing,
                format!(
                    "t={t}: target {tg} reports cost {cost}, mission_end says {}",
                    costs[tg]
                ),
            );
        }
        if !self.at_target(tg, t) {
            r.flag(
                Rule::Processing,
                format!("t={t}: target {tg} done away from it"),
            );
        }
        if self.processing != Some(tg) {
            r.flag(
                Rule::Processing,
                format!("t={t}: target {tg} done but not being processed"),
            );
        }
        if self.done[tg] {
            r.flag(Rule::Processing, format!("t={t}: target {tg} done twice"));
        }
        self.done[tg] = true;
        self.processing = None;
        self.started_at = None;
        self.seg_targets.retain(|&x| x != tg);
    }

    /// How long `tg` was processed before `processing_done` at `t`: strict, in whole ticks,
    /// `max(1, ceil(cost / (burn·dt)))`; otherwise in time, from `cost / burn` to a tick more
    /// (over every attempt under `resume`).
    fn dwell(&self, t: f64, tg: usize, cost: f64, r: &mut Report) {
        let s = &self.spec;
        if self.strict {
            // The tick that finished it is counted here (its uav line comes next).
            let ticks = if s.resume {
                self.total_ticks[tg] + 1
            } else {
                self.attempt_ticks[tg] + 1
            };
            let need = (((cost / (s.burn() * s.dt)) - 1e-9).ceil() as u64).max(1);
            if ticks != need {
                r.flag(Rule::Processing, format!(
                    "t={t}: target {tg} done after {ticks} tick(s) of processing, its cost {cost} needs {need}"
                ));
            }
            return;
        }
        let Some(s0) = self.started_at else {
            return;
        };
        let took = t - s0 + if s.resume { self.earlier_time[tg] } else { 0.0 };
        let need = cost / s.burn();
        if took < need - TOL || took > need + s.dt + TOL {
            r.flag(Rule::Processing, format!(
                "t={t}: target {tg} done after {took:.6} s of processing, its cost {cost} needs {need:.6} s (up to a tick more)"
            ));
        }
    }

    fn unserviceable(&mut self, t: f64, tg: usize, costs: &[f64], r: &mut Report) {
        let s = &self.spec;
        // What one tank gives a target on the tick grid: the usable fuel less under one
        // tick of burn (the tick that would reach the reserve is never flown).
        let tank = s.capacity - s.reserve - s.burn() * s.dt;
        if s.resume || costs[tg] <= tank - TOL {
            r.flag(Rule::Unserviceable, format!(
                "t={t}: target {tg} given up although its cost {} fits what a tank gives ({tank:.4}){}",
                costs[tg],
                if s.resume { " and on_abandon is resume" } else { "" }
            ));
        }
        self.unserviceable[tg] = true;
    }

    fn refuel_start(&mut self, t: f64, at: Point2<f64>, r: &mut Report) {
        let s = &self.spec;
        let (Some(u), Some(g)) = (self.uav, self.ugv) else {
            return;
        };
        // Strict: the landing tick's state line shows it; otherwise it may land between lines,
        // each vehicle having moved since its own.
        if self.strict && u.mode != UavMode::Landed {
            r.flag(
                Rule::Refuel,
                format!("t={t}: refuel_start while the UAV is not landed"),
            );
        }
        let slack = if self.strict {
            0.0
        } else {
            self.reach(u, t) + (t - u.t).max(0.0) * s.ugv.speed
        };
        let gap = (u.p - g.position).norm();
        if gap > s.radius + TOL + slack {
            r.flag(
                Rule::Refuel,
                format!("t={t}: landed {gap:.4} m from the UGV, radius {}", s.radius),
            );
        }
        if (at - u.p).norm() > TOL + self.reach(u, t) {
            r.flag(
                Rule::Refuel,
                format!(
                    "t={t}: refuel_start names ({}, {}), the UAV is at ({}, {})",
                    at.x, at.y, u.p.x, u.p.y
                ),
            );
        }
        self.landed_at = Some(t);
        self.refuelled = false;
        self.touchdown = None;
    }

    fn refuel_done(&mut self, t: f64, r: &mut Report) {
        let s = &self.spec;
        match self.landed_at {
            Some(l) if t + TOL >= l + s.refuel_time && t <= l + s.refuel_time + s.dt + TOL => {}
            Some(l) => r.flag(
                Rule::Refuel,
                format!(
                    "t={t}: refuel took {} s, refuel_time is {}",
                    t - l,
                    s.refuel_time
                ),
            ),
            None => r.flag(Rule::Refuel, format!("t={t}: refuel_done while not landed")),
        }
        self.refuelled = true;
        self.refuel_done_at = Some(t);
    }

    /// The paper's invariant for the tick at `t`: the current site is reachable by the UAV
    /// along its segment and by the UGV within the UAV's endurance.
    fn invariant(&mut self, t: f64, r: &mut Report) {
        let (Some(u), Some(g), Some(site)) = (self.uav, self.ugv, self.site) else {
            return;
        };
        if u.mode == UavMode::Landed {
            return;
        }
        let s = &self.spec;
        let mut path = 0.0;
        let mut at = u.p;
        for &tg in &self.seg_targets {
            path += (s.targets[tg] - at).norm();
            at = s.targets[tg];
        }
        path += (site - at).norm();
        let reach = (u.fuel - s.reserve) / s.fuel_per_metre;
        if path > reach + TOL {
            r.flag(Rule::InvariantUav, format!("t={t}: the site is {path:.4} m away along the segment, the fuel reaches {reach:.4} m"));
        }
        let endurance = (u.fuel - s.reserve) / s.burn();
        // Its speed (a declared acceleration counts it): an external robot's own, as logged;
        // else over the last tick, along its axis.
        let speed = self.ugv_speed.unwrap_or_else(|| {
            self.prev_ugv
                .map_or(0.0, |p| (g.position - p.position).dot(&p.forward()) / s.dt)
        });
        let ugv_time = ugv_time_moving(&s.ugv, g, (speed, s.dt), site);
        if ugv_time > endurance + TOL && (g.position - site).norm() > s.radius {
            r.flag(Rule::InvariantUgv, format!("t={t}: the UGV needs {ugv_time:.4} s to the site, the UAV's endurance is {endurance:.4} s"));
        }
    }

    /// The end: coverage, both vehicles home and landed, and a status that says so. A mission
    /// that ends `failed` owes neither coverage nor the way home (its `reason` says why it
    /// stopped); it must not have been a finished mission, and its safety rules still hold.
    fn finish(&self, costs: &[f64], r: &mut Report) {
        let s = &self.spec;
        r.processed = self.done.iter().filter(|&&d| d).count();
        r.unserviceable = self.unserviceable.iter().filter(|&&d| d).count();
        let mut unfinished: Vec<(Rule, String)> = Vec::new();
        for t in 0..costs.len() {
            if !self.done[t] && !self.unserviceable[t] {
                unfinished.push((
                    Rule::Coverage,
                    format!("target {t} was neither processed nor declared unserviceable"),
                ));
            }
        }
        if let (Some(u), Some(g)) = (self.uav, self.ugv) {
            if (u.p - s.depot).norm() > s.radius + TOL
                || (g.position - s.depot).norm() > s.radius + TOL
            {
                unfinished.push((Rule::Home, format!(
                    "the mission ends with the UAV at ({:.2}, {:.2}) and the UGV at ({:.2}, {:.2}), not at the depot",
                    u.p.x, u.p.y, g.position.x, g.position.y
                )));
            }
            if u.mode != UavMode::Landed {
                unfinished.push((Rule::Home, "the UAV is not landed at the end".into()));
            }
        }
        // The last landing: home (the mission ends there), or the failsafe's (it ends failed).
        if let Some(at) = self.touchdown {
            let home = r.status != Some(MissionStatus::Failed);
            if !(home || self.failsafe) {
                r.flag(Rule::Refuel, format!(
                    "t={at}: the UAV landed without a refuel_start (away from the UGV), and no failsafe ended the mission"
                ));
            }
        }
        let expected = if !unfinished.is_empty() {
            MissionStatus::Failed
        } else if r.unserviceable > 0 {
            MissionStatus::Partial
        } else {
            MissionStatus::Completed
        };
        if r.status != Some(MissionStatus::Failed) {
            for (rule, why) in unfinished {
                r.flag(rule, why);
            }
        }
        if r.status != Some(expected) {
            r.flag(
                Rule::Status,
                format!(
                    "mission_end says {:?}; the log shows a {} mission",
                    r.status.map_or("nothing", |s| s.as_str()),
                    expected.as_str()
                ),
            );
        }
    }
}
