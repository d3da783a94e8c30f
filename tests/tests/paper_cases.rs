//! One small mission per case of the paper's Section II-B, each forcing its case with fixed
//! processing costs and asserting the events that show it; every log also passes the checker.

use launch::check::check_log;
use launch::engine::run_mission;
use planner_core::online::SiteReason;
use planner_core::{AbandonRule, MissionParams, Point2, UavParams, UgvParams};
use protocol::{Event, LogLine};
use world_sim::{Area, MissionStatus, ProcessingModel, Scenario, SimParams, Summary, VecSink};

struct Flown {
    summary: Summary,
    log: Vec<LogLine>,
}

impl Flown {
    fn kinds(&self) -> Vec<&'static str> {
        self.log
            .iter()
            .map(|l| l.event.kind())
            .filter(|k| *k != "uav" && *k != "ugv")
            .collect()
    }

    /// Index of the first line matching `f` at or after `from`.
    fn find(&self, from: usize, f: impl Fn(&Event) -> bool) -> Option<usize> {
        (from..self.log.len()).find(|&i| f(&self.log[i].event))
    }

    fn count(&self, f: impl Fn(&Event) -> bool) -> usize {
        self.log.iter().filter(|l| f(&l.event)).count()
    }
}

fn mission(targets: &[(f64, f64)], costs: &[f64], ugv_speed: f64, rule: AbandonRule) -> Flown {
    let scenario = Scenario {
        name: "case".into(),
        seed: 1,
        area: Area {
            width: 50.0,
            height: 50.0,
        },
        params: MissionParams {
            depot: Point2::new(25.0, 25.0),
            targets: targets.iter().map(|&(x, y)| Point2::new(x, y)).collect(),
            uav: UavParams {
                speed: 2.0,
                fuel_capacity: 50.0,
                fuel_per_metre: 1.0,
                refuel_time: 10.0,
                reserve: 0.0,
            },
            ugv: UgvParams::instant(ugv_speed, 0.4, 0.0),
            rendezvous_radius: 0.5,
            on_abandon: rule,
            comms: Default::default(),
            planner: Default::default(),
        },
        processing: ProcessingModel::Fixed {
            values: costs.to_vec(),
        },
        sim: SimParams {
            dt: 0.05,
            max_time: 3600.0,
        },
        faults: Default::default(),
    };
    let mut sink = VecSink::default();
    let summary = run_mission(&scenario, &mut sink).expect("plannable");
    let log: Vec<LogLine> = sink
        .0
        .into_iter()
        .map(|(t, event)| LogLine { t, event })
        .collect();
    let report = check_log(&log);
    assert!(report.ok(), "checker: {:?}", report.violations);
    assert_eq!(summary.fuel_depletions, 0);
    Flown { summary, log }
}

fn is_backtrack(e: &Event) -> bool {
    matches!(e, Event::SiteUpdate { reason, .. } if *reason == SiteReason::Backtrack)
}

#[test]
fn case1_slack_absorbs_processing() {
    let f = mission(&[(30.0, 25.0)], &[2.0], 1.0, AbandonRule::Restart);
    assert_eq!(f.summary.status, MissionStatus::Completed);
    assert_eq!(f.count(is_backtrack), 0, "{:?}", f.kinds());
    assert_eq!(f.count(|e| matches!(e, Event::TargetDeferred { .. })), 0);
    assert_eq!(f.summary.rendezvous, 0);
}

#[test]
fn case2_site_backtracks_and_every_target_is_still_processed() {
    // Slack 23.8 m, costs 25 in all: the site moves back a little, within the UGV's reach.
    let f = mission(
        &[(35.0, 25.0), (35.0, 30.0)],
        &[12.5, 12.5],
        1.0,
        AbandonRule::Restart,
    );
    assert_eq!(f.summary.status, MissionStatus::Completed);
    assert!(f.count(is_backtrack) > 0, "{:?}", f.kinds());
    assert_eq!(
        f.count(|e| matches!(e, Event::TargetDeferred { .. })),
        0,
        "{:?}",
        f.kinds()
    );
    assert_eq!(
        f.count(|e| matches!(e, Event::ProcessingAbandoned { .. })),
        0
    );
    // Both processed within P_1, before its (moved) rendezvous.
    let r = f
        .find(0, |e| matches!(e, Event::RefuelStart { .. }))
        .expect("P_1's rendezvous");
    assert_eq!(
        f.log[..r]
            .iter()
            .filter(|l| matches!(l.event, Event::ProcessingDone { .. }))
            .count(),
        2
    );
}

#[test]
fn case3_backtracking_skips_a_target_into_the_next_segment() {
    let f = mission(
        &[(30.0, 25.0), (30.0, 35.0), (20.0, 35.0)],
        &[30.0, 2.0, 2.0],
        1.0,
        AbandonRule::Restart,
    );
    assert_eq!(f.summary.status, MissionStatus::Completed);
    let b = f.find(0, is_backtrack).expect("a backtrack");
    let d = f
        .find(b, |e| {
            matches!(
                e,
                Event::TargetDeferred {
                    from_segment: 1,
                    to_segment: 2,
                    ..
                }
            )
        })
        .expect("a deferral");
    let Event::TargetDeferred { target, .. } = f.log[d].event.clone() else {
        unreachable!()
    };
    // The deferred target is processed later, after a refuel.
    let r = f
        .find(d, |e| matches!(e, Event::RefuelStart { .. }))
        .expect("a refuel");
    assert!(
        f.find(
            r,
            |e| matches!(e, Event::ProcessingDone { target: t, .. } if *t == target)
        )
        .is_some()
    );
}

#[test]
fn case4_abandon_rendezvous_and_retry() {
    // A UGV at 0.3 m/s cannot follow the site back, so the UAV abandons the target.
    let f = mission(&[(45.0, 25.0)], &[45.0], 0.3, AbandonRule::Restart);
    assert_eq!(
        f.summary.status,
        MissionStatus::Completed,
        "{:?}",
        f.summary
    );
    let a = f
        .find(0, |e| matches!(e, Event::ProcessingAbandoned { target: 0 }))
        .expect("an abandonment");
    let r = f
        .find(a, |e| matches!(e, Event::RefuelStart { .. }))
        .expect("a rendezvous after it");
    // It lands at the site in force when it abandoned.
    let site = f.log[..a]
        .iter()
        .rev()
        .find_map(|l| match &l.event {
            Event::SiteUpdate { x, y, .. } => Some((*x, *y)),
            _ => None,
        })
        .expect("a site");
    let Event::RefuelStart { x, y } = f.log[r].event else {
        unreachable!()
    };
    assert!(
        (x - site.0).abs() < 1e-6 && (y - site.1).abs() < 1e-6,
        "landed at ({x}, {y}), site {site:?}"
    );
    assert!(
        f.find(r, |e| matches!(e, Event::ProcessingDone { target: 0, .. }))
            .is_some()
    );
}

#[test]
fn case5_the_next_segment_is_cut_back_when_deferred_targets_overfill_it() {
    // Phase 1: P_1 = [1, 0] with 6.1 m of slack, P_2 = [4, 2, 3, 5] with 0.26 m. Target 1 costs
    // 16, so P_1's site backtracks past target 0 (Case 3); P_2 then starts with target 0 in
    // front and no longer fits a tank, so its site moves back and pushes target 5 on (Case 5).
    let f = mission(
        &[
            (9.0, 20.0),
            (17.0, 41.0),
            (27.0, 8.0),
            (21.0, 15.0),
            (8.0, 6.0),
            (23.0, 18.0),
        ],
        &[2.0, 16.0, 2.0, 2.0, 2.0, 2.0],
        1.0,
        AbandonRule::Restart,
    );
    assert_eq!(
        f.summary.status,
        MissionStatus::Completed,
        "{:?}",
        f.kinds()
    );
    let d = f
        .find(0, |e| {
            matches!(
                e,
                Event::TargetDeferred {
                    target: 0,
                    from_segment: 1,
                    to_segment: 2
                }
            )
        })
        .expect("Case 3 in P_1");
    let r = f
        .find(d, |e| matches!(e, Event::RefuelDone))
        .expect("P_1 ends");
    let c = f
        .find(r, |e| matches!(e, Event::SiteUpdate { .. }))
        .expect("P_2's site");
    assert!(
        matches!(&f.log[c].event, Event::SiteUpdate { segment: 2, reason, .. } if *reason == SiteReason::Case5),
        "{:?}",
        f.log[c].event
    );
    assert!(f.log[r..c].iter().any(|l| matches!(
        l.event,
        Event::TargetDeferred {
            from_segment: 2,
            to_segment: 3,
            ..
        }
    )));
    assert_eq!(
        f.count(|e| matches!(e, Event::ProcessingAbandoned { .. })),
        0
    );
}

#[test]
fn a_target_beyond_one_tank_is_declared_unserviceable_under_restart() {
    let f = mission(
        &[(30.0, 25.0), (20.0, 25.0)],
        &[60.0, 1.0],
        1.0,
        AbandonRule::Restart,
    );
    assert_eq!(f.summary.status, MissionStatus::Partial, "{:?}", f.kinds());
    assert_eq!(f.summary.unserviceable, 1);
    assert_eq!(f.summary.processed, 1);
    assert_eq!(
        f.count(|e| matches!(e, Event::TargetUnserviceable { target: 0, .. })),
        1
    );
}

#[test]
fn under_resume_a_costly_target_finishes_across_visits() {
    let f = mission(&[(30.0, 25.0)], &[70.0], 1.0, AbandonRule::Resume);
    assert_eq!(
        f.summary.status,
        MissionStatus::Completed,
        "{:?}",
        f.kinds()
    );
    assert!(f.summary.abandoned >= 1);
    assert_eq!(
        f.count(|e| matches!(e, Event::TargetUnserviceable { .. })),
        0
    );
}
