//! Which segments the online planner lets a UAV take off on: at every take-off its Case 5 moves
//! a site back unless both vehicles reach it by its own worst-case bounds. Those bounds are
//! stricter than the paper's hop limit (the UGV's time-to-go within the UAV's endurance) and
//! than the times the optimum counts: the UGV must reach the site itself (not only the
//! rendezvous radius around it), from a report a few ticks old, and the UAV's reach is a tank
//! less the tick it is about to fly. A segment that fails them is one the planner would cut
//! short at take-off, so the optimum never chooses it and `tether`'s cuts never plan it.

use crate::geometry::Pose;
use crate::params::MissionParams;
use crate::ticks::TickModel;
use crate::ugv_bound::ugv_worst_time_to_site;
use nalgebra::{Point2, Vector2};
use std::f64::consts::FRAC_PI_2;

/// Ticks from a take-off until the UGV acts on the site published with it: the planner decides
/// a tick ahead, and the UGV hears of the site on the next tick.
pub(crate) const ACT_TICKS: u64 = 2;

/// The online planner's take-off check, for a UAV on a full tank.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TakeOff<'a> {
    params: &'a MissionParams,
    ticks: TickModel,
    /// Airborne ticks a full tank allows after the take-off tick.
    budget: i64,
    /// Ticks a new site may take to reach the UGV (the radio's declared bound).
    late: i64,
    /// s between the UGV's report and the moment it acts on a site published at take-off:
    /// the tick ahead, the report's own tick, and the radio's bound both ways.
    age_s: f64,
}

impl<'a> TakeOff<'a> {
    pub fn new(params: &'a MissionParams, dt: f64) -> Self {
        let ticks = TickModel::new(&params.uav, dt);
        let late = ticks.covering(params.comms.max_delay);
        Self {
            params,
            ticks,
            budget: ticks.reach(params.uav.fuel_capacity),
            late,
            age_s: (ACT_TICKS as i64 + 2 * late) as f64 * dt,
        }
    }

    /// Whether the UAV's reach allows a site `flight_ticks` of flight away (processing aside:
    /// the planner does not know it yet).
    pub fn uav_allows(&self, flight_ticks: u64) -> bool {
        flight_ticks.saturating_sub(1) as i64 <= self.budget
    }

    /// Whether the UGV, at `from` with heading `heading` (rad, uncertain by `slop` rad),
    /// reaches a site at `to` by the planner's bound. It stands on `from`, or when `held` up
    /// to a rendezvous radius short of it along its axis, where the landing UAV stopped it
    /// (driving forward or in reverse): each of those positions is checked, at the ends and
    /// halfway, and the slop turns both the heading and that axis.
    pub fn ugv_allows(
        &self,
        from: Point2<f64>,
        heading: f64,
        held: bool,
        slop: f64,
        to: Point2<f64>,
    ) -> bool {
        let r = self.params.rendezvous_radius;
        let ugv = &self.params.ugv;
        let tilt = slop / ugv.turn_rate + if held { r * slop / ugv.speed } else { 0.0 };
        // At most a quarter turn and the whole drive: most segments are far within it.
        let ramp = ugv.ramp_s();
        let roomy = FRAC_PI_2 / ugv.turn_rate
            + ((to - from).norm() + r + ugv.speed * (self.age_s + ramp)) / ugv.speed
            + 2.0 * ramp
            + tilt;
        if self.late + self.ticks.covering(roomy) <= self.budget {
            return true;
        }
        let axis = Vector2::new(heading.cos(), heading.sin()) * r;
        let around = [
            from,
            from - axis,
            from + axis,
            from - axis / 2.0,
            from + axis / 2.0,
        ];
        let starts = if held { &around[..] } else { &around[..1] };
        starts.iter().all(|&p| {
            let at = Pose::new(p, heading);
            // At a take-off the UGV stands under the UAV: at rest.
            let worst = ugv_worst_time_to_site(self.params, (at, 0.0), self.age_s, to);
            self.late + self.ticks.covering(worst + tilt) <= self.budget
        })
    }

    /// rad the UGV's heading on arrival at `to` may differ from the one counted from `from`,
    /// when it set off from anywhere within a rendezvous radius of `from` (`held`).
    pub fn heading_slop(&self, from: Point2<f64>, held: bool, to: Point2<f64>) -> f64 {
        let d = (to - from).norm();
        let r = self.params.rendezvous_radius;
        match held {
            false => 0.0,
            true if d > r => (r / d).asin(),
            true => FRAC_PI_2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_like;

    #[test]
    fn a_held_ugv_and_an_uncertain_heading_need_more_room() {
        let mut p = paper_like(vec![Point2::new(30.0, 25.0)]);
        p.ugv.speed = 0.4;
        let t = TakeOff::new(&p, 0.1);
        let from = Point2::new(0.0, 0.0);
        // The furthest site straight ahead that a UGV standing on `from` reaches.
        let reach = |held: bool, slop: f64| {
            (0..4000)
                .map(|i| i as f64 * 0.01)
                .take_while(|&x| t.ugv_allows(from, 0.0, held, slop, Point2::new(x, 0.0)))
                .last()
                .unwrap()
        };
        let (free, held, turned) = (reach(false, 0.0), reach(true, 0.0), reach(false, 0.2));
        // A tank leaves 24.8 s after the take-off tick: under 10 m at 0.4 m/s, less the drift
        // and turn the report's age allows.
        assert!(free > 9.5 && free < 9.96, "{free}");
        assert!(held < free - 0.4, "held {held}, free {free}");
        assert!(turned < free - 0.15, "turned {turned}, free {free}");
        assert!(t.uav_allows(249) && !t.uav_allows(250));
    }
}
