//! The in-process engine: the world and both agents stepped in lockstep, in one thread, as fast
//! as the CPU allows. The same state machines the processes run; only the message passing is a
//! function call.
//!
//! Per tick n: the world hands out observations of t_n; the radio messages due at n are
//! delivered (without faults, those sent at n-1, so each agent's view of the other is a tick
//! old); the UAV then the UGV decide; the world applies the commands in effect and the UAV's
//! planner events. Every message passes the fault model (`protocol::links`), exactly as in the
//! process shells.

use planner_core::PlanError;
use planner_core::online::UavAction;
use protocol::faults::Link;
use protocol::links::{AgentLinks, WorldLinks};
use protocol::{SiteUpdate, UavCommand, UavObservation, UgvCommand, UgvObservation, UgvStatus};
use std::time::Instant;
use uav_agent::UavAgent;
use ugv_agent::UgvAgent;
use world_sim::{EventSink, Scenario, Summary, World};

/// One mission in memory, stepped a tick at a time.
pub struct Lockstep {
    world: World,
    uav: UavAgent,
    ugv: UgvAgent,
    links: WorldLinks,
    uav_in: AgentLinks<UavObservation, UgvStatus>,
    ugv_in: AgentLinks<UgvObservation, SiteUpdate>,
    sites_sent: u64,
    statuses_sent: u64,
    command: UavCommand,
    action: UavAction,
    ugv_command: UgvCommand,
    done: bool,
}

impl Lockstep {
    /// Builds the world and the agents (the UAV runs Phase 1 here) and logs `mission_start`.
    pub fn new(scenario: &Scenario, sink: &mut dyn EventSink) -> Result<Self, PlanError> {
        let mut world = World::new(scenario);
        let spec = world.spec();
        let dt = scenario.sim.dt;
        // The oracle input: only `clairvoyant` gets the hidden costs, and only here.
        let oracle = spec
            .planner
            .policy
            .needs_oracle()
            .then(|| scenario.draw_costs());
        let uav = UavAgent::with_oracle(spec.clone(), dt, scenario.seed, oracle.as_deref())?;
        let ugv = UgvAgent::new(&spec, dt);
        world.start(protocol::VERSION, sink);
        let faults = world.faults().clone();
        Ok(Self {
            world,
            uav,
            ugv,
            links: WorldLinks::new(&faults, dt),
            uav_in: AgentLinks::new(&faults, dt, Link::WorldToUav, Link::UgvToUav),
            ugv_in: AgentLinks::new(&faults, dt, Link::WorldToUgv, Link::UavToUgv),
            sites_sent: 0,
            statuses_sent: 0,
            command: UavCommand {
                tick: 0,
                action: UavAction::Land,
                events: Vec::with_capacity(16),
            },
            action: UavAction::Land,
            ugv_command: UgvCommand {
                tick: 0,
                rotate: 0.0,
                drive: 0.0,
            },
            done: false,
        })
    }

    /// One tick. Returns true once the mission has ended. With `decision_ns`, the UAV's
    /// decision time for this tick (planner included) is appended to it.
    pub fn tick(&mut self, sink: &mut dyn EventSink, decision_ns: Option<&mut Vec<u32>>) -> bool {
        if self.done {
            return true;
        }
        let n = self.world.clock().tick;
        self.links.send_observations(n);
        let uav_obs = self.uav_in.observe(n, self.world.observe_uav());
        let ugv_obs = self.ugv_in.observe(n, self.world.observe_ugv());
        while let Some(s) = self.uav_in.heard(n) {
            self.uav.handle_status(s);
        }
        while let Some(m) = self.ugv_in.heard(n) {
            self.ugv.handle_site(m);
        }
        self.command.events.clear();
        if let Some(obs) = uav_obs {
            let site = match decision_ns {
                Some(samples) => {
                    let start = Instant::now();
                    let site = self.uav.step(&obs, &mut self.command);
                    samples.push(start.elapsed().as_nanos().min(u32::MAX as u128) as u32);
                    site
                }
                None => self.uav.step(&obs, &mut self.command),
            };
            self.links.uav_command(n, self.command.action);
            if let Some(m) = site {
                self.sites_sent += 1;
                self.ugv_in.hear(self.sites_sent, n, m);
            }
        }
        if let Some(obs) = ugv_obs {
            let (cmd, status) = self.ugv.step(&obs);
            self.links.ugv_command(n, cmd);
            self.statuses_sent += 1;
            self.uav_in.hear(self.statuses_sent, n, status);
        }
        self.links
            .radio_sent(n, self.sites_sent, self.statuses_sent);
        let (action, ugv_command) = self.links.commands(n);
        if let Some(a) = action {
            self.action = a;
        }
        if let Some(c) = ugv_command {
            self.ugv_command = c;
        }
        self.command.tick = n;
        self.command.action = self.action;
        self.done = self.world.step(
            &self.command,
            &self.ugv_command,
            self.links.take_faults(),
            sink,
        );
        self.done
    }

    /// Targets in the largest Phase 1 segment (what a decision may have to scan).
    pub fn largest_segment(&self) -> usize {
        self.uav
            .phase1()
            .segments
            .iter()
            .map(|s| s.targets.len())
            .max()
            .unwrap_or(0)
    }

    pub fn summary(&self) -> Summary {
        self.world.summary()
    }
}

/// Runs one mission to its end. Fails only when the scenario cannot be planned.
pub fn run_mission(scenario: &Scenario, sink: &mut dyn EventSink) -> Result<Summary, PlanError> {
    let mut m = Lockstep::new(scenario, sink)?;
    while !m.tick(sink, None) {}
    Ok(m.summary())
}
