//! The world's side of every tick, once for every engine: which commands a tick waits for, what
//! a missing, late or lost one means in each mode, the links' fault mirror and the lockstep
//! barrier's counts. The in-process engine and the world process shell both feed a
//! [`WorldDriver`] and forward what it hands out; neither knows the tick order.
//!
//! Per tick: [`WorldDriver::tick_due`] hands out both observations (each with the count of radio
//! messages the other agent had sent, for the agents' barrier); commands arrive; once
//! [`WorldDriver::ready`] (or, in real time, once the next tick is due), [`WorldDriver::step`]
//! closes the tick. Lockstep waits for the command of every agent whose observation the fault
//! model delivered, taking only commands of this tick. Real time waits for nothing: a command
//! may arrive until the next tick is due, a late one counts from the tick it arrived in, and a
//! vehicle without a new command keeps its last; a lost UGV agent's vehicle holds still until a
//! new one joins.

use crate::clock::Clock;
use crate::robot::{ExternalUgv, Frame, Judged, OdometryCounts};
use crate::scenario::Scenario;
use crate::sink::EventSink;
use crate::stats::Summary;
use crate::world::World;
use planner_core::online::UavAction;
use protocol::links::WorldLinks;
use protocol::wire::{FromUav, FromUgv, Mode, SpecMsg, ToUav, ToUgv, spec_hash};
use protocol::{MissionSpec, Role, UavCommand, UgvCommand};
use std::collections::VecDeque;

/// What the world hands out for its shell to send or say.
#[derive(Debug, Clone, PartialEq)]
pub enum WorldOut {
    /// The mission spec, to (re)publish: at the start, and when a new UGV agent joins.
    Spec(Box<SpecMsg>),
    ToUav(ToUav),
    ToUgv(ToUgv),
    /// A line for the operator (stderr in a process).
    Say(String),
}

const STILL: UgvCommand = UgvCommand {
    tick: 0,
    rotate: 0.0,
    drive: 0.0,
};

/// The world and its side of every link.
pub struct WorldDriver {
    world: World,
    links: WorldLinks,
    spec: SpecMsg,
    mode: Mode,
    /// Radio messages each agent reports having sent (the barrier's counts).
    uav_sent: u64,
    ugv_sent: u64,
    /// The commands in effect; the UAV's carries this tick's planner events.
    uav_cmd: UavCommand,
    ugv_cmd: UgvCommand,
    /// Whether this tick has what it waits for from each agent.
    got_uav: bool,
    got_ugv: bool,
    /// Real time only: the UGV agent may die and be restarted; its vehicle holds still meanwhile.
    ugv_alive: bool,
    /// Real time only: when the UGV agent was lost (tick), and how many ticks a new one has to
    /// join before the mission ends.
    ugv_lost_at: u64,
    rejoin_ticks: Option<u64>,
    /// Real time only: when an agent counts as silent (see [`WorldDriver::set_silence_floor`]),
    /// and the ticks each agent has let pass without the command it owed, while the UAV flies.
    silence: Option<Silence>,
    missed: [u64; 2],
    /// Real time only: ticks of this tank the UAV has flown while a command owed for them had
    /// not arrived (either agent's), against [`Silence::grace`].
    stale: u64,
    /// Whether this tick's observation reached each agent (so a command is owed).
    owed: [bool; 2],
    out: VecDeque<WorldOut>,
    done: bool,
    /// The tick whose commands in effect are fixed.
    settled: Option<u64>,
    /// `--ugv external`: the robot that is the UGV.
    robot: Option<ExternalUgv>,
    /// Whether the spec was handed out ahead of the start.
    announced: bool,
}

/// Ticks without a command after which an agent counts as silent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Silence {
    /// The radio's declared bound plus two ticks ([`late_ticks`]): a command this late is not a
    /// network's doing. It is also what the agents' raised reserve pays for, so the ticks per
    /// tank the UAV may fly on late commands before every tick is held.
    grace: u64,
    /// The shell's wall-clock floor, in ticks.
    floor: u64,
}

impl Silence {
    /// Ticks owed that make an agent silent: the longer of the two.
    fn limit(self) -> u64 {
        self.grace.max(self.floor)
    }
}

/// Real time: ticks a command may be late without the agent counting as at fault: the radio's
/// declared bound, rounded up to ticks, plus two (the tick it answers and one of scheduling).
fn late_ticks(max_delay: f64, dt: f64) -> u64 {
    planner_core::ticks_covering(max_delay, dt) + 2
}

/// What the agents plan with. In real time the world applies a command when it arrives and
/// keeps the vehicle's last one until then, so a late take-off, abandon or landing costs the
/// UAV the fuel of the ticks it was late; the agents are told a reserve raised by that much
/// ([`late_ticks`] of airborne burn), so the string model's zero-slack decisions survive it.
/// The log keeps the scenario's own reserve: the world judges fuel, not plans.
fn agents_spec(world: &World, mode: Mode, dt: f64) -> MissionSpec {
    let mut spec = world.spec();
    if mode == Mode::Realtime {
        let ticks = late_ticks(spec.comms.max_delay, dt) as f64;
        spec.uav.reserve += ticks * dt * spec.uav.burn_rate();
    }
    spec
}

impl WorldDriver {
    /// The world of `scenario`, run in `mode`.
    pub fn new(scenario: &Scenario, mode: Mode) -> Self {
        let world = World::new(scenario);
        let spec = agents_spec(&world, mode, scenario.sim.dt);
        let spec = SpecMsg {
            spec_hash: spec_hash(&spec),
            spec,
            dt: scenario.sim.dt,
            seed: scenario.seed,
            version: protocol::VERSION.to_string(),
            mode,
            faults: world.faults().clone(),
            agents: Default::default(),
        };
        Self {
            links: WorldLinks::new(world.faults(), scenario.sim.dt),
            world,
            spec,
            mode,
            uav_sent: 0,
            ugv_sent: 0,
            uav_cmd: UavCommand {
                tick: 0,
                action: UavAction::Land,
                events: Vec::with_capacity(16),
            },
            ugv_cmd: STILL,
            got_uav: true,
            got_ugv: true,
            ugv_alive: true,
            ugv_lost_at: 0,
            rejoin_ticks: None,
            silence: None,
            missed: [0; 2],
            stale: 0,
            owed: [false; 2],
            out: VecDeque::new(),
            done: false,
            settled: None,
            robot: None,
            announced: false,
        }
    }

    /// What every agent is told of the mission.
    pub fn spec(&self) -> &SpecMsg {
        &self.spec
    }

    pub fn clock(&self) -> Clock {
        self.world.clock()
    }

    /// Hands out the spec ahead of the start, when the start waits on something else (an
    /// external clock, a robot's first pose): the agents get the mission and wait for their
    /// first observation instead of timing out on the spec.
    pub fn announce(&mut self) {
        if !std::mem::replace(&mut self.announced, true) {
            self.out
                .push_back(WorldOut::Spec(Box::new(self.spec.clone())));
        }
    }

    /// Logs `mission_start` and hands out the spec (unless announced). Call once, before the
    /// first tick.
    pub fn start(&mut self, sink: &mut dyn EventSink) {
        self.announce();
        self.world.start(protocol::VERSION, sink);
        // An external UGV's first odometry is its pose at t_0 (the shell awaited it).
        self.judge_robot(sink);
    }

    /// Logs `mission_start`, then ends the mission failed for `reason`: it could not start
    /// (no clock to run on), and the log says so like any other end.
    pub fn start_failed(&mut self, reason: &str, sink: &mut dyn EventSink) {
        self.announce();
        self.world.start(protocol::VERSION, sink);
        self.end(reason.to_string(), sink);
    }

    /// Real time: a lost UGV agent whose successor has not joined within `seconds` of sim time
    /// ends the mission (with no limit set, the UGV waits until the mission's time limit).
    pub fn set_rejoin_timeout(&mut self, seconds: f64) {
        self.rejoin_ticks = Some(planner_core::ticks_covering(seconds, self.world.clock().dt));
    }

    /// Real time: an agent that owes commands for the radio's bound plus two ticks, and for at
    /// least `floor` s of sim time, while the UAV flies, is silent (a frozen or stuck process:
    /// a lost one is a loss): the UAV is landed where it is and the mission ends failed, naming
    /// it. The UAV is landed at once, however short the silence, when the tick about to be
    /// flown on a command that has not arrived would leave its tank empty.
    pub fn set_silence_floor(&mut self, floor: f64) {
        let dt = self.world.clock().dt;
        let grace = late_ticks(self.spec.spec.comms.max_delay, dt);
        let floor = planner_core::ticks_covering(floor, dt);
        self.silence = Some(Silence { grace, floor });
    }

    /// The next tick is due: hands out both observations and notes which commands to wait for.
    pub fn tick_due(&mut self, sink: &mut dyn EventSink) {
        let n = self.world.clock().tick;
        if !self.ugv_alive
            && let Some(limit) = self.rejoin_ticks
            && n >= self.ugv_lost_at.saturating_add(limit)
        {
            let reason = format!(
                "lost the ugv-agent process at t = {:.2} s sim and no ugv-agent joined within the join timeout",
                self.world.clock().at(self.ugv_lost_at)
            );
            self.end(reason, sink);
            return;
        }
        self.out.push_back(WorldOut::ToUav(ToUav {
            obs: self.world.observe_uav(),
            peer_expected: self.ugv_sent,
        }));
        self.out.push_back(WorldOut::ToUgv(ToUgv {
            obs: self.world.observe_ugv(),
            peer_expected: self.uav_sent,
        }));
        let stepping = self.links.send_observations(n);
        self.owed = [stepping.uav, stepping.ugv && self.ugv_alive];
        self.uav_cmd.events.clear();
        self.got_uav = !stepping.uav;
        self.got_ugv = !stepping.ugv || !self.ugv_alive;
    }

    /// The UAV's command stamped with `tick` arrived.
    pub fn command_from_uav(&mut self, tick: u64, m: FromUav) {
        let n = self.world.clock().tick;
        match self.mode {
            Mode::Lockstep if tick == n => {
                self.uav_sent = m.sent;
                self.links.uav_command(n, m.command.action);
                self.uav_cmd.events = m.command.events;
                self.got_uav = true;
            }
            Mode::Lockstep => {}
            Mode::Realtime => {
                // A late command's events are still logged, once.
                let sent = tick.min(n);
                self.uav_sent = self.uav_sent.max(m.sent);
                self.links.uav_command(sent, m.command.action);
                self.uav_cmd.events.extend(m.command.events);
                self.links.radio_sent(sent, self.uav_sent, self.ugv_sent);
                self.got_uav |= tick == n;
                self.missed[0] = 0;
            }
        }
    }

    /// The UGV's command stamped with `tick` arrived.
    pub fn command_from_ugv(&mut self, tick: u64, m: FromUgv) {
        let n = self.world.clock().tick;
        match self.mode {
            Mode::Lockstep if tick == n => {
                self.ugv_sent = m.sent;
                self.links.ugv_command(n, m.command);
                self.got_ugv = true;
            }
            Mode::Lockstep => {}
            // A dead agent's last words are not its successor's.
            Mode::Realtime if !self.ugv_alive => {}
            Mode::Realtime => {
                let sent = tick.min(n);
                self.ugv_sent = self.ugv_sent.max(m.sent);
                self.links.ugv_command(sent, m.command);
                self.links.radio_sent(sent, self.uav_sent, self.ugv_sent);
                self.got_ugv |= tick == n;
                self.missed[1] = 0;
            }
        }
    }

    /// A process took up `role`. In real time a new UGV agent after a loss gets the mission;
    /// its pose comes with the next observation and its site from the UAV's re-sends.
    pub fn process_joined(&mut self, role: Role) {
        if self.mode == Mode::Realtime && role == Role::Ugv && !self.ugv_alive {
            self.out
                .push_back(WorldOut::Spec(Box::new(self.spec.clone())));
            self.say(format!(
                "world-sim: a ugv-agent joined at t = {:.2} s sim",
                self.world.clock().now()
            ));
            self.ugv_sent = 0;
            self.links.ugv_restarted();
            self.ugv_alive = true;
            self.missed[1] = 0;
        }
    }

    /// The process holding `role` is gone. In real time the UGV holds still until another
    /// agent joins; any other loss ends the mission as failed.
    pub fn process_lost(&mut self, role: Role, sink: &mut dyn EventSink) {
        let now = self.world.clock().now();
        if self.mode == Mode::Realtime && role == Role::Ugv {
            self.say(format!(
                "world-sim: lost the ugv-agent at t = {now:.2} s sim; the UGV holds still until one joins"
            ));
            self.ugv_alive = false;
            self.ugv_lost_at = self.world.clock().tick;
            self.got_ugv = true;
            return;
        }
        let reason = format!(
            "lost the {}-agent process at t = {now:.2} s sim",
            role.as_str()
        );
        self.end(reason, sink);
    }

    /// The agent holding `role` refused the mission spec (it exits): the mission cannot be
    /// flown as specified, so it ends now, failed, with the agent's reason.
    pub fn refused(&mut self, role: Role, reason: &str, sink: &mut dyn EventSink) {
        if self.done {
            return;
        }
        let reason = format!("the {} refused the mission: {reason}", role.process_name());
        self.end(reason, sink);
    }

    /// Lockstep: the tick waited `waited` s for commands that never came from processes that
    /// still hold their roles (a stuck process, or frames that cannot arrive). The mission
    /// cannot make progress: it ends failed, naming them.
    pub fn stalled(&mut self, waited: f64, sink: &mut dyn EventSink) {
        if self.done {
            return;
        }
        let missing: Vec<&str> = [(Role::Uav, self.got_uav), (Role::Ugv, self.got_ugv)]
            .into_iter()
            .filter(|(_, got)| !got)
            .map(|(r, _)| r.process_name())
            .collect();
        let reason = format!(
            "no progress: tick {} waited {waited:.1} s for the command of the {}, which still holds its role (stuck, or its frames cannot arrive)",
            self.world.clock().tick,
            missing.join(" and the ")
        );
        self.end(reason, sink);
    }

    /// The process was told to stop (a signal, or `tether run` gone): the mission ends failed,
    /// reason "interrupted: ...", with its `mission_end` logged like any other end.
    pub fn interrupt(&mut self, why: &str, sink: &mut dyn EventSink) {
        if self.done {
            return;
        }
        self.end(format!("interrupted: {why}"), sink);
    }

    /// Ends the mission as failed for `reason`.
    fn end(&mut self, reason: String, sink: &mut dyn EventSink) {
        self.say(format!("world-sim: {reason}: the mission cannot go on"));
        self.world.end_lost(&reason, sink);
        self.done = true;
    }

    /// Whether the tick has every command it waits for (or the mission has ended).
    pub fn ready(&self) -> bool {
        self.done || (self.got_uav && self.got_ugv)
    }

    /// Real time: whether this tick must wait for the commands it is owed before it is flown.
    /// A vehicle on a late command flies its last one, and the agents' raised reserve pays for
    /// [`Silence::grace`] such ticks per tank; once they are spent, every tick of the tank
    /// waits for both agents' commands. Before that, a tick waits only when, flown without the
    /// UAV's command, it would leave the tank empty. The shell holds the clock (up to its
    /// silence floor of wall time, 1 s) rather than let a loaded host's hiccups eat the fuel;
    /// a hold that times out lands the UAV ([`WorldDriver::step`]).
    pub fn holds(&self) -> bool {
        let Some(silence) = self.silence else {
            return false;
        };
        !self.ready()
            && self.world.uav_airborne()
            && (self.stale >= silence.grace || self.runs_dry())
    }

    /// Real time: the UAV's command for this tick is missing and, flown without it, the tick
    /// would leave the tank empty.
    fn runs_dry(&self) -> bool {
        !self.got_uav && self.world.uav_would_run_dry()
    }

    /// Whether the UAV is in the air (at the start of the tick being gathered).
    pub fn uav_airborne(&self) -> bool {
        self.world.uav_airborne()
    }

    /// Whether the mission has ended.
    pub fn done(&self) -> bool {
        self.done
    }

    /// Closes the tick with the commands in effect and advances the world. Returns true once
    /// the mission has ended.
    pub fn step(&mut self, sink: &mut dyn EventSink) -> bool {
        if self.done {
            return true;
        }
        self.settle();
        if self.failsafe(sink) || self.judge_robot(sink) {
            return true;
        }
        let faults = self.links.take_faults();
        self.done = self.world.step(&self.uav_cmd, &self.ugv_cmd, faults, sink);
        self.done
    }

    /// Fixes the commands in effect for this tick (once per tick: the links hand each out once).
    fn settle(&mut self) {
        let n = self.world.clock().tick;
        if self.settled == Some(n) {
            return;
        }
        self.settled = Some(n);
        if self.mode == Mode::Lockstep {
            self.links.radio_sent(n, self.uav_sent, self.ugv_sent);
        }
        let (action, cmd) = self.links.commands(n);
        if let Some(a) = action {
            self.uav_cmd.action = a;
        }
        if let Some(c) = cmd {
            self.ugv_cmd = c;
        }
        if !self.ugv_alive {
            self.ugv_cmd = STILL;
        }
        self.uav_cmd.tick = n;
    }

    /// `--ugv external` (real time only): the UGV is a robot outside tether. From here on the
    /// UGV agent's commands are only handed out ([`WorldDriver::ugv_twist`]) and each tick's
    /// pose is the robot's odometry ([`WorldDriver::odometry`]), awaited for the radio's bound
    /// or `floor` s of sim time (the shell's wall-clock floor), whichever is longer; a tick's
    /// pose may be extrapolated from a sample at most `max_age` s old.
    pub fn set_external_ugv(&mut self, floor: f64, max_age: f64) {
        let dt = self.world.clock().dt;
        self.robot = Some(ExternalUgv::new(&self.spec.spec, dt, floor, max_age));
        self.world.set_external_ugv();
    }

    /// An odometry sample off the network, decoded: stamped `stamp` (s of mission time), the
    /// pose in `frame`, the robot's twist (m/s, rad/s).
    pub fn odometry(
        &mut self,
        stamp: f64,
        frame: Frame,
        pose: planner_core::Pose,
        twist: (f64, f64),
    ) {
        if let Some(r) = &mut self.robot {
            r.odometry(stamp, frame, pose, twist);
        }
    }

    /// Whether the tick awaited has a pose now, if only extrapolated from a sample within the
    /// max age (what the shell takes once the tick's time plus that age has passed).
    pub fn odometry_extrapolable(&self) -> bool {
        self.robot
            .as_ref()
            .is_some_and(|r| r.can_extrapolate(r.awaiting()))
    }

    /// s: the max age of a sample a tick's pose is extrapolated from (0 without a robot).
    pub fn odometry_max_age(&self) -> f64 {
        self.robot.as_ref().map_or(0.0, |r| r.max_age())
    }

    /// A sample on the odometry topic that was not odometry in frame `map`.
    pub fn odometry_rejected(&mut self) {
        if let Some(r) = &mut self.robot {
            r.rejected();
        }
    }

    /// The tick whose odometry is still awaited, if any, and how long (s of mission time) it
    /// may be awaited.
    pub fn awaiting_odometry(&self) -> Option<(u64, f64)> {
        let r = self.robot.as_ref()?;
        let n = r.awaiting();
        (!self.done && !r.has(n)).then(|| (n, r.bound()))
    }

    pub fn odometry_counts(&self) -> Option<OdometryCounts> {
        self.robot.as_ref().map(|r| r.counts())
    }

    /// The external UGV's twist over this tick (m/s forward, rad/s counter-clockwise): the UGV
    /// agent's command in effect, clamped to the limits, as a constant velocity; zero while it
    /// is to stand still (under the UAV, or without an agent).
    pub fn ugv_twist(&mut self) -> Option<(f64, f64)> {
        self.robot.as_ref()?;
        self.settle();
        if self.world.ugv_held(self.uav_cmd.action) {
            return Some((0.0, 0.0));
        }
        let dt = self.world.clock().dt;
        let c = self.ugv_cmd;
        let (rotate, drive, _) =
            crate::physics::clamp_ugv(&self.spec.spec.ugv, c.rotate, c.drive, dt, None);
        if let Some(r) = &mut self.robot {
            r.promise(drive, rotate);
        }
        Some((drive / dt, rotate / dt))
    }

    /// The external UGV's pose at the end of this tick (or, before the first, now), judged: a
    /// breach that leaves the mission unsafe lands the UAV and ends it. Returns true if so.
    fn judge_robot(&mut self, sink: &mut dyn EventSink) -> bool {
        let Some(r) = &mut self.robot else {
            return false;
        };
        let tick = r.awaiting();
        let held = self.world.ugv_held(self.uav_cmd.action);
        let still = tick > 0 && (held || !self.ugv_alive);
        let judged = r.judge(tick, still);
        let speed = r.speed();
        match judged {
            Judged::Pose(p) | Judged::Repeated(p) if tick == 0 => self.world.set_ugv_pose(p),
            Judged::Pose(p) | Judged::Repeated(p) => self.world.next_ugv_pose(p, speed, None),
            Judged::Reported(p, f) => self.world.next_ugv_pose(p, speed, Some(f)),
            Judged::Fatal(f) => {
                self.robot_fatal(f, sink);
                return true;
            }
        }
        // Not while the UAV lands on it or sits on it: it is at the rendezvous.
        let behind = r.behind();
        if tick > 0
            && !held
            && let Some(detail) = self.world.ugv_lag(behind, self.pending_site())
        {
            let kind = protocol::events::UgvFaultKind::Lag;
            self.robot_fatal(crate::robot::UgvFault { kind, detail }, sink);
        }
        self.done
    }

    /// The site the UAV's command for this tick publishes, if it does.
    fn pending_site(&self) -> Option<nalgebra::Point2<f64>> {
        self.uav_cmd.events.iter().rev().find_map(|e| match e {
            planner_core::online::PlannerEvent::SiteUpdate { site, .. } => Some(*site),
            _ => None,
        })
    }

    /// A robot's breach that leaves the mission unsafe: the UAV is landed where it is.
    fn robot_fatal(&mut self, f: crate::robot::UgvFault, sink: &mut dyn EventSink) {
        self.say(format!(
            "world-sim: external UGV {}: {}: landing the UAV where it is",
            f.kind.as_str(),
            f.detail
        ));
        self.world.ugv_fault_failsafe(f, sink);
        self.done = true;
    }

    /// Real time: lands the UAV and ends the mission if an agent is silent, or if this tick
    /// would leave the UAV's tank empty while its own command for it is missing.
    fn failsafe(&mut self, sink: &mut dyn EventSink) -> bool {
        let Some(silence) = self.silence else {
            return false;
        };
        if !self.world.uav_airborne() {
            self.missed = [0; 2];
            self.stale = 0;
            return false;
        }
        let mut late = false;
        for (i, got) in [self.got_uav, self.got_ugv].into_iter().enumerate() {
            if self.owed[i] && !got {
                self.missed[i] += 1;
                late = true;
            }
        }
        let reason = self.failsafe_reason(silence);
        self.stale += u64::from(late);
        let Some((role, reason)) = reason else {
            return false;
        };
        self.say(format!("world-sim: {reason}: landing the UAV where it is"));
        self.world.failsafe(role, &reason, sink);
        self.done = true;
        true
    }

    /// Why the UAV must be landed now, if it must: a hold that timed out (its tick would empty
    /// the tank, or the late-tick budget is spent) or an agent silent past the limit.
    fn failsafe_reason(&self, silence: Silence) -> Option<(Role, String)> {
        let roles = [Role::Uav, Role::Ugv];
        if self.runs_dry() {
            return Some((
                Role::Uav,
                format!(
                    "the uav-agent's command for this tick had not arrived ({} ticks without one, the tick held for it up to the silence floor) and one more tick in the air would have left the UAV's tank empty",
                    self.missed[0]
                ),
            ));
        }
        if self.holds() {
            let (late, i) = if self.got_uav {
                (Role::Ugv, 1)
            } else {
                (Role::Uav, 0)
            };
            return Some((
                late,
                format!(
                    "the {} was silent for {} ticks and then for the world's wall-clock floor on a tick held for it, with the UAV in the air and the {} ticks of late commands the agents' raised reserve pays for this tank already flown",
                    late.process_name(),
                    self.missed[i],
                    self.stale
                ),
            ));
        }
        (0..2).find(|&i| self.missed[i] >= silence.limit()).map(|i| {
            (
                roles[i],
                format!(
                    "the {} was silent for {} ticks ({:.2} s sim) while the UAV flew; silent means the longer of comms.max_delay plus two ticks ({}) and the world's wall-clock floor ({})",
                    roles[i].process_name(),
                    self.missed[i],
                    self.missed[i] as f64 * self.world.clock().dt,
                    silence.grace,
                    silence.floor
                ),
            )
        })
    }

    /// The next thing to send or say.
    pub fn poll_out(&mut self) -> Option<WorldOut> {
        self.out.pop_front()
    }

    /// The summary so far (final once the mission has ended).
    pub fn summary(&self) -> Summary {
        self.world.summary()
    }

    fn say(&mut self, line: String) {
        self.out.push_back(WorldOut::Say(line));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sink::VecSink;
    use nalgebra::Point2;
    use protocol::messages::UavCommand;
    use protocol::{Event, MissionStatus};

    fn realtime() -> (WorldDriver, VecSink) {
        let s = Scenario::from_toml_str(crate::scenario::tests::EXAMPLE, "s.toml").unwrap();
        let mut d = WorldDriver::new(&s, Mode::Realtime);
        let mut sink = VecSink(Vec::new());
        d.set_silence_floor(1.0);
        d.start(&mut sink);
        (d, sink)
    }

    fn fly(d: &mut WorldDriver, to: Point2<f64>) {
        let n = d.clock().tick;
        let command = UavCommand {
            tick: n,
            action: UavAction::Fly { to },
            events: Vec::new(),
        };
        d.command_from_uav(n, FromUav { command, sent: 0 });
    }

    fn ugv_still(d: &mut WorldDriver) {
        let n = d.clock().tick;
        let command = UgvCommand { tick: n, ..STILL };
        d.command_from_ugv(n, FromUgv { command, sent: 0 });
    }

    /// Ticks until the mission ends (at most `most`), the UAV's agent answering the first
    /// `answered` of them with `Fly` far away, the UGV's every one.
    fn run(d: &mut WorldDriver, sink: &mut VecSink, answered: u64, most: u64) -> u64 {
        for n in 0..most {
            d.tick_due(sink);
            if n < answered {
                fly(d, Point2::new(1000.0, 25.0));
            }
            ugv_still(d);
            if d.step(sink) {
                return n;
            }
        }
        most
    }

    #[test]
    fn a_silent_uav_agent_lands_the_uav_once_the_late_ticks_are_spent() {
        let (mut d, mut sink) = realtime();
        // The reserve pays for the radio's bound plus two ticks (2) of late commands; the
        // third tick is held, and a step with it still missing is a hold that timed out.
        let end = run(&mut d, &mut sink, 10, 1000);
        assert_eq!(end, 10 + 2, "the first tick past the budget");
        let Some((_, Event::MissionEnd { reason, .. })) = sink.0.last() else {
            panic!("the mission ended");
        };
        assert!(
            reason.contains("the uav-agent was silent for 3 ticks"),
            "{reason}"
        );
        let n = sink.0.len();
        assert!(matches!(
            &sink.0[n - 2].1,
            Event::Failsafe {
                role: Role::Uav,
                ..
            }
        ));
        assert!(matches!(
            &sink.0[n - 1].1,
            Event::MissionEnd {
                status: MissionStatus::Failed,
                ..
            }
        ));
        assert!(matches!(
            sink.0[n - 4].1,
            Event::Uav {
                mode: protocol::UavMode::Landed,
                ..
            }
        ));
    }

    #[test]
    fn the_uav_never_runs_dry_waiting_for_a_late_command() {
        let (mut d, mut sink) = realtime();
        // Its agent answers every tick but the last one the tank has fuel for (50 fuel units
        // at 2 per s is 500 ticks of flight), the first late one of the tank.
        d.set_silence_floor(1e6);
        let end = run(&mut d, &mut sink, 499, 10_000);
        assert!(end < 500, "landed before the tank ran dry (tick {end})");
        let Some((_, Event::MissionEnd { reason, .. })) = sink.0.last() else {
            panic!("the mission ended");
        };
        assert!(reason.contains("left the UAV's tank empty"), "{reason}");
        assert!(!sink.0.iter().any(|(_, e)| matches!(
            e,
            Event::MissionEnd { reason, .. } if reason.contains("fuel depletion")
        )));
    }

    #[test]
    fn only_a_tick_that_would_empty_the_tank_waits_for_the_uav_command() {
        let (mut d, mut sink) = realtime();
        d.set_silence_floor(1e6);
        run(&mut d, &mut sink, 10_000, 498);
        d.tick_due(&mut sink);
        assert!(!d.holds(), "two ticks of fuel left");
        fly(&mut d, Point2::new(1000.0, 25.0));
        ugv_still(&mut d);
        d.step(&mut sink);
        d.tick_due(&mut sink);
        assert!(d.holds(), "one tick of fuel left, no command");
        fly(&mut d, Point2::new(1000.0, 25.0));
        assert!(!d.holds(), "its command arrived");
        let s = Scenario::from_toml_str(crate::scenario::tests::EXAMPLE, "s.toml").unwrap();
        let lockstep = WorldDriver::new(&s, Mode::Lockstep);
        assert!(!lockstep.holds(), "lockstep waits for every command anyway");
    }

    #[test]
    fn past_the_late_ticks_of_a_tank_every_tick_waits_for_both_agents() {
        let (mut d, mut sink) = realtime();
        d.set_silence_floor(1e6);
        let far = Point2::new(1000.0, 25.0);
        // Take off, then two ticks whose UGV command is late: the budget (2) is spent.
        for late in [false, true, true] {
            d.tick_due(&mut sink);
            fly(&mut d, far);
            if !late {
                ugv_still(&mut d);
            }
            assert!(!d.holds(), "within the budget nothing is held");
            d.step(&mut sink);
        }
        d.tick_due(&mut sink);
        assert!(d.holds(), "nothing arrived yet");
        fly(&mut d, far);
        assert!(d.holds(), "the UGV's command is still owed");
        ugv_still(&mut d);
        assert!(!d.holds() && d.ready());
        assert!(!d.step(&mut sink), "the mission goes on");
    }

    #[test]
    fn a_late_ugv_command_past_the_budget_lands_the_uav_naming_the_ugv_agent() {
        let (mut d, mut sink) = realtime();
        d.set_silence_floor(1e6);
        let far = Point2::new(1000.0, 25.0);
        for _ in 0..4 {
            d.tick_due(&mut sink);
            fly(&mut d, far);
            if d.step(&mut sink) {
                break;
            }
        }
        assert!(d.done());
        let n = sink.0.len();
        assert!(matches!(
            &sink.0[n - 2].1,
            Event::Failsafe {
                role: Role::Ugv,
                ..
            }
        ));
    }

    #[test]
    fn landing_gives_the_next_tank_its_own_late_ticks() {
        let (mut d, mut sink) = realtime();
        d.stale = 2;
        d.tick_due(&mut sink);
        assert!(!d.holds(), "on the ground nothing is held");
        fly(&mut d, Point2::new(1000.0, 25.0));
        ugv_still(&mut d);
        d.step(&mut sink);
        assert_eq!(d.stale, 0, "the tank of a landed UAV starts afresh");
    }

    #[test]
    fn in_real_time_the_agents_keep_fuel_for_commands_late_by_the_radio_bound() {
        let s = Scenario::from_toml_str(crate::scenario::tests::EXAMPLE, "s.toml").unwrap();
        let lockstep = WorldDriver::new(&s, Mode::Lockstep).spec().spec.clone();
        let realtime = WorldDriver::new(&s, Mode::Realtime).spec().spec.clone();
        assert_eq!(
            lockstep,
            World::new(&s).spec(),
            "lockstep plans the scenario as it is"
        );
        let ticks = planner_core::ticks_covering(s.params.comms.max_delay, s.sim.dt) + 2;
        let burn = ticks as f64 * s.sim.dt * lockstep.uav.burn_rate();
        assert!(burn > 0.0);
        assert!((realtime.uav.reserve - lockstep.uav.reserve - burn).abs() < 1e-12);
    }

    #[test]
    fn lockstep_has_no_failsafe() {
        let s = Scenario::from_toml_str(crate::scenario::tests::EXAMPLE, "s.toml").unwrap();
        let d = WorldDriver::new(&s, Mode::Lockstep);
        assert!(d.silence.is_none());
    }
}
