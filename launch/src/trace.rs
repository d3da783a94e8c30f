//! A mission as drawn from its event log alone: the tracks of both vehicles, the refuel sites
//! as planned and as moved, the rendezvous, and what happened to every target. `tether render`
//! (and the replay page) read this, never the planner, so any log in the docs/events.md format
//! can be drawn.

use crate::exit::{CliError, read_input};
use planner_core::online::SiteReason;
use protocol::{Event, LogLine, MissionStatus, UavMode};
use std::path::Path;

/// Reads an event log file into a [`Trace`]; the error names the file and what is wrong.
pub fn load(log: &Path) -> Result<Trace, CliError> {
    let text = read_input(log, "event log")?;
    let lines = parse_log(&text).map_err(|e| CliError::Input(format!("{}: {e}", log.display())))?;
    Trace::from_log(&lines).map_err(|e| CliError::Input(format!("{}: {e}", log.display())))
}

/// Parses JSON Lines, naming the line of the first bad one.
pub fn parse_log(text: &str) -> Result<Vec<LogLine>, String> {
    Ok(parse_lines(text)?.into_iter().map(|(l, _)| l).collect())
}

/// As [`parse_log`], each line with its text.
pub fn parse_lines(text: &str) -> Result<Vec<(LogLine, &str)>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l)
                .map(|line| (line, l))
                .map_err(|e| format!("line {}: not a log line: {e}", i + 1))
        })
        .collect()
}

/// One UAV sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavSample {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    /// fuel units
    pub fuel: f64,
    pub mode: UavMode,
}

/// One UGV sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UgvSample {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    /// rad
    pub heading: f64,
}

/// A refuel site's move off the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteShift {
    /// s, when the move began.
    pub t: f64,
    pub from: [f64; 2],
    pub to: [f64; 2],
    /// `Backtrack`, `Case5` or `Fallback`.
    pub reason: SiteReason,
}

/// What became of a target, for marking it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TargetFate {
    pub processed: bool,
    /// s, when processing finished.
    pub done_at: Option<f64>,
    pub deferred: u32,
    pub abandoned: u32,
    pub unserviceable: bool,
}

/// A moment the string model acted on: the start of a backtracking episode or an abandonment,
/// with the UAV's and UGV's state then.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyMoment {
    pub t: f64,
    pub uav: UavSample,
    pub ugv: UgvSample,
    /// true: Case 4 (abandon); false: a backtrack.
    pub abandon: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub scenario: String,
    pub policy: String,
    pub dt: f64,
    pub depot: [f64; 2],
    pub targets: Vec<[f64; 2]>,
    /// m/s
    pub uav_speed: f64,
    pub ugv_speed: f64,
    pub fuel_capacity: f64,
    pub fuel_per_metre: f64,
    pub reserve: f64,
    pub rendezvous_radius: f64,
    pub uav: Vec<UavSample>,
    pub ugv: Vec<UgvSample>,
    /// The sites of the first `plan` event (Phase 1 as flown).
    pub planned: Vec<[f64; 2]>,
    /// Where sites moved: a backtracking episode from the site in force to where it ended, a
    /// Case 5 move from the site the previous plan had for that segment, a fallback from the
    /// unacknowledged site.
    pub moves: Vec<SiteShift>,
    /// (t, x, y) of every landing on the UGV.
    pub refuels: Vec<(f64, f64, f64)>,
    pub fates: Vec<TargetFate>,
    pub moments: Vec<KeyMoment>,
    /// The log's events other than the samples, in order (for lists of what happened).
    pub events: Vec<LogLine>,
    pub status: Option<MissionStatus>,
    pub reason: Option<String>,
    /// s, the last line's time.
    pub end: f64,
}

/// What reading a log needs besides the trace itself: the latest plan's site per segment, the
/// site in force, and the last backtracking update (episodes are runs of consecutive ticks).
#[derive(Default)]
struct Reading {
    plan_ends: Vec<(u32, [f64; 2])>,
    current: Option<[f64; 2]>,
    last_backtrack: Option<f64>,
}

impl Trace {
    /// Reads a parsed log; the error says what is missing or out of place.
    pub fn from_log(lines: &[LogLine]) -> Result<Trace, String> {
        let Some(first) = lines.first() else {
            return Err("the log is empty".into());
        };
        let mut tr = Trace::start(&first.event)?;
        let mut reading = Reading::default();
        for line in &lines[1..] {
            let t = line.t;
            tr.end = tr.end.max(t);
            match &line.event {
                Event::Uav { x, y, fuel, mode } => tr.uav.push(UavSample {
                    t,
                    x: *x,
                    y: *y,
                    fuel: *fuel,
                    mode: *mode,
                }),
                Event::Ugv { x, y, heading, .. } => tr.ugv.push(UgvSample {
                    t,
                    x: *x,
                    y: *y,
                    heading: *heading,
                }),
                other => {
                    tr.event(t, other, &mut reading)?;
                    tr.events.push(line.clone());
                }
            }
        }
        if tr.uav.is_empty() || tr.ugv.is_empty() {
            return Err("the log has no uav or ugv lines".into());
        }
        Ok(tr)
    }

    /// An empty trace of the mission `mission_start` describes.
    fn start(first: &Event) -> Result<Trace, String> {
        let Event::MissionStart {
            scenario,
            dt,
            depot,
            targets,
            uav,
            ugv,
            rendezvous_radius,
            policy,
            ..
        } = first
        else {
            return Err("the first line is not mission_start".into());
        };
        Ok(Trace {
            scenario: scenario.clone(),
            policy: policy.to_string(),
            dt: *dt,
            depot: *depot,
            targets: targets.clone(),
            uav_speed: uav.speed,
            ugv_speed: ugv.speed,
            fuel_capacity: uav.fuel_capacity,
            fuel_per_metre: uav.fuel_per_metre,
            reserve: uav.reserve,
            rendezvous_radius: *rendezvous_radius,
            uav: Vec::new(),
            ugv: Vec::new(),
            planned: Vec::new(),
            moves: Vec::new(),
            refuels: Vec::new(),
            fates: vec![TargetFate::default(); targets.len()],
            moments: Vec::new(),
            events: Vec::new(),
            status: None,
            reason: None,
            end: 0.0,
        })
    }

    /// An event other than a sample, at `t`.
    fn event(&mut self, t: f64, e: &Event, reading: &mut Reading) -> Result<(), String> {
        let n = self.targets.len();
        let target = |i: usize, what: &str| {
            if i < n {
                Ok(i)
            } else {
                Err(format!("{what} names target {i}, the mission has {n}"))
            }
        };
        match e {
            Event::Plan { segments } => {
                if self.planned.is_empty() {
                    self.planned = segments.iter().map(|s| s.end).collect();
                }
                reading.plan_ends = segments.iter().map(|s| (s.segment, s.end)).collect();
            }
            Event::SiteUpdate {
                segment,
                x,
                y,
                reason,
            } => self.site_update(t, *segment, [*x, *y], *reason, reading),
            Event::RefuelStart { x, y } => self.refuels.push((t, *x, *y)),
            Event::ProcessingDone { target: i, .. } => {
                let f = &mut self.fates[target(*i, "processing_done")?];
                f.processed = true;
                f.done_at = Some(t);
            }
            Event::ProcessingAbandoned { target: i } => {
                self.fates[target(*i, "processing_abandoned")?].abandoned += 1;
                self.moment(t, true);
            }
            Event::TargetDeferred { target: i, .. } => {
                self.fates[target(*i, "target_deferred")?].deferred += 1;
            }
            Event::TargetUnserviceable { target: i, .. } => {
                self.fates[target(*i, "target_unserviceable")?].unserviceable = true;
            }
            Event::ProcessingStart { target: i } => {
                target(*i, "processing_start")?;
            }
            Event::MissionEnd { status, reason, .. } => {
                self.status = Some(*status);
                self.reason = Some(reason.clone());
            }
            _ => {}
        }
        Ok(())
    }

    /// A site update: a move off the plan, and a backtracking episode begun or extended.
    fn site_update(
        &mut self,
        t: f64,
        segment: u32,
        to: [f64; 2],
        reason: SiteReason,
        reading: &mut Reading,
    ) {
        let from = match reason {
            SiteReason::Case5 => reading
                .plan_ends
                .iter()
                .find(|(k, _)| *k == segment)
                .map(|(_, e)| *e),
            SiteReason::Backtrack | SiteReason::Fallback => reading.current,
            _ => None,
        };
        if reason == SiteReason::Backtrack {
            let extends = reading
                .last_backtrack
                .is_some_and(|b| t - b <= 1.5 * self.dt);
            match self.moves.last_mut() {
                Some(m) if extends && m.reason == SiteReason::Backtrack => m.to = to,
                _ => {
                    self.moment(t, false);
                    if let Some(from) = from {
                        self.moves.push(SiteShift {
                            t,
                            from,
                            to,
                            reason,
                        });
                    }
                }
            }
            reading.last_backtrack = Some(t);
        } else if let Some(from) = from {
            self.moves.push(SiteShift {
                t,
                from,
                to,
                reason,
            });
        }
        reading.current = Some(to);
    }

    /// Records a key moment at `t` with the latest samples.
    fn moment(&mut self, t: f64, abandon: bool) {
        if let (Some(&uav), Some(&ugv)) = (self.uav.last(), self.ugv.last()) {
            self.moments.push(KeyMoment {
                t,
                uav,
                ugv,
                abandon,
            });
        }
    }

    /// m: how far the UGV can drive in the time the UAV's fuel keeps it airborne — the radius
    /// of the disk the next refuel site must stay in.
    pub fn ugv_reach(&self, uav_fuel: f64) -> f64 {
        let burn = self.uav_speed * self.fuel_per_metre;
        ((uav_fuel - self.reserve).max(0.0) / burn) * self.ugv_speed
    }

    /// [min x, min y, max x, max y] of everything drawn.
    pub fn extent(&self) -> [f64; 4] {
        let mut b = [self.depot[0], self.depot[1], self.depot[0], self.depot[1]];
        let mut add = |x: f64, y: f64| {
            if x.is_finite() && y.is_finite() {
                b[0] = b[0].min(x);
                b[1] = b[1].min(y);
                b[2] = b[2].max(x);
                b[3] = b[3].max(y);
            }
        };
        for t in &self.targets {
            add(t[0], t[1]);
        }
        for s in &self.uav {
            add(s.x, s.y);
        }
        for s in &self.ugv {
            add(s.x, s.y);
        }
        b
    }
}
