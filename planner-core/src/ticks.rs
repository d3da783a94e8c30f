//! The string model counted in whole ticks.
//!
//! The world moves the UAV at most `speed * dt` per tick and burns `burn_rate * dt` every
//! airborne tick, so a leg of length L costs exactly `ceil(L / (speed * dt))` ticks of fuel (the
//! last one partly idle). Counting the UAV's reach and the UGV's arrival in those ticks makes the
//! invariant exact on the simulation's grid: no float rounding can turn into a depletion.

use crate::params::UavParams;

/// Slack (m) within which the world snaps the UAV onto its waypoint; the same figure makes the
/// planner's tick count agree with the world's motion.
pub const SNAP_M: f64 = 1e-9;

/// Fuel (units, relative to the tank) kept above the reserve so that "at the reserve" never
/// reads as "at zero" when the reserve is zero.
pub const FUEL_MARGIN: f64 = 1e-9;

/// Tick arithmetic for one mission.
#[derive(Debug, Clone, Copy)]
pub struct TickModel {
    /// s per tick.
    pub dt: f64,
    /// m flown per tick.
    pub step_m: f64,
    /// fuel units burned per airborne tick.
    pub burn: f64,
    reserve: f64,
    margin: f64,
}

impl TickModel {
    pub fn new(uav: &UavParams, dt: f64) -> Self {
        Self {
            dt,
            step_m: uav.speed * dt,
            burn: uav.burn_rate() * dt,
            reserve: uav.reserve,
            margin: FUEL_MARGIN * uav.fuel_capacity,
        }
    }

    /// Ticks to fly `len` metres.
    #[inline]
    pub fn flight(&self, len: f64) -> i64 {
        ((len - SNAP_M) / self.step_m).ceil().max(0.0) as i64
    }

    /// Airborne ticks `fuel` still allows while staying above the reserve (negative: none).
    #[inline]
    pub fn airborne(&self, fuel: f64) -> i64 {
        ((fuel - self.reserve - self.margin) / self.burn).floor() as i64
    }

    /// Airborne ticks `fuel` allows after the tick about to be flown: the planner decides one
    /// tick ahead, so what it commits to must still fit once that tick has burnt.
    #[inline]
    pub fn reach(&self, fuel: f64) -> i64 {
        self.airborne(fuel - self.burn)
    }

    /// Airborne ticks that burn at least `fuel` units (0 for none or a bad figure), rounded
    /// as every duration is (`ticks_covering`): processing `fuel` takes that long.
    #[inline]
    pub fn covering_fuel(&self, fuel: f64) -> i64 {
        if fuel.is_finite() {
            self.covering(fuel / self.burn * self.dt)
        } else {
            0
        }
    }

    /// Whole ticks that cover `seconds`.
    #[inline]
    pub fn covering(&self, seconds: f64) -> i64 {
        crate::ticks_covering(seconds, self.dt) as i64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> TickModel {
        let uav = UavParams {
            speed: 2.0,
            fuel_capacity: 50.0,
            fuel_per_metre: 1.0,
            refuel_time: 10.0,
            reserve: 0.0,
        };
        TickModel::new(&uav, 0.05)
    }

    #[test]
    fn flight_ticks_round_up_but_not_on_exact_multiples() {
        let m = model();
        assert_eq!(m.flight(0.0), 0);
        assert_eq!(m.flight(0.1), 1);
        assert_eq!(m.flight(0.1000001), 2);
        assert_eq!(m.flight(1.0), 10);
    }

    #[test]
    fn airborne_ticks_keep_fuel_above_zero() {
        let m = model();
        // 50 units at 0.1 per tick: 499 ticks keep more than 0 (the 500th would reach 0).
        assert_eq!(m.airborne(50.0), 499);
        assert_eq!(m.airborne(0.05), 0, "half a tick of fuel flies no tick");
        assert_eq!(m.airborne(0.0), -1, "at the margin already");
        assert!(50.0 - m.airborne(50.0) as f64 * m.burn > 0.0);
    }
}
