//! Property test over random missions: 1-100 targets, fuel capacity 50-500, UGV/UAV speed ratio
//! 0.2-1.0, processing costs from 0 up to a large share of the tank, restart and resume, several
//! tick lengths, with and without a fuel reserve. Every mission's log passes `tether check`'s rules and no mission runs dry.

use launch::check::check_log;
use launch::engine::run_mission;
use planner_core::{AbandonRule, MissionParams, Point2, UavParams, UgvParams};
use proptest::prelude::*;
use protocol::LogLine;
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
                        ugv: UgvParams {
                            speed: ratio * speed,
                            turn_rate: turn,
                            heading,
                        },
                        rendezvous_radius: 0.5,
                        on_abandon: if resume {
                            AbandonRule::Resume
                        } else {
                            AbandonRule::Restart
                        },
                    },
                    processing: ProcessingModel::Fixed { values },
                    sim: SimParams {
                        dt,
                        max_time: 2.0e5,
                    },
                })
            },
        )
}

fn fly(case: &Case) -> Result<(), TestCaseError> {
    let mut sink = VecSink::default();
    let summary = match run_mission(&case.0, &mut sink) {
        Ok(s) => s,
        // Phase 1 can refuse a mission whose UGV cannot turn within one endurance; that is an
        // input error reported as such, not a flight.
        Err(
            planner_core::PlanError::Infeasible { .. }
            | planner_core::PlanError::TooSlowToTurn { .. },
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
    let lines: Vec<LogLine> = sink
        .0
        .into_iter()
        .map(|(t, event)| LogLine { t, event })
        .collect();
    let report = check_log(&lines);
    prop_assert!(report.ok(), "{:?}\n{:?}", report.violations, summary);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7E7E), ..ProptestConfig::default() })]

    #[test]
    fn random_missions_pass_the_checker_with_no_depletion(case in scenario()) {
        fly(&case)?;
    }
}
