//! The radio rules of the planner, driven tick by tick without a world: acknowledgements, the
//! fallback when they never come, the learned delays, and the take-off hold.

use super::*;
use crate::fixtures::paper_like;
use crate::segment::{SegmentOptions, plan_mission};

const DT: f64 = 0.05;

fn planner(max_delay: f64) -> OnlinePlanner {
    let (params, plan) = planned(max_delay);
    OnlinePlanner::new(params, plan, DT)
}

fn planned(max_delay: f64) -> (MissionParams, Plan) {
    let mut params = paper_like(vec![
        Point2::new(5.0, 40.0),
        Point2::new(12.0, 8.0),
        Point2::new(40.0, 12.0),
    ]);
    params.comms.max_delay = max_delay;
    params.comms.resend_period = 0.2;
    let plan = plan_mission(&params, SegmentOptions::default()).expect("plannable");
    (params, plan)
}

fn view(tick: u64, at: Point2<f64>, fuel: f64, landed: bool) -> UavView {
    UavView {
        tick,
        position: at,
        fuel,
        landed,
        refuelled: landed,
        processing_done: None,
    }
}

fn report(tick: u64, at: Point2<f64>, site_seq: u64, goal: Option<Point2<f64>>) -> UgvReport {
    UgvReport {
        tick,
        pose: Pose::new(at, 0.0),
        speed: 0.0,
        site_seq,
        goal,
    }
}

/// Flies the first `ticks` ticks from the depot; the UGV reports every tick from the depot,
/// acknowledging `ack(tick)`.
fn fly(p: &mut OnlinePlanner, ticks: u64, ack: impl Fn(u64) -> u64) -> Vec<PlannerEvent> {
    let depot = Point2::new(25.0, 25.0);
    let mut at = depot;
    let mut fuel = 50.0;
    let mut all = Vec::new();
    for n in 0..ticks {
        if n > 0 {
            p.observe_ugv(report(n - 1, depot, ack(n - 1), None));
        }
        let mut events = Vec::new();
        let d = p.decide(&view(n, at, fuel, n == 0), &mut events);
        all.extend(events);
        if let UavAction::Fly { to } = d.action {
            let step = to - at;
            let len = step.norm();
            at = if len <= 2.0 * DT {
                to
            } else {
                at + step * (2.0 * DT / len)
            };
        }
        fuel -= 2.0 * DT;
    }
    all
}

fn fallbacks(events: &[PlannerEvent]) -> Vec<Point2<f64>> {
    events
        .iter()
        .filter_map(|e| match e {
            PlannerEvent::SiteUpdate {
                site,
                reason: SiteReason::Fallback,
                ..
            } => Some(*site),
            _ => None,
        })
        .collect()
}

#[test]
fn an_acknowledged_site_never_falls_back() {
    let mut p = planner(0.5);
    let events = fly(&mut p, 200, |n| if n >= 1 { 1 } else { 0 });
    assert!(fallbacks(&events).is_empty());
    assert!(p.acked());
}

#[test]
fn a_site_never_acknowledged_falls_back_to_the_ugv_after_the_deadline() {
    let mut p = planner(0.5);
    // 0.5 s = 10 ticks; deadline: published at 0, + 4 (re-send) + 10 + 10 + 2.
    let early = fly(&mut p, 26, |_| 0);
    assert!(fallbacks(&early).is_empty(), "not before the deadline");
    let mut p = planner(0.5);
    let events = fly(&mut p, 200, |_| 0);
    let f = fallbacks(&events);
    assert_eq!(f.len(), 1, "once, then it heads there: {events:?}");
    assert!(
        (f[0] - Point2::new(25.0, 25.0)).norm() < 1e-9,
        "the UGV's own spot"
    );
}

#[test]
fn late_acknowledgements_teach_the_planner_the_link_delay() {
    let mut p = planner(0.0);
    assert_eq!(p.link.site_ticks(), 0);
    // The UGV reports the first site 30 ticks after it was published.
    fly(&mut p, 60, |n| if n >= 31 { 1 } else { 0 });
    assert_eq!(p.link.site_ticks(), 30);
    assert_eq!(p.link.status_ticks, 0);
}

#[test]
fn no_take_off_while_the_reports_are_stale() {
    let mut p = planner(0.0);
    let depot = Point2::new(25.0, 25.0);
    let mut events = Vec::new();
    // The last report is from tick 0; at tick 5 it is older than the bound allows.
    let d = p.decide(&view(5, depot, 50.0, true), &mut events);
    assert_eq!(d.action, UavAction::Land);
    assert!(events.is_empty());
    p.observe_ugv(report(4, depot, 0, None));
    let d = p.decide(&view(5, depot, 50.0, true), &mut events);
    assert!(matches!(d.action, UavAction::Fly { .. }), "{d:?}");
}

/// Processes at the first target until the tank runs low, reporting from the depot; returns
/// the events and whether the planner ever stopped processing.
fn process_until_low(policy: Policy) -> (Vec<PlannerEvent>, bool) {
    let mut params = paper_like(vec![Point2::new(25.0, 35.0), Point2::new(25.0, 45.0)]);
    params.planner.policy = policy;
    let plan = plan_mission(&params, SegmentOptions::default()).expect("plannable");
    let mut p = OnlinePlanner::new(params, plan, DT);
    let depot = Point2::new(25.0, 25.0);
    let mut events = Vec::new();
    let mut fuel = 50.0;
    let mut at = depot;
    let mut stopped = false;
    for n in 0..400u64 {
        if n > 0 {
            p.observe_ugv(report(n - 1, depot, p.site().seq, None));
        }
        let d = p.decide(&view(n, at, fuel, n == 0), &mut events);
        match d.action {
            UavAction::Fly { to } => {
                let step = to - at;
                at = if step.norm() <= 2.0 * DT {
                    to
                } else {
                    at + step * (2.0 * DT / step.norm())
                };
                if n > 0 && at != to && (to - Point2::new(25.0, 35.0)).norm() > 1e-9 {
                    stopped = true;
                }
            }
            UavAction::Process { .. } => {}
            UavAction::Land => stopped = true,
        }
        if n > 0 {
            fuel -= 2.0 * DT;
        }
        if fuel <= 2.0 * DT {
            break;
        }
    }
    (events, stopped)
}

#[test]
fn offline_never_replans_and_paper_does() {
    let (events, stopped) = process_until_low(Policy::Offline);
    assert!(!stopped, "offline stopped processing");
    assert!(!events.iter().any(|e| matches!(
        e,
        PlannerEvent::SiteUpdate {
            reason: SiteReason::Backtrack | SiteReason::Case5,
            ..
        } | PlannerEvent::TargetDeferred { .. }
    )));
    let (events, stopped) = process_until_low(Policy::Paper);
    assert!(stopped);
    assert!(events.iter().any(|e| matches!(
        e,
        PlannerEvent::SiteUpdate {
            reason: SiteReason::Backtrack,
            ..
        }
    )));
}

#[test]
fn a_delay_that_leaves_the_first_take_off_no_site_is_refused_up_front() {
    // The paper UAV's 25 s tank: 9 s of delay leaves sites; 20 s passes the quarter-turn rule
    // yet leaves none, and the planner itself would abort at its first take-off.
    for (max_delay, flies) in [(0.0, true), (9.0, true), (20.0, false)] {
        let (params, plan) = planned(max_delay);
        assert!(check_online(&params, DT).is_ok(), "{max_delay}");
        let checked = check_first_take_off(&params, &plan, DT);
        let mut p = planner(max_delay);
        let mut events = Vec::new();
        let full = params.uav.fuel_capacity;
        p.decide(&view(0, params.depot, full, true), &mut events);
        let aborted = events
            .iter()
            .any(|e| matches!(e, PlannerEvent::Abort { .. }));
        assert_eq!(checked.is_ok(), flies, "{max_delay}: {checked:?}");
        assert_eq!(aborted, !flies, "the check is the planner's own decision");
        if let Err(e) = checked {
            assert!(
                matches!(e, crate::segment::PlanError::NoFirstSite { .. }),
                "{e}"
            );
        }
    }
}
