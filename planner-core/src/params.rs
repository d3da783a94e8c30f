//! The public mission parameters: what a real UAV and UGV know before take-off.
//!
//! This is deliberately *not* the scenario file: the hidden processing-cost model lives with
//! the world simulator, and nothing here can carry it.

use crate::planner_params::PlannerParams;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// UAV limits. The UAV flies at a constant ground speed and burns
/// `speed * fuel_per_metre` fuel units per second whenever it is airborne.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UavParams {
    /// m/s, constant ground speed.
    pub speed: f64,
    /// Fuel units in a full tank.
    pub fuel_capacity: f64,
    /// Fuel units burned per metre flown (and per `1/speed` seconds of hovering).
    pub fuel_per_metre: f64,
    /// s spent landed on the UGV to refill (no burn while landed).
    pub refuel_time: f64,
    /// Fuel units never planned into: the planner treats `fuel_capacity - reserve` as the tank.
    pub reserve: f64,
}

impl UavParams {
    /// Fuel units per second while airborne.
    pub fn burn_rate(&self) -> f64 {
        self.speed * self.fuel_per_metre
    }

    /// Usable fuel units of a full tank.
    pub fn usable_fuel(&self) -> f64 {
        self.fuel_capacity - self.reserve
    }

    /// U: metres a full tank flies, reserve excluded.
    pub fn range_m(&self) -> f64 {
        self.usable_fuel() / self.fuel_per_metre
    }

    /// Seconds airborne a full tank lasts, reserve excluded.
    pub fn endurance_s(&self) -> f64 {
        self.usable_fuel() / self.burn_rate()
    }
}

/// UGV limits: a differential-drive robot that rotates in place and drives forward or in reverse.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UgvParams {
    /// m/s, maximum linear speed (forward or reverse).
    pub speed: f64,
    /// rad/s, maximum angular speed.
    pub turn_rate: f64,
    /// rad, initial heading at the depot.
    pub heading: f64,
    /// m/s², the most the robot speeds up or slows down by (`ugv.accel`); none: instant.
    #[serde(default)]
    pub accel: Option<f64>,
    /// m, how far one odometry pose may stray from the truth (`ugv.pose_noise`); none: exact.
    #[serde(default)]
    pub pose_noise: Option<f64>,
    /// s, how late the robot follows a change of its command (`ugv.lag`, its response time);
    /// none: at once.
    #[serde(default)]
    pub lag: Option<f64>,
}

impl UgvParams {
    /// The robot's limits with no acceleration bound and exact poses.
    pub const fn instant(speed: f64, turn_rate: f64, heading: f64) -> Self {
        Self {
            speed,
            turn_rate,
            heading,
            accel: None,
            pose_noise: None,
            lag: None,
        }
    }

    /// s a turn and a drive from rest to rest need beyond `rotation / turn_rate + distance /
    /// speed`: speeding up to `speed` and braking from it at `accel` cost `speed / accel`
    /// together (a drive too short to reach `speed` costs less: 2 sqrt(d / accel) <= d / speed +
    /// speed / accel), and a robot with a response `lag` starts the turn and the drive that
    /// much late each. 0 without either.
    pub fn ramp_s(&self) -> f64 {
        self.accel.map_or(0.0, |a| self.speed / a) + 2.0 * self.lag_s()
    }

    /// s the robot's response lag (0 when it follows its command at once).
    pub fn lag_s(&self) -> f64 {
        self.lag.unwrap_or(0.0)
    }

    /// m a pose may stray from the truth (0 when exact).
    pub fn noise_m(&self) -> f64 {
        self.pose_noise.unwrap_or(0.0)
    }

    /// (m, rad): how far the UGV's pose may move and turn from one tick to the next, `dt` s
    /// apart, as the world judges a robot and `tether check` a log: its limits, plus twice the
    /// declared noise (both poses may stray). `still` (the UAV sits on it): nothing, but that a
    /// robot with a declared acceleration coasts to a stop, which it may take up to `accel` to
    /// do: no farther than the last tick's `prev` drive (itself measured between noisy poses,
    /// so twice the noise more), turning within its turn rate (a turn in place does not move
    /// the UAV off it).
    pub fn tick_allowance(&self, dt: f64, still: bool, prev: (f64, f64)) -> (f64, f64) {
        let noise = 2.0 * self.noise_m();
        match (still, self.accel) {
            (false, _) => (self.speed * dt + noise, self.turn_rate * dt),
            (true, Some(_)) => (
                (prev.0 + noise).min(self.speed * dt) + noise,
                self.turn_rate * dt,
            ),
            (true, None) => (noise, 0.0),
        }
    }
}

/// What an abandoned target needs on its next visit. Public knowledge (operators know how their
/// processing works); what it costs is not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AbandonRule {
    /// All of its cost again.
    Restart,
    /// Only what was left.
    Resume,
}

impl AbandonRule {
    pub fn as_str(self) -> &'static str {
        match self {
            AbandonRule::Restart => "restart",
            AbandonRule::Resume => "resume",
        }
    }
}

/// Everything the planner may know about a mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionParams {
    /// m; both vehicles start and end here.
    pub depot: Point2<f64>,
    /// m; the targets in the scenario's order (plans refer to them by index).
    pub targets: Vec<Point2<f64>>,
    pub uav: UavParams,
    pub ugv: UgvParams,
    /// m; the UAV may land on the UGV only when they are this close.
    pub rendezvous_radius: f64,
    pub on_abandon: AbandonRule,
    /// The radio link's declared bound (docs/faults.md).
    #[serde(default)]
    pub comms: CommsParams,
    /// The planning policy and the operator's declared priors (docs/policies.md).
    #[serde(default)]
    pub planner: PlannerParams,
}

/// What the operator declares about the UAV <-> UGV radio: public, so the planner can plan
/// with it. The planner is safe under any fault profile whose worst delivery time stays within
/// `max_delay` (docs/faults.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CommsParams {
    /// s: the worst time, retransmissions included, for a radio message to arrive beyond the
    /// next tick. 0: the paper's perfect radio.
    pub max_delay: f64,
    /// s between re-sends of a refuel site the UGV has not acknowledged yet.
    pub resend_period: f64,
}

/// Default re-send period of unacknowledged refuel sites, s.
pub const DEFAULT_RESEND_PERIOD: f64 = 0.25;

impl Default for CommsParams {
    fn default() -> Self {
        Self {
            max_delay: 0.0,
            resend_period: DEFAULT_RESEND_PERIOD,
        }
    }
}

/// A parameter set the planner cannot work with. The scenario loader reports these with file
/// positions first; this is the planner's own guard for callers that build parameters in code.
#[derive(Debug, Error, PartialEq)]
pub enum ParamsError {
    #[error("{field} must be finite and positive, got {value}")]
    NotPositive { field: &'static str, value: f64 },
    #[error("{field} must be finite and non-negative, got {value}")]
    Negative { field: &'static str, value: f64 },
    #[error("uav.reserve ({reserve}) must be smaller than uav.fuel_capacity ({capacity})")]
    ReserveTooLarge { reserve: f64, capacity: f64 },
    #[error("{what} has a non-finite coordinate")]
    NonFinitePoint { what: String },
}

impl MissionParams {
    /// Checks the invariants every planner function assumes.
    pub fn check(&self) -> Result<(), ParamsError> {
        let positive = [
            ("uav.speed", self.uav.speed),
            ("uav.fuel_capacity", self.uav.fuel_capacity),
            ("uav.fuel_per_metre", self.uav.fuel_per_metre),
            ("ugv.speed", self.ugv.speed),
            ("ugv.turn_rate", self.ugv.turn_rate),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamsError::NotPositive { field, value });
            }
        }
        let non_negative = [
            ("uav.refuel_time", self.uav.refuel_time),
            ("uav.reserve", self.uav.reserve),
            ("rendezvous_radius", self.rendezvous_radius),
            ("comms.max_delay", self.comms.max_delay),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamsError::Negative { field, value });
            }
        }
        for (field, value) in [
            ("planner.expected_cost", self.planner.expected_cost),
            (
                "planner.reserve_per_target",
                self.planner.reserve_per_target,
            ),
        ] {
            if let Some(value) = value
                && !(value.is_finite() && value >= 0.0)
            {
                return Err(ParamsError::Negative { field, value });
            }
        }
        if !(self.comms.resend_period.is_finite() && self.comms.resend_period > 0.0) {
            return Err(ParamsError::NotPositive {
                field: "comms.resend_period",
                value: self.comms.resend_period,
            });
        }
        if !self.ugv.heading.is_finite() {
            return Err(ParamsError::NotPositive {
                field: "ugv.heading",
                value: self.ugv.heading,
            });
        }
        if self.uav.reserve >= self.uav.fuel_capacity {
            return Err(ParamsError::ReserveTooLarge {
                reserve: self.uav.reserve,
                capacity: self.uav.fuel_capacity,
            });
        }
        if !(self.depot.x.is_finite() && self.depot.y.is_finite()) {
            return Err(ParamsError::NonFinitePoint {
                what: "depot".into(),
            });
        }
        for (i, t) in self.targets.iter().enumerate() {
            if !(t.x.is_finite() && t.y.is_finite()) {
                return Err(ParamsError::NonFinitePoint {
                    what: format!("target {i}"),
                });
            }
        }
        Ok(())
    }
}
