//! What the UAV knows of its radio link to the UGV: the latest status report, which site the UGV
//! has acknowledged, and the worst delays the link has shown. It tells the planner when the UGV
//! may not have heard the current site (re-send it), when contact is lost beyond the declared
//! bound (fall back), and when reports are too old to take off on.

use super::{TickModel, UgvReport};
use crate::geometry::Pose;
use crate::params::MissionParams;
use nalgebra::Point2;
use std::collections::VecDeque;

/// Unacknowledged sites remembered for measuring the link (the oldest are forgotten first).
const MAX_IN_FLIGHT: usize = 1024;

#[derive(Debug, Clone)]
pub(super) struct LinkMonitor {
    /// The latest UGV report (the depot and its heading before any).
    ugv: UgvReport,
    /// The worst delays seen so far, ticks beyond the nominal one: of a site until the UGV
    /// reported it (upper bound), and of a report until it was read. Never below the ticks
    /// covering the radio's `max_delay`, so within the bound they change nothing; beyond it the
    /// planner plans with what the link has shown it can do.
    site_ticks: i64,
    pub(super) status_ticks: i64,
    /// Published sites not yet acknowledged: (sequence number, tick published).
    in_flight: VecDeque<(u64, u64)>,
    /// The held report arrived since the last decision.
    report_fresh: bool,
    /// Ticks between re-sends of an unacknowledged site.
    resend_ticks: i64,
    /// The latest site the UGV has acknowledged (by the latest report), and its number.
    acked_seq: u64,
    acked_site: Point2<f64>,
    /// Since when the current site has been waiting for its acknowledgement.
    unacked_since: Option<u64>,
}

impl LinkMonitor {
    pub fn new(params: &MissionParams, ticks: &TickModel) -> Self {
        let comms_ticks = ticks.covering(params.comms.max_delay);
        Self {
            ugv: UgvReport {
                tick: 0,
                pose: Pose::new(params.depot, params.ugv.heading),
                speed: 0.0,
                site_seq: 0,
                goal: None,
            },
            site_ticks: comms_ticks,
            status_ticks: comms_ticks,
            in_flight: VecDeque::new(),
            report_fresh: false,
            resend_ticks: ticks.covering(params.comms.resend_period).max(1),
            acked_seq: 0,
            acked_site: params.depot,
            unacked_since: None,
        }
    }

    /// A UGV status arrived while the current site is number `site_seq`. Older reports than the
    /// one held are ignored; the latest one says which site the UGV has acknowledged (a
    /// restarted UGV may know none again).
    pub fn observe(&mut self, report: UgvReport, site_seq: u64) {
        if report.tick < self.ugv.tick {
            return;
        }
        self.ugv = report;
        self.report_fresh = true;
        while let Some(&(seq, published)) = self.in_flight.front() {
            if seq > report.site_seq {
                break;
            }
            self.in_flight.pop_front();
            let heard = report.tick as i64 - published as i64 - 1;
            self.site_ticks = self.site_ticks.max(heard);
        }
        self.acked_seq = report.site_seq;
        self.acked_site = report.goal.unwrap_or(report.pose.position);
        if self.acked(site_seq) {
            self.unacked_since = None;
        } else if self.unacked_since.is_none() {
            self.unacked_since = Some(report.tick);
        }
    }

    /// Deciding tick `now`: a report that arrived since the last decision shows how late
    /// reports are read.
    pub fn read_reports(&mut self, now: u64) {
        if std::mem::take(&mut self.report_fresh) {
            let read = now as i64 - self.ugv.tick as i64 - 1;
            self.status_ticks = self.status_ticks.max(read);
        }
    }

    /// Site `seq` was published at tick `now`.
    pub fn published(&mut self, seq: u64, now: u64) {
        self.unacked_since = Some(now);
        if self.in_flight.len() == MAX_IN_FLIGHT {
            self.in_flight.pop_front();
        }
        self.in_flight.push_back((seq, now));
    }

    /// Whether the UGV has acknowledged site number `site_seq`.
    pub fn acked(&self, site_seq: u64) -> bool {
        self.acked_seq >= site_seq
    }

    pub fn resend_ticks(&self) -> i64 {
        self.resend_ticks
    }

    /// Worst ticks beyond the nominal one for a site to reach the UGV.
    pub fn site_ticks(&self) -> i64 {
        self.site_ticks
    }

    pub fn ugv(&self) -> &UgvReport {
        &self.ugv
    }

    /// The latest site the UGV has acknowledged (its position when it knows none).
    pub fn acked_site(&self) -> Point2<f64> {
        self.acked_site
    }

    /// Within the radio's bound a site reaches the UGV within `max_delay` of its first send
    /// (re-sends included) and the status acknowledging it comes back within `max_delay` more;
    /// one re-send period of slack covers a UGV that forgot its site. Past this tick without
    /// an acknowledgement the link is beyond its bound.
    pub fn contact_lost(&self, now: u64) -> bool {
        self.unacked_since.is_some_and(|since| {
            now as i64 > since as i64 + self.resend_ticks + self.site_ticks + self.status_ticks + 2
        })
    }

    /// The latest report is older than the radio's bound allows: the link looks down.
    pub fn report_stale(&self, now: u64) -> bool {
        now as i64 > self.ugv.tick as i64 + self.status_ticks + 1
    }
}
