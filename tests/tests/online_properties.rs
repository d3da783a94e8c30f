//! Property test over random missions: 1-100 targets, fuel capacity 50-500, UGV/UAV speed ratio
//! 0.2-1.0, processing costs from 0 up to a large share of the tank, restart and resume, several
//! tick lengths, with and without a fuel reserve. Every mission's log passes `tether check`'s
//! rules and no mission runs dry — also when the radio is late, lossy, doubling and reordering,
//! as long as the faults stay within the declared bound the planner plans with — and the same
//! for every policy that replans (reserve, clairvoyant, tether), with priors right or wrong, and
//! with a UGV that speeds up and brakes at a declared acceleration.

use launch::check::check_events;
use launch::engine::run_mission;
use planner_core::{
    AbandonRule, CommsParams, MissionParams, PlannerParams, Point2, Policy, UavParams, UgvParams,
};
use proptest::prelude::*;
use protocol::faults::{FaultProfile, Link, Outage};
use world_sim::{Area, ProcessingModel, Scenario, SimParams, VecSink};

#[derive(Debug, Clone)]
struct Case(Scenario);

fn scenario() -> impl Strategy<Value = Case> {
    (
        (1usize..=100, 20.0..120.0f64, any::<u64>()),
        (
            50.0..=500.0f64,
            1.0..5.0f64,
            0.2..=1.0f64,
            0.3..1.5f64,
            -3.0..3.0f64,
        ),
        (
            0.0..0.7f64,
            prop::bool::ANY,
            prop::sample::select(vec![0.05, 0.1, 0.25]),
            prop_oneof![Just(0.0), 0.0..0.2f64],
        ),
        prop::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64), 100),
    )
        .prop_map(
            |(
                (n, side, seed),
                (capacity, speed, ratio, turn, heading),
                (share, resume, dt, reserve),
                raw,
            )| {
                let targets: Vec<Point2<f64>> = raw[..n]
                    .iter()
                    .map(|&(x, y, _)| Point2::new(x * side, y * side))
                    .collect();
                // Costs from 0 up to `share` of the tank; some beyond what a tank gives.
                let values = raw[..n]
                    .iter()
                    .map(|&(_, _, c)| c * c * share * capacity * 1.3)
                    .collect();
                Case(Scenario {
                    name: "prop".into(),
                    seed,
                    area: Area {
                        width: side,
                        height: side,
                    },
                    params: MissionParams {
                        depot: Point2::new(side / 2.0, side / 2.0),
                        targets,
                        uav: UavParams {
                            speed,
                            fuel_capacity: capacity,
                            fuel_per_metre: 1.0,
                            refuel_time: 5.0,
                            reserve: reserve * capacity,
                        },
                        ugv: UgvParams::instant(ratio * speed, turn, heading),
                        rendezvous_radius: 0.5,
                        on_abandon: if resume {
                            AbandonRule::Resume
                        } else {
                            AbandonRule::Restart
                        },
                        comms: Default::default(),
                        planner: Default::default(),
                    },
                    processing: ProcessingModel::Fixed { values },
                    sim: SimParams {
                        dt,
                        max_time: 2.0e5,
                    },
                    faults: FaultProfile::default(),
                })
            },
        )
}

fn fly(case: &Case) -> Result<(), TestCaseError> {
    let mut sink = VecSink::default();
    let summary = match run_mission(&case.0, &mut sink) {
        Ok(s) => s,
        // Phase 1 can refuse a mission whose UGV cannot turn within one endurance (or, slow to
        // speed up, reach any first site); that is an input error reported as such, not a flight.
        Err(
            planner_core::PlanError::Infeasible { .. }
            | planner_core::PlanError::TooSlowToTurn { .. }
            | planner_core::PlanError::NoFirstSite { .. },
        ) => {
            return Err(TestCaseError::reject(
                "the UGV cannot turn within an endurance",
            ));
        }
        Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
    };
    prop_assert_eq!(summary.fuel_depletions, 0, "{:?}", summary);
    prop_assert!(
        summary.status != world_sim::MissionStatus::Failed,
        "{:?}",
        summary
    );
    let report = check_events(sink.0);
    prop_assert!(report.ok(), "{:?}\n{:?}", report.violations, summary);
    Ok(())
}

/// A mission of [`scenario`] over a radio with a declared bound, and faults within it: the
/// bound's time is split at random between delay, reordering, bursts of drops and an outage.
fn faulty() -> impl Strategy<Value = Case> {
    (
        scenario(),
        (0.05..2.0f64, 0.05..0.5f64),
        (0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64),
        (
            0.0..0.5f64,
            0.0..0.3f64,
            0.0..0.3f64,
            any::<u64>(),
            0.0..300.0f64,
        ),
    )
        .prop_map(
            |(Case(mut s), (max_delay, resend), (a, b, c, d), (drop, dup, reorder, seed, at))| {
                let dt = s.sim.dt;
                let comms = CommsParams {
                    max_delay,
                    resend_period: resend,
                };
                // Shares of the bound in whole ticks, so the rounding cannot push it over.
                let ticks = (max_delay / dt).floor();
                let total = a + b + c + d + 1e-9;
                let share = |x: f64| ((x / total) * ticks).floor() * dt;
                let resend_ticks = (resend / dt).ceil().max(1.0);
                let burst = (share(c) / dt / resend_ticks).floor() as u32;
                let outage = (share(d) / dt - resend_ticks).floor().max(0.0) * dt;
                s.params.comms = comms;
                s.faults = FaultProfile {
                    links: vec![Link::UavToUgv, Link::UgvToUav],
                    delay_min: 0.0,
                    delay_max: share(a),
                    drop: if burst > 0 { drop } else { 0.0 },
                    burst: Some(burst),
                    duplicate: dup,
                    reorder: if share(b) > 0.0 { reorder } else { 0.0 },
                    reorder_delay: share(b),
                    outages: if outage > 0.0 {
                        vec![Outage {
                            link: if seed % 2 == 0 {
                                Link::UavToUgv
                            } else {
                                Link::UgvToUav
                            },
                            from: at,
                            to: at + outage,
                        }]
                    } else {
                        Vec::new()
                    },
                    seed: Some(seed),
                };
                Case(s)
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0xFA17), ..ProptestConfig::default() })]

    #[test]
    fn faults_within_the_bound_never_cost_a_mission(case in faulty()) {
        let (s, dt) = (&case.0, case.0.sim.dt);
        prop_assert!(s.faults.within_bound(&s.params.comms, dt), "{:?}", s.faults);
        fly(&case)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7E7E), ..ProptestConfig::default() })]

    #[test]
    fn random_missions_pass_the_checker_with_no_depletion(case in scenario()) {
        fly(&case)?;
    }
}

/// A mission of `base` flown by a replanning policy other than `paper`, with declared priors
/// from a tenth to three times the costs' true mean (or none), and `tether` moving its site on
/// (`tether_extend`, with any `tether_patience` and `tether_lookahead`) and back early
/// (`tether_shorten`) or not.
fn with_policy(base: impl Strategy<Value = Case>) -> impl Strategy<Value = Case> {
    let knob = |hi: f64| prop_oneof![Just(None), Just(Some(0.0)), (0.0..hi).prop_map(Some)];
    (
        base,
        prop::sample::select(vec![Policy::Reserve, Policy::Clairvoyant, Policy::Tether]),
        prop_oneof![Just(None), (0.1..3.0f64).prop_map(Some)],
        (knob(3.0), knob(3.0), knob(30.0), knob(30.0)),
    )
        .prop_map(
            |(Case(mut s), policy, bias, (extend, shorten, patience, lookahead))| {
                let costs = s.draw_costs();
                let mean = costs.iter().sum::<f64>() / costs.len().max(1) as f64;
                let expected = bias.map(|b| b * mean);
                s.params.planner = PlannerParams {
                    policy,
                    expected_cost: expected,
                    reserve_per_target: Some(bias.unwrap_or(1.0) * mean * 1.7),
                    tether_extend: extend,
                    tether_shorten: shorten,
                    tether_patience: patience,
                    tether_lookahead: lookahead,
                    ..PlannerParams::default()
                };
                Case(s)
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 900, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x9011), ..ProptestConfig::default() })]

    #[test]
    fn every_replanning_policy_passes_the_checker_with_no_depletion(case in with_policy(scenario())) {
        fly(&case)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x9012), ..ProptestConfig::default() })]

    #[test]
    fn every_replanning_policy_survives_faults_within_the_bound(case in with_policy(faulty())) {
        fly(&case)?;
    }
}

/// A mission of `base` whose UGV speeds up and brakes at a declared `ugv.accel`, flown by any
/// policy: the planner's bounds count the ramps, the controller keeps within them, and no
/// mission runs dry. The ramp (`speed / accel`) is drawn from 0.5 % to a quarter of the UAV's
/// endurance, as real robots have it (a Scout 2.0 at 1 m/s and 0.5 m/s² ramps in 2 s of the
/// paper's 25 s); a longer one leaves missions the planner refuses or aborts, not flights.
fn with_accel(base: impl Strategy<Value = Case>) -> impl Strategy<Value = Case> {
    (base, 0.005..0.25f64).prop_map(|(Case(mut s), share)| {
        let ramp = share * s.params.uav.endurance_s();
        s.params.ugv.accel = Some(s.params.ugv.speed / ramp);
        Case(s)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0xACCE), ..ProptestConfig::default() })]

    #[test]
    fn a_ugv_with_an_acceleration_bound_never_leaves_the_uav_dry(case in with_accel(prop_oneof![scenario(), with_policy(scenario())])) {
        fly(&case)?;
    }
}
