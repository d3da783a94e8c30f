//! How long the UGV may need, at worst, to reach a new refuel site, given only what the UAV
//! knows: the UGV's last reported pose and how old that report will be when the UGV acts on the
//! new site.
//!
//! Between the report and the moment the UGV hears of the site (age `a` seconds), it may have
//! moved up to `r = speed * a` metres anywhere and turned up to `turn_rate * a`. From any such
//! pose, the rotate-then-drive time (the one `ugv_time_to_go` model) is at most
//! `rot / turn_rate + (D + r) / speed`, with D the distance from the reported position and
//! `rot = min(pi/2, rot_reported + turn_rate * a + asin(r / D))`: the axis-rotation is
//! 1-Lipschitz in the heading and in the bearing, and the bearing to the site from inside the
//! disk differs by at most asin(r / D). A UGV already within half the rendezvous radius of the
//! site needs nothing.
//!
//! With a declared acceleration the UGV may be moving when it hears of the site, in any
//! direction: reported at speed `u`, it moves at most `u_max = min(speed, |u| + accel age)` by
//! then, and braking takes at most `brake = u_max / accel` seconds, in which it moves and turns
//! no more than in `brake` more seconds of age; from rest it then needs the rotate-then-drive
//! time plus `ramp = speed / accel` to speed up and brake again. So the bound is the one above
//! at age `age + brake`, plus `brake + ramp`: a UGV reported at rest and acting at once needs
//! exactly the ramped time-to-go. A declared response lag (`ugv.lag`) adds to the age (the
//! robot acts on the site that much later) and is in `ramp` twice (the turn and the drive
//! start late).

use crate::geometry::Pose;
use crate::params::{MissionParams, UgvParams};
use crate::ugv_time::ugv_motion;
use nalgebra::Point2;
use std::f64::consts::FRAC_PI_2;

/// s the UGV needs at worst to reach `site`, starting to act `age` seconds after `reported` at
/// `speed` m/s (signed: the speed it last reported; only a declared acceleration uses it).
pub fn ugv_worst_time(
    ugv: &UgvParams,
    (reported, speed): (Pose, f64),
    age: f64,
    site: Point2<f64>,
    near: f64,
) -> f64 {
    // A robot with a response lag acts on the site that much later.
    let age = age.max(0.0) + ugv.lag_s();
    let (brake, ramp) = match ugv.accel {
        Some(a) => ((speed.abs() + a * age).min(ugv.speed) / a, ugv.ramp_s()),
        None => (0.0, ugv.ramp_s()),
    };
    let age = age + brake;
    let r = ugv.speed * age;
    let d = (site - reported.position).norm();
    if d + r <= near {
        return 0.0;
    }
    let bearing_slop = if d > r { (r / d).asin() } else { FRAC_PI_2 };
    let base = ugv_motion(ugv, reported, site).rotation.abs();
    let rot = (base + ugv.turn_rate * age + bearing_slop).min(FRAC_PI_2);
    rot / ugv.turn_rate + (d + r) / ugv.speed + brake + ramp
}

/// s the UGV needs at worst to reach a refuel site `site` as the planner counts it: within half
/// the rendezvous radius it is there already. One rule for the online planner and for the
/// optimum's take-off check, which must refuse exactly what the planner would.
pub fn ugv_worst_time_to_site(
    params: &MissionParams,
    reported: (Pose, f64),
    age: f64,
    site: Point2<f64>,
) -> f64 {
    let near = params.rendezvous_radius / 2.0;
    ugv_worst_time(&params.ugv, reported, age, site, near)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ugv_time::ugv_time_to_go;
    use proptest::prelude::*;

    const UGV: UgvParams = crate::fixtures::PAPER_UGV;

    #[test]
    fn fresh_report_equals_time_to_go() {
        let p = Pose::new(Point2::new(1.0, 2.0), 0.3);
        let s = Point2::new(7.0, -3.0);
        assert!(
            (ugv_worst_time(&UGV, (p, 0.0), 0.0, s, 0.0) - ugv_time_to_go(&UGV, p, s)).abs()
                < 1e-12
        );
        let ramped = UgvParams {
            accel: Some(0.5),
            ..UGV
        };
        let (worst, exact) = (
            ugv_worst_time(&ramped, (p, 0.0), 0.0, s, 0.0),
            ugv_time_to_go(&ramped, p, s),
        );
        assert!((worst - exact).abs() < 1e-12, "{worst} vs {exact}");
    }

    proptest! {
        // Every pose the UGV can reach within `age` needs no more than the bound.
        #[test]
        fn bounds_every_consistent_pose(
            hx in -20.0..20.0f64, hy in -20.0..20.0f64, h in -4.0..4.0f64,
            sx in -20.0..20.0f64, sy in -20.0..20.0f64,
            age in 0.0..2.0f64, frac in 0.0..=1.0f64, dir in -4.0..4.0f64, turn in -1.0..=1.0f64,
        ) {
            let reported = Pose::new(Point2::new(hx, hy), h);
            let moved = frac * UGV.speed * age;
            let actual = Pose::new(
                reported.position + nalgebra::Vector2::new(dir.cos(), dir.sin()) * moved,
                h + turn * UGV.turn_rate * age,
            );
            let site = Point2::new(sx, sy);
            let bound = ugv_worst_time(&UGV, (reported, 0.0), age, site, 0.0);
            prop_assert!(ugv_time_to_go(&UGV, actual, site) <= bound + 1e-9);
        }

        // With an acceleration bound: a UGV reported at speed u moves, by the time it acts, at
        // any speed v it can reach from u in that age, in any direction; it brakes, then drives
        // from rest within the bound.
        #[test]
        fn bounds_a_moving_ugv_that_must_brake(
            hx in -20.0..20.0f64, hy in -20.0..20.0f64, h in -4.0..4.0f64,
            sx in -20.0..20.0f64, sy in -20.0..20.0f64, accel in 0.1..3.0f64,
            age in 0.0..2.0f64, frac in 0.0..=1.0f64, dir in -4.0..4.0f64,
            u in -1.0..=1.0f64, dv in -1.0..=1.0f64,
        ) {
            let ugv = UgvParams { accel: Some(accel), ..UGV };
            let reported = Pose::new(Point2::new(hx, hy), h);
            let u = u * ugv.speed;
            let v = (u + dv * accel * age).clamp(-ugv.speed, ugv.speed);
            let moved = frac * ugv.speed * age;
            let at = Pose::new(
                reported.position + nalgebra::Vector2::new(dir.cos(), dir.sin()) * moved,
                h,
            );
            // Braking from speed v along its axis: |v| / accel s, v^2 / 2 accel m.
            let stop = Pose::new(at.position + at.forward() * (v * v.abs() / (2.0 * accel)), h);
            let site = Point2::new(sx, sy);
            let actual = v.abs() / accel + ugv_time_to_go(&ugv, stop, site);
            let bound = ugv_worst_time(&ugv, (reported, u), age, site, 0.0);
            prop_assert!(actual <= bound + 1e-9, "{actual} > {bound}");
        }
    }
}
