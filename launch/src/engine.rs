//! The in-process engine: the world and both agents stepped in lockstep, in one thread, as fast
//! as the CPU allows. The same state machines the processes run; only the message passing is a
//! function call.
//!
//! Per tick n: the world hands out observations of t_n; the radio messages sent at tick n-1 are
//! delivered (so each agent's view of the other is a tick old); the UAV then the UGV decide; the
//! world applies both commands and the UAV's planner events. Messages sent now arrive at n+1.

use planner_core::PlanError;
use planner_core::online::UavAction;
use protocol::{SiteUpdate, UavCommand, UgvStatus};
use std::time::Instant;
use uav_agent::UavAgent;
use ugv_agent::UgvAgent;
use world_sim::{EventSink, Scenario, Summary, World};

/// One mission in memory, stepped a tick at a time.
pub struct Lockstep {
    world: World,
    uav: UavAgent,
    ugv: UgvAgent,
    to_ugv: Option<SiteUpdate>,
    to_uav: Option<UgvStatus>,
    command: UavCommand,
    done: bool,
}

impl Lockstep {
    /// Builds the world and the agents (the UAV runs Phase 1 here) and logs `mission_start`.
    pub fn new(scenario: &Scenario, sink: &mut dyn EventSink) -> Result<Self, PlanError> {
        let mut world = World::new(scenario);
        let spec = world.spec();
        let dt = scenario.sim.dt;
        let uav = UavAgent::new(spec.clone(), dt, scenario.seed)?;
        let ugv = UgvAgent::new(&spec, dt);
        world.start(protocol::VERSION, sink);
        Ok(Self {
            world,
            uav,
            ugv,
            to_ugv: None,
            to_uav: None,
            command: UavCommand {
                tick: 0,
                action: UavAction::Land,
                events: Vec::with_capacity(16),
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
        let uav_obs = self.world.observe_uav();
        let ugv_obs = self.world.observe_ugv();
        if let Some(s) = self.to_uav.take() {
            self.uav.handle_status(s);
        }
        if let Some(m) = self.to_ugv.take() {
            self.ugv.handle_site(m);
        }
        let site = match decision_ns {
            Some(samples) => {
                let start = Instant::now();
                let site = self.uav.step(&uav_obs, &mut self.command);
                samples.push(start.elapsed().as_nanos().min(u32::MAX as u128) as u32);
                site
            }
            None => self.uav.step(&uav_obs, &mut self.command),
        };
        let (ugv_command, status) = self.ugv.step(&ugv_obs);
        self.done = self.world.step(&self.command, &ugv_command, sink);
        self.to_ugv = site;
        self.to_uav = Some(status);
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
