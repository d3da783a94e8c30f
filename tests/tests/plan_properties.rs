//! Property test: on random missions (uniform and clustered targets, 1-200 of them, varied
//! fuel capacity, UGV/UAV speed ratio 0.2-1.0, varied turn rates) every Phase 1 plan exists and
//! passes the independent validator.

use planner_core::{
    MissionParams, Point2, SegmentOptions, UavParams, UgvParams, plan_mission, validate_plan,
};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_2;

#[derive(Debug, Clone)]
struct Case {
    params: MissionParams,
    seed: u64,
}

fn targets(n: usize, side: f64, clusters: usize, raw: Vec<(f64, f64, usize)>) -> Vec<Point2<f64>> {
    let centres: Vec<Point2<f64>> = raw
        .iter()
        .take(clusters.max(1))
        .map(|&(x, y, _)| Point2::new(x * side, y * side))
        .collect();
    raw.iter()
        .take(n)
        .map(|&(x, y, k)| {
            if clusters == 0 {
                Point2::new(x * side, y * side)
            } else {
                // Tight clusters: within 5% of the side around a centre, clamped to the area.
                let c = centres[k % centres.len()];
                let p = Point2::new(c.x + (x - 0.5) * 0.1 * side, c.y + (y - 0.5) * 0.1 * side);
                Point2::new(p.x.clamp(0.0, side), p.y.clamp(0.0, side))
            }
        })
        .collect()
}

fn case() -> impl Strategy<Value = Case> {
    (
        1usize..=200,
        prop_oneof![Just(0usize), 1usize..6],
        prop::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0usize..1000), 200),
        (
            20.0..500.0f64,
            0.5..3.0f64,
            1.0..8.0f64,
            0.2..=1.0f64,
            0.1..2.0f64,
        ),
        (30.0..300.0f64, -3.0..3.0f64, any::<u64>()),
    )
        .prop_filter_map(
            "a UGV that cannot make a quarter turn within the UAV's endurance has no plan",
            |(
                n,
                clusters,
                raw,
                (capacity, fpm, uav_speed, ratio, turn_rate),
                (side, heading, seed),
            )| {
                let uav = UavParams {
                    speed: uav_speed,
                    fuel_capacity: capacity,
                    fuel_per_metre: fpm,
                    refuel_time: 10.0,
                    reserve: 0.0,
                };
                // A plan always exists when the UGV can turn a quarter and creep one candidate
                // spacing (1/64 of its reach) within the endurance.
                if uav.endurance_s() < 1.1 * FRAC_PI_2 / turn_rate {
                    return None;
                }
                let params = MissionParams {
                    depot: Point2::new(side / 2.0, side / 2.0),
                    targets: targets(n, side, clusters, raw),
                    uav,
                    ugv: UgvParams::instant(ratio * uav_speed, turn_rate, heading),
                    rendezvous_radius: 0.5,
                    on_abandon: planner_core::AbandonRule::Restart,
                    comms: Default::default(),
                    planner: Default::default(),
                };
                Some(Case { params, seed })
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7E7E), ..ProptestConfig::default() })]

    #[test]
    fn every_plan_passes_the_validator(c in case()) {
        let plan = plan_mission(&c.params, SegmentOptions { seed: c.seed, tsp_kicks: None });
        let plan = match plan {
            Ok(p) => p,
            Err(e) => return Err(TestCaseError::fail(format!("no plan: {e}"))),
        };
        if let Err(v) = validate_plan(&c.params, &plan) {
            return Err(TestCaseError::fail(format!("{v:?}")));
        }
        let range = c.params.uav.range_m();
        for s in &plan.segments {
            prop_assert!(s.length <= range * (1.0 + 1e-9));
            prop_assert!(s.ugv_time <= c.params.uav.endurance_s() * (1.0 + 1e-9));
        }
        // Fewest stops can never beat the UAV-range lower bound.
        let lower = (plan.tour_length / range - 1e-9).ceil().max(1.0) as usize;
        prop_assert!(plan.segments.len() >= lower);
    }
}
