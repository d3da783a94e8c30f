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
use crate::scenario::Scenario;
use crate::sink::EventSink;
use crate::stats::Summary;
use crate::world::World;
use planner_core::online::UavAction;
use protocol::links::WorldLinks;
use protocol::wire::{FromUav, FromUgv, Mode, SpecMsg, ToUav, ToUgv, spec_hash};
use protocol::{Role, UavCommand, UgvCommand};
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
    out: VecDeque<WorldOut>,
    done: bool,
}

impl WorldDriver {
    /// The world of `scenario`, run in `mode`.
    pub fn new(scenario: &Scenario, mode: Mode) -> Self {
        let world = World::new(scenario);
        let spec = world.spec();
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
            out: VecDeque::new(),
            done: false,
        }
    }

    /// What every agent is told of the mission.
    pub fn spec(&self) -> &SpecMsg {
        &self.spec
    }

    pub fn clock(&self) -> Clock {
        self.world.clock()
    }

    /// Logs `mission_start` and hands out the spec. Call once, before the first tick.
    pub fn start(&mut self, sink: &mut dyn EventSink) {
        self.out
            .push_back(WorldOut::Spec(Box::new(self.spec.clone())));
        self.world.start(protocol::VERSION, sink);
    }

    /// Real time: a lost UGV agent whose successor has not joined within `seconds` of sim time
    /// ends the mission (with no limit set, the UGV waits until the mission's time limit).
    pub fn set_rejoin_timeout(&mut self, seconds: f64) {
        self.rejoin_ticks = Some(planner_core::ticks_covering(seconds, self.world.clock().dt));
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
        let n = self.world.clock().tick;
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
        let faults = self.links.take_faults();
        self.done = self.world.step(&self.uav_cmd, &self.ugv_cmd, faults, sink);
        self.done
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
