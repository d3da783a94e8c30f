//! One tick of the world, in a fixed order (docs/events.md):
//!
//! 1. the UAV's command decides its mode for the tick (a landing happens now, at t_n);
//! 2. the state lines `uav` and `ugv` for t_n are logged, with the mode held over the tick;
//! 3. the faults injected into this tick's messages are logged, then the planner's events
//!    handed in with the command, then the world's own events at t_n (processing start or
//!    abandonment, refuel start, mission end on landing home);
//! 4. physics integrates to t_(n+1): motion, fuel, processing, refuelling; events that happen
//!    then (processing done, refuel done, a crash, the time limit) are logged at t_(n+1).
//!
//! The same order is used by every engine, so every engine writes the same log.

use crate::clock::Clock;
use crate::judge;
use crate::physics::{UavBody, UgvBody};
use crate::robot::UgvFault;
use crate::scenario::Scenario;
use crate::sink::EventSink;
use crate::stats::{Counters, Summary};
use crate::targets::{TargetBook, TargetState};
use nalgebra::Point2;
use planner_core::online::{PlannerEvent, UavAction};
use planner_core::{MissionParams, Pose};
use protocol::MissionStatus;
use protocol::events::{UavSpecLog, UgvSpecLog};
use protocol::faults::{FaultProfile, Injected};
use protocol::{
    Event, MissionSpec, PlanSegment, UavCommand, UavMode, UavObservation, UgvCommand,
    UgvObservation,
};

/// m: the UAV processes a target only when it is on it (the world snaps it onto waypoints).
const ON_TARGET_M: f64 = 1e-6;

/// What the UAV does over one tick, as the world judges its command.
#[derive(Debug, Clone, Copy)]
struct TickMode {
    /// It lands on the UGV now.
    landing: bool,
    /// The target it processes this tick.
    process: Option<usize>,
    /// Landed over the tick (stays landed, or lands now).
    landed_now: bool,
}

impl TickMode {
    /// The mode the state line shows for the tick.
    fn logged(self) -> UavMode {
        if self.landed_now {
            UavMode::Landed
        } else if self.process.is_some() {
            UavMode::Processing
        } else {
            UavMode::Flying
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct MissionEnd {
    status: MissionStatus,
    reason: String,
    /// s
    time: f64,
}

/// The world of one mission.
#[derive(Debug, Clone)]
pub struct World {
    name: String,
    seed: u64,
    params: MissionParams,
    max_time: f64,
    clock: Clock,
    uav: UavBody,
    ugv: UgvBody,
    targets: TargetBook,
    /// The target processed during the last tick, if any.
    processing: Option<usize>,
    /// Finished during the last tick: reported in the observations until the UAV's command
    /// shows it has moved on (an observation may be lost; this is a state, not an edge).
    just_done: Option<usize>,
    /// Ticks of refuelling left while landed; 0 once refuelled.
    refuel_left: u64,
    counters: Counters,
    end: Option<MissionEnd>,
    /// The fault model, its seed resolved.
    faults: FaultProfile,
    /// `--ugv external`: the UGV's poses are a robot's odometry, handed in tick by tick.
    external_ugv: bool,
    /// The external UGV's pose at t_(n+1), its speed by its odometry (m/s) and its report,
    /// for the tick being stepped.
    ugv_next: Option<(Pose, f64, Option<UgvFault>)>,
    /// The refuel site the UAV last published.
    site: Option<Point2<f64>>,
}

impl World {
    /// A world for `scenario`, with its hidden costs drawn from the scenario's seed.
    pub fn new(scenario: &Scenario) -> Self {
        let params = scenario.params.clone();
        let capacity = params.uav.fuel_capacity;
        Self {
            name: scenario.name.clone(),
            seed: scenario.seed,
            targets: TargetBook::new(scenario.draw_costs(), params.on_abandon),
            uav: UavBody {
                position: params.depot,
                fuel: capacity,
                landed: true,
            },
            ugv: UgvBody {
                pose: Pose::new(params.depot, params.ugv.heading),
                speed: 0.0,
            },
            clock: Clock::new(scenario.sim.dt),
            max_time: scenario.sim.max_time,
            params,
            processing: None,
            just_done: None,
            refuel_left: 0,
            counters: Counters {
                min_fuel: capacity,
                ..Counters::default()
            },
            end: None,
            faults: FaultProfile {
                seed: Some(scenario.faults.seed.unwrap_or(scenario.seed)),
                ..scenario.faults.clone()
            },
            external_ugv: false,
            ugv_next: None,
            site: None,
        }
    }

    /// The UGV is a robot outside tether from here on: its poses come from
    /// [`World::set_ugv_pose`] and [`World::next_ugv_pose`], not from the UGV agent's commands.
    pub fn set_external_ugv(&mut self) {
        self.external_ugv = true;
    }

    /// The external UGV's pose now (its first odometry, before the first tick).
    pub fn set_ugv_pose(&mut self, pose: Pose) {
        self.ugv.pose = pose;
    }

    /// The external UGV's pose at the end of the tick about to be stepped, and a breach to
    /// log then (`too_fast`).
    pub fn next_ugv_pose(&mut self, pose: Pose, speed: f64, report: Option<UgvFault>) {
        self.ugv_next = Some((pose, speed, report));
    }

    /// Why an external UGV can no longer make its rendezvous, if it cannot: from the pose handed
    /// in for the end of this tick it needs longer to reach the site (`pending`, published this
    /// tick, or the last one) than the UAV's fuel above its reserve lasts after the tick. That
    /// is the invariant `tether check` holds every tick to, so the UAV is landed before it
    /// breaks (moving at the speed handed in with the pose); `behind` (m and rad short of what
    /// its commands asked) names the lag.
    pub fn ugv_lag(&self, behind: (f64, f64), pending: Option<Point2<f64>>) -> Option<String> {
        let &(pose, speed, _) = self.ugv_next.as_ref()?;
        let site = pending.or(self.site)?;
        let p = &self.params;
        if self.uav.landed || (pose.position - site).norm() <= p.rendezvous_radius {
            return None;
        }
        let burn = p.uav.burn_rate();
        let endurance = (self.uav.fuel - burn * self.clock.dt - p.uav.reserve) / burn;
        let need = planner_core::ugv_time_moving(&p.ugv, pose, (speed, self.clock.dt), site);
        (need > endurance).then(|| {
            format!(
                "at t = {:.3} s the UGV at ({:.2}, {:.2}) needs {need:.2} s to the site ({:.2}, {:.2}) and the UAV's fuel lasts {endurance:.2} s: the robot is {:.2} m and {:.2} rad behind what its commands asked",
                self.clock.at(self.clock.tick + 1),
                pose.position.x,
                pose.position.y,
                site.x,
                site.y,
                behind.0,
                behind.1
            )
        })
    }

    /// Whether the UGV stands still over this tick under the UAV's `action`: the UAV is
    /// landed over it (stays, or lands now), so it sits on the UGV.
    pub fn ugv_held(&self, action: UavAction) -> bool {
        matches!(action, UavAction::Land)
            && (self.uav.landed
                || (self.uav.position - self.ugv.pose.position).norm()
                    <= self.params.rendezvous_radius)
    }

    /// The fault model every receiver of this mission applies, with its seed.
    pub fn faults(&self) -> &FaultProfile {
        &self.faults
    }

    /// Ends the mission as failed because `reason` (a process it needs is gone). Nothing
    /// happens once it has ended.
    pub fn end_lost(&mut self, reason: &str, sink: &mut dyn EventSink) {
        if self.end.is_none() {
            let t = self.clock.now();
            self.finish(t, judge::lost(reason), sink);
        }
    }

    /// Real time's last resort: lands the UAV where it is (no fuel is burnt from here on), logs
    /// `failsafe` for `role` and ends the mission as failed with `reason`.
    pub fn failsafe(&mut self, role: protocol::Role, reason: &str, sink: &mut dyn EventSink) {
        self.failsafe_after(role, reason, None, sink);
    }

    /// The external UGV broke the contract so that the mission can no longer be judged safe:
    /// `ugv_fault`, then the failsafe (the UAV landed where it is, the mission failed).
    pub fn ugv_fault_failsafe(&mut self, fault: UgvFault, sink: &mut dyn EventSink) {
        let reason = format!("external UGV {}: {}", fault.kind.as_str(), fault.detail);
        let line = Event::UgvFault {
            fault: fault.kind,
            detail: fault.detail,
        };
        self.failsafe_after(protocol::Role::Ugv, &reason, Some(line), sink);
    }

    fn failsafe_after(
        &mut self,
        role: protocol::Role,
        reason: &str,
        before: Option<Event>,
        sink: &mut dyn EventSink,
    ) {
        if self.end.is_some() {
            return;
        }
        let t = self.clock.now();
        self.uav.landed = true;
        if sink.wants_states() {
            self.emit_states(t, UavMode::Landed, sink);
        }
        if let Some(e) = before {
            sink.emit(t, e);
        }
        let reason = format!("failsafe: {reason}");
        sink.emit(
            t,
            Event::Failsafe {
                role,
                reason: reason.clone(),
            },
        );
        self.finish(t, judge::lost(&reason), sink);
    }

    /// Whether the UAV is in the air.
    pub fn uav_airborne(&self) -> bool {
        !self.uav.landed
    }

    /// Whether one more tick in the air would leave the UAV's tank empty.
    pub fn uav_would_run_dry(&self) -> bool {
        !self.uav.landed && self.uav.fuel - self.params.uav.burn_rate() * self.clock.dt <= 0.0
    }

    /// What the agents may know: the public specification.
    pub fn spec(&self) -> MissionSpec {
        self.params.clone()
    }

    pub fn clock(&self) -> Clock {
        self.clock
    }

    /// Logs `mission_start`. Call once before the first tick.
    pub fn start(&mut self, version: &str, sink: &mut dyn EventSink) {
        let p = &self.params;
        sink.emit(
            0.0,
            Event::MissionStart {
                version: version.to_string(),
                scenario: self.name.clone(),
                seed: self.seed,
                dt: self.clock.dt,
                max_time: self.max_time,
                depot: [p.depot.x, p.depot.y],
                targets: p.targets.iter().map(|t| [t.x, t.y]).collect(),
                uav: Box::new(UavSpecLog {
                    speed: p.uav.speed,
                    fuel_capacity: p.uav.fuel_capacity,
                    fuel_per_metre: p.uav.fuel_per_metre,
                    reserve: p.uav.reserve,
                    refuel_time: p.uav.refuel_time,
                }),
                ugv: UgvSpecLog {
                    speed: p.ugv.speed,
                    turn_rate: p.ugv.turn_rate,
                    heading: p.ugv.heading,
                    accel: p.ugv.accel,
                    pose_noise: p.ugv.pose_noise,
                    lag: p.ugv.lag,
                },
                rendezvous_radius: p.rendezvous_radius,
                on_abandon: p.on_abandon,
                max_delay: p.comms.max_delay,
                resend_period: p.comms.resend_period,
                faults: (!self.faults.is_none()).then(|| Box::new(self.faults.clone())),
                policy: p.planner.policy,
                expected_cost: p.planner.expected_cost,
                reserve_per_target: p.planner.reserve_per_target,
                tether_margin: p.planner.tether_margin,
                tether_extend: p.planner.tether_extend,
                tether_shorten: p.planner.tether_shorten,
                tether_patience: p.planner.tether_patience,
                tether_lookahead: p.planner.tether_lookahead,
                tether_prior_weight: p.planner.tether_prior_weight,
                tether_inline_retries: p.planner.tether_inline_retries,
                tether_bound_after: p.planner.tether_bound_after,
                external_ugv: self.external_ugv,
            },
        );
    }

    pub fn observe_uav(&self) -> UavObservation {
        UavObservation {
            tick: self.clock.tick,
            position: self.uav.position,
            fuel: self.uav.fuel,
            landed: self.uav.landed,
            refuelled: self.uav.landed && self.refuel_left == 0,
            processing_done: self.just_done,
        }
    }

    pub fn observe_ugv(&self) -> UgvObservation {
        UgvObservation {
            tick: self.clock.tick,
            pose: self.ugv.pose,
            uav_landed: self.uav.landed,
        }
    }

    /// Advances one tick with the agents' commands (the ones in effect: the fault model may
    /// have kept an older one) and the faults injected into this tick's messages. Returns true
    /// once the mission has ended.
    pub fn step(
        &mut self,
        uav_cmd: &UavCommand,
        ugv_cmd: &UgvCommand,
        faults: &[Injected],
        sink: &mut dyn EventSink,
    ) -> bool {
        if self.end.is_some() {
            return true;
        }
        let t = self.clock.now();
        // 1. The UAV's mode for this tick.
        let mode = self.uav_mode(uav_cmd.action);
        // 2. State lines for t_n.
        if sink.wants_states() {
            self.emit_states(t, mode.logged(), sink);
        }
        // 3. Faults, planner events, then the world's events at t_n.
        self.counters.faults_injected += faults.len() as u64;
        for &f in faults {
            sink.emit(t, Event::from(f));
        }
        for e in &uav_cmd.events {
            self.log_planner_event(e, sink);
        }
        if self.end.is_some() {
            return true;
        }
        self.settle_processing(uav_cmd.action, mode.process, sink);
        if mode.landing {
            if self.land(sink) {
                return true;
            }
        } else if !mode.landed_now {
            self.uav.landed = false;
        }
        // 4. Physics over [t_n, t_(n+1)].
        if self.uav.landed {
            self.refuel_tick(sink)
        } else {
            self.fly_tick(uav_cmd.action, ugv_cmd, mode.process, sink)
        }
    }

    /// What the UAV's command means for this tick, given where it is.
    fn uav_mode(&mut self, action: UavAction) -> TickMode {
        let mut landing = false;
        let mut process = None;
        match action {
            UavAction::Land => {
                if !self.uav.landed {
                    let gap = (self.uav.position - self.ugv.pose.position).norm();
                    landing = gap <= self.params.rendezvous_radius;
                }
            }
            // A kept command for the target just finished: its observation has not reached the
            // UAV yet; it hovers.
            UavAction::Process { target } if self.just_done == Some(target) => {}
            UavAction::Process { target } => {
                let valid = target < self.targets.len()
                    && self.targets.state(target) != TargetState::Done
                    && (self.uav.position - self.params.targets[target]).norm() <= ON_TARGET_M;
                if valid {
                    process = Some(target);
                } else {
                    self.counters.rejected_commands += 1;
                }
            }
            UavAction::Fly { .. } => {}
        }
        let stays_landed = self.uav.landed && matches!(action, UavAction::Land);
        TickMode {
            landing,
            process,
            landed_now: stays_landed || landing,
        }
    }

    /// Abandonment of the target processed last tick, the start of a new one, and forgetting a
    /// finished target once the UAV's command shows it heard.
    fn settle_processing(
        &mut self,
        action: UavAction,
        process: Option<usize>,
        sink: &mut dyn EventSink,
    ) {
        let t = self.clock.now();
        if let Some(prev) = self.processing
            && process != Some(prev)
            && self.targets.state(prev) == TargetState::Processing
        {
            self.targets.abandon(prev);
            self.counters.abandoned += 1;
            sink.emit(t, Event::ProcessingAbandoned { target: prev });
        }
        if let Some(tg) = process
            && self.targets.begin(tg)
        {
            sink.emit(t, Event::ProcessingStart { target: tg });
        }
        self.processing = process;
        if !matches!(action, UavAction::Process { target } if self.just_done == Some(target)) {
            self.just_done = None;
        }
    }

    /// The UAV lands on the UGV now; returns true when that ends the mission (home).
    fn land(&mut self, sink: &mut dyn EventSink) -> bool {
        let t = self.clock.now();
        self.uav.landed = true;
        self.refuel_left = self.clock.ticks_for(self.params.uav.refuel_time);
        let at = self.uav.position;
        if let Some(v) = judge::on_landing(&self.params, at, self.ugv.pose.position, &self.targets)
        {
            self.finish(t, v, sink);
            return true;
        }
        self.counters.rendezvous += 1;
        sink.emit(t, Event::RefuelStart { x: at.x, y: at.y });
        if self.refuel_left == 0 {
            self.uav.fuel = self.params.uav.fuel_capacity;
            sink.emit(t, Event::RefuelDone);
        }
        false
    }

    /// A tick landed: refuelling goes on (the UGV is held still under the UAV; in the landing
    /// tick it could not know yet).
    fn refuel_tick(&mut self, sink: &mut dyn EventSink) -> bool {
        // The UAV on it holds the UGV still.
        self.ugv.speed = 0.0;
        self.move_external_ugv(sink);
        if self.refuel_left > 0 {
            self.refuel_left -= 1;
            if self.refuel_left == 0 {
                self.uav.fuel = self.params.uav.fuel_capacity;
                self.clock.tick += 1;
                sink.emit(self.clock.now(), Event::RefuelDone);
                return self.after_tick(sink);
            }
        }
        self.clock.tick += 1;
        self.after_tick(sink)
    }

    /// A tick airborne: both vehicles move, the UAV burns and processes; running dry ends it.
    fn fly_tick(
        &mut self,
        action: UavAction,
        ugv_cmd: &UgvCommand,
        process: Option<usize>,
        sink: &mut dyn EventSink,
    ) -> bool {
        let dt = self.clock.dt;
        let (uav_limits, ugv_limits) = (self.params.uav, self.params.ugv);
        if let UavAction::Fly { to } = action {
            self.counters.uav_distance += self.uav.fly_toward(&uav_limits, to, dt);
        }
        if self.external_ugv {
            self.move_external_ugv(sink);
        } else {
            let (driven, clamped) = self
                .ugv
                .apply(&ugv_limits, ugv_cmd.rotate, ugv_cmd.drive, dt);
            self.counters.ugv_distance += driven;
            self.counters.rejected_commands += clamped as u64;
        }
        let alive = self.uav.burn(&uav_limits, dt);
        self.counters.min_fuel = self.counters.min_fuel.min(self.uav.fuel);
        if let Some(tg) = process
            && self.targets.work(tg, uav_limits.burn_rate() * dt)
        {
            self.processing = None;
            self.just_done = Some(tg);
            sink.emit(
                self.clock.at(self.clock.tick + 1),
                Event::ProcessingDone {
                    target: tg,
                    cost: self.targets.costs()[tg],
                },
            );
        }
        self.clock.tick += 1;
        if !alive {
            self.counters.fuel_depletions += 1;
            let now = self.clock.now();
            if sink.wants_states() {
                self.emit_states(now, UavMode::Flying, sink);
            }
            self.finish(now, judge::depletion(self.uav.position), sink);
            return true;
        }
        self.after_tick(sink)
    }

    /// An external UGV's pose at t_(n+1) is its odometry; a breach it was judged guilty of is
    /// logged then. Without one handed in, it stands where it was.
    fn move_external_ugv(&mut self, sink: &mut dyn EventSink) {
        let Some((pose, speed, report)) = self.ugv_next.take() else {
            return;
        };
        self.counters.ugv_distance += (pose.position - self.ugv.pose.position).norm();
        self.ugv.pose = pose;
        self.ugv.speed = speed;
        if let Some(f) = report {
            sink.emit(
                self.clock.at(self.clock.tick + 1),
                Event::UgvFault {
                    fault: f.kind,
                    detail: f.detail,
                },
            );
        }
    }

    /// The time limit, checked at t_(n+1).
    fn after_tick(&mut self, sink: &mut dyn EventSink) -> bool {
        let now = self.clock.now();
        let Some(v) = judge::timeout(now, self.max_time) else {
            return false;
        };
        if sink.wants_states() {
            let mode = if self.uav.landed {
                UavMode::Landed
            } else {
                UavMode::Flying
            };
            self.emit_states(now, mode, sink);
        }
        self.finish(now, v, sink);
        true
    }

    fn emit_states(&self, t: f64, mode: UavMode, sink: &mut dyn EventSink) {
        sink.emit(
            t,
            Event::Uav {
                x: self.uav.position.x,
                y: self.uav.position.y,
                fuel: self.uav.fuel,
                mode,
            },
        );
        sink.emit(
            t,
            Event::Ugv {
                x: self.ugv.pose.position.x,
                y: self.ugv.pose.position.y,
                heading: self.ugv.pose.heading,
                speed: self.external_ugv.then_some(self.ugv.speed),
            },
        );
    }

    fn log_planner_event(&mut self, e: &PlannerEvent, sink: &mut dyn EventSink) {
        let t = self.clock.now();
        match e {
            PlannerEvent::Plan { segments } => sink.emit(
                t,
                Event::Plan {
                    segments: segments
                        .iter()
                        .map(|s| PlanSegment {
                            segment: s.segment,
                            start: xy(s.start),
                            end: xy(s.end),
                            targets: s.targets.clone(),
                        })
                        .collect(),
                },
            ),
            PlannerEvent::SiteUpdate {
                segment,
                site,
                reason,
            } => {
                self.counters.site_updates += 1;
                self.site = Some(*site);
                if *reason == planner_core::online::SiteReason::Backtrack {
                    self.counters.backtrack(self.clock.tick);
                }
                sink.emit(
                    t,
                    Event::SiteUpdate {
                        segment: *segment,
                        x: site.x,
                        y: site.y,
                        reason: *reason,
                    },
                );
            }
            PlannerEvent::TargetDeferred {
                target,
                from_segment,
                to_segment,
            } => {
                self.counters.deferred += 1;
                self.counters.deferred_set.insert(*target);
                sink.emit(
                    t,
                    Event::TargetDeferred {
                        target: *target,
                        from_segment: *from_segment,
                        to_segment: *to_segment,
                    },
                );
            }
            PlannerEvent::TargetUnserviceable { target, attempts } => {
                if *target < self.targets.len() {
                    self.targets.declare_unserviceable(*target);
                }
                sink.emit(
                    t,
                    Event::TargetUnserviceable {
                        target: *target,
                        attempts: *attempts,
                    },
                );
            }
            PlannerEvent::ProcessingSkipped { target } => {
                self.counters.skipped += 1;
                sink.emit(t, Event::ProcessingSkipped { target: *target });
            }
            PlannerEvent::Abort { reason } => {
                self.finish(t, judge::abort(reason), sink);
            }
        }
    }

    fn finish(&mut self, t: f64, verdict: judge::Verdict, sink: &mut dyn EventSink) {
        sink.emit(
            t,
            Event::MissionEnd {
                status: verdict.status,
                reason: verdict.reason.clone(),
                costs: self.targets.costs().to_vec(),
            },
        );
        self.end = Some(MissionEnd {
            status: verdict.status,
            reason: verdict.reason,
            time: t,
        });
    }

    /// The summary so far (final once the mission has ended).
    pub fn summary(&self) -> Summary {
        let (status, reason, time) = match &self.end {
            Some(e) => (e.status, e.reason.clone(), e.time),
            None => (
                MissionStatus::Failed,
                "not finished".to_string(),
                self.clock.now(),
            ),
        };
        let c = &self.counters;
        Summary {
            status,
            reason,
            targets: self.targets.len(),
            processed: self.targets.count(TargetState::Done),
            unserviceable: self.targets.count(TargetState::Unserviceable),
            uav_distance: c.uav_distance,
            ugv_distance: c.ugv_distance,
            mission_time: time,
            rendezvous: c.rendezvous,
            site_updates: c.site_updates,
            backtracks: c.backtracks,
            deferred: c.deferred,
            deferred_targets: c.deferred_set.len() as u64,
            abandoned: c.abandoned,
            skipped: c.skipped,
            min_fuel: c.min_fuel,
            fuel_depletions: c.fuel_depletions,
            ticks: self.clock.tick,
            rejected_commands: c.rejected_commands,
            faults_injected: c.faults_injected,
        }
    }
}

fn xy(p: Point2<f64>) -> [f64; 2] {
    [p.x, p.y]
}
