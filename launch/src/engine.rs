//! The in-process engine: the world's and both agents' drivers connected by function calls, in
//! one thread, as fast as the CPU allows. The same drivers the processes run, so the same tick
//! order, faults and barrier: only the transport is missing.

use planner_core::PlanError;
use planner_core::online::UavAction;
use planner_core::optimum::Optimum;
use planner_core::policy::Oracle;
use protocol::driver::{Agent, AgentDriver};
use protocol::wire::Mode;
use std::time::Instant;
use uav_agent::UavCore;
use ugv_agent::UgvCore;
use world_sim::{EventSink, Scenario, Summary, WorldDriver, WorldOut};

/// Whether the agents take the spec the world will hand them in `mode` (the UAV runs Phase 1
/// on it), so that `run` refuses before any process starts what an agent would refuse after.
/// In real time that spec's `uav.reserve` is raised for late commands (docs/protocol.md): when
/// only that makes the mission unplannable, the error says so, since the figures it quotes are
/// not the scenario's; when the scenario as written cannot be planned either, the error is the
/// scenario's own.
pub fn agents_accept(scenario: &Scenario, mode: Mode) -> Result<(), String> {
    let spec = |m| WorldDriver::new(scenario, m).spec().clone();
    let told = spec(mode);
    let Err(e) = UavCore::with_oracle(&told, None) else {
        return Ok(());
    };
    if mode == Mode::Lockstep {
        return Err(e.to_string());
    }
    let written = spec(Mode::Lockstep);
    if let Err(own) = UavCore::with_oracle(&written, None) {
        return Err(own.to_string());
    }
    let (r, r0) = (told.spec.uav.reserve, written.spec.uav.reserve);
    Err(format!(
        "{e} (in realtime mode the agents plan with uav.reserve = {r:.2}, the scenario's {r0:.2} plus {:.2} fuel units for commands late by comms.max_delay plus two ticks, docs/protocol.md; lockstep plans it)",
        r - r0
    ))
}

/// One mission in memory, stepped a tick at a time.
pub struct Lockstep {
    world: WorldDriver,
    uav: AgentDriver<UavCore>,
    ugv: AgentDriver<UgvCore>,
}

/// What a caller flying many policies on one mission computed once (a study's reference).
#[derive(Debug, Clone, Copy, Default)]
pub struct Known<'a> {
    /// The optimum on the mission's tour for its hidden costs (only `clairvoyant` uses it).
    pub optimum: Option<&'a Optimum>,
    /// The TSP tour Phase 1 solves for the scenario's seed (targets in order): every policy cuts
    /// the same tour, so it need not be solved again.
    pub tour: Option<&'a [usize]>,
}

/// One UAV decision as `bench online` times it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Decision {
    /// ns of wall time for the UAV agent's step, planner included.
    pub ns: u32,
    /// The UAV takes off with this command: a segment starts (Case 5 and, for `tether`, the
    /// re-cut of the tour ahead).
    pub take_off: bool,
}

impl Lockstep {
    /// Builds the world and the agents (the UAV runs Phase 1 here) and logs `mission_start`.
    pub fn new(scenario: &Scenario, sink: &mut dyn EventSink) -> Result<Self, PlanError> {
        Self::with_known(scenario, sink, Known::default())
    }

    /// As [`Lockstep::new`], with what a study has already computed for the mission (its
    /// reference, [`Known`]): `clairvoyant` flies the optimum without computing it again, and
    /// every policy's Phase 1 cuts the known tour instead of solving the TSP again.
    pub fn with_known(
        scenario: &Scenario,
        sink: &mut dyn EventSink,
        known: Known,
    ) -> Result<Self, PlanError> {
        let optimum = known.optimum;
        let mut world = WorldDriver::new(scenario, Mode::Lockstep);
        let spec = world.spec().clone();
        // The oracle input: only `clairvoyant` gets the hidden costs, and only here.
        let oracle = spec
            .spec
            .planner
            .policy
            .needs_oracle()
            .then(|| scenario.draw_costs());
        let oracle = oracle.as_deref().map(|costs| Oracle { costs, optimum });
        let uav = UavCore::with_tour(&spec, oracle, known.tour)?;
        let ugv = UgvCore::from_spec(&spec).expect("a UGV agent takes any spec");
        world.start(sink);
        while world.poll_out().is_some() {}
        Ok(Self {
            world,
            uav: AgentDriver::new(uav, &spec.faults, spec.dt, Mode::Lockstep),
            ugv: AgentDriver::new(ugv, &spec.faults, spec.dt, Mode::Lockstep),
        })
    }

    /// One tick. Returns true once the mission has ended. With `decisions`, the UAV's decision
    /// for this tick (its time, planner included, and whether it takes off) is appended to it.
    pub fn tick(
        &mut self,
        sink: &mut dyn EventSink,
        decisions: Option<&mut Vec<Decision>>,
    ) -> bool {
        if self.world.done() {
            return true;
        }
        self.world.tick_due(sink);
        while let Some(out) = self.world.poll_out() {
            match out {
                WorldOut::ToUav(m) => self.uav.observation(m),
                WorldOut::ToUgv(m) => self.ugv.observation(m),
                WorldOut::Spec(_) | WorldOut::Say(_) => {}
            }
        }
        let start = decisions.is_some().then(Instant::now);
        let uav = self.uav.poll_step();
        let ns = start.map(|s| s.elapsed().as_nanos().min(u32::MAX as u128) as u32);
        let take_off = !self.world.uav_airborne()
            && uav
                .as_ref()
                .is_some_and(|s| s.command.command.action != UavAction::Land);
        if let (Some(samples), Some(ns)) = (decisions, ns) {
            samples.push(Decision { ns, take_off });
        }
        if let Some(step) = uav {
            if let Some((seq, site)) = step.radio {
                self.ugv.peer_message(seq, step.tick, site);
            }
            self.world.command_from_uav(step.tick, step.command);
        }
        if let Some(step) = self.ugv.poll_step() {
            if let Some((seq, status)) = step.radio {
                self.uav.peer_message(seq, step.tick, status);
            }
            self.world.command_from_ugv(step.tick, step.command);
        }
        self.world.step(sink)
    }

    /// Targets in the largest Phase 1 segment (what a decision may have to scan).
    pub fn largest_segment(&self) -> usize {
        self.uav
            .agent()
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
    run_mission_with(scenario, sink, Known::default())
}

/// As [`run_mission`], with what a caller already computed (see [`Lockstep::with_known`]).
pub fn run_mission_with(
    scenario: &Scenario,
    sink: &mut dyn EventSink,
    known: Known,
) -> Result<Summary, PlanError> {
    let mut m = Lockstep::with_known(scenario, sink, known)?;
    while !m.tick(sink, None) {}
    Ok(m.summary())
}
