//! The in-process engine: the world and both agents stepped in lockstep, in one thread, as fast
//! as the CPU allows. The same state machines the processes run; only the message passing is a
//! function call.
//!
//! Per tick n: the world hands out observations of t_n; the radio messages sent at tick n-1 are
//! delivered (so each agent's view of the other is a tick old); the UAV then the UGV decide; the
//! world applies both commands and the UAV's planner events. Messages sent now arrive at n+1.

use planner_core::PlanError;
use protocol::{SiteUpdate, UavCommand, UgvStatus};
use uav_agent::UavAgent;
use ugv_agent::UgvAgent;
use world_sim::{EventSink, Scenario, Summary, World};

/// Runs one mission to its end. Fails only when Phase 1 cannot plan the scenario.
pub fn run_mission(scenario: &Scenario, sink: &mut dyn EventSink) -> Result<Summary, PlanError> {
    let mut world = World::new(scenario);
    let spec = world.spec();
    let dt = scenario.sim.dt;
    let mut uav = UavAgent::new(spec.clone(), dt, scenario.seed)?;
    let mut ugv = UgvAgent::new(&spec, dt);
    world.start(protocol::VERSION, sink);

    let mut to_ugv: Option<SiteUpdate> = None;
    let mut to_uav: Option<UgvStatus> = None;
    let mut command = UavCommand {
        tick: 0,
        action: planner_core::online::UavAction::Land,
        events: Vec::with_capacity(16),
    };
    loop {
        let uav_obs = world.observe_uav();
        let ugv_obs = world.observe_ugv();
        if let Some(s) = to_uav.take() {
            uav.handle_status(s);
        }
        if let Some(m) = to_ugv.take() {
            ugv.handle_site(m);
        }
        let site = uav.step(&uav_obs, &mut command);
        let (ugv_command, status) = ugv.step(&ugv_obs);
        if world.step(&command, &ugv_command, sink) {
            break;
        }
        to_ugv = site;
        to_uav = Some(status);
    }
    Ok(world.summary())
}
