//! `tether`'s cost learning: what a target is expected to cost, from the declared prior and the
//! fuel each finished target burnt, and whether the plan ahead was cut with an estimate that has
//! since moved. Every policy counts processing ticks; only `tether` acts on the estimate.

use crate::params::{AbandonRule, MissionParams};
use crate::policy::{CostEstimate, RECUT_CHANGE};

#[derive(Debug, Clone)]
pub(super) struct CostLearner {
    estimate: CostEstimate,
    /// Ticks spent processing each target in its current attempt (restart) or in all (resume).
    processing_ticks: Vec<u32>,
    /// What each target's abandoned attempts proved it costs at least (fuel units).
    floor: Vec<f64>,
    /// The estimate the current plan was cut with.
    cut_estimate: f64,
    /// Fuel units: the most any target is known to cost, finished or proved by an abandonment.
    largest: f64,
}

impl CostLearner {
    pub fn new(params: &MissionParams) -> Self {
        Self {
            estimate: CostEstimate::new(
                params.planner.expected_cost,
                params.planner.tether_prior_weight(),
            ),
            processing_ticks: vec![0; params.targets.len()],
            floor: vec![0.0; params.targets.len()],
            cut_estimate: params.planner.expected_cost.unwrap_or(0.0),
            largest: 0.0,
        }
    }

    /// `target` is processed for one more tick.
    pub fn processing(&mut self, target: usize) {
        self.processing_ticks[target] += 1;
    }

    /// `target` finished; each tick burnt `burn` fuel units.
    pub fn finished(&mut self, target: usize, burn: f64) {
        let cost = std::mem::take(&mut self.processing_ticks[target]) as f64 * burn;
        self.estimate.observe(cost);
        self.largest = self.largest.max(cost);
    }

    /// `target` was abandoned: under `restart` its next attempt starts from nothing.
    pub fn abandoned(&mut self, target: usize, rule: AbandonRule, burn: f64) {
        if rule == AbandonRule::Restart {
            let burnt = std::mem::take(&mut self.processing_ticks[target]) as f64 * burn;
            self.floor[target] = self.floor[target].max(burnt);
            self.largest = self.largest.max(burnt);
        }
    }

    /// Fuel units `target` is known to cost at least: the most an abandoned attempt burnt
    /// under `restart` (0 when none was abandoned, or under `resume`, whose progress is kept).
    pub fn floor(&self, target: usize) -> f64 {
        self.floor[target]
    }

    /// Fuel units no target is believed to cost more than (rule 9 of docs/policies.md): the
    /// larger of the `declared` largest cost and the most any target is known to cost; with
    /// none declared, that most once `after` targets have finished. `None`: no bound yet, or
    /// `after` is 0 (the rule off).
    pub fn bound(&self, declared: Option<f64>, after: u32) -> Option<f64> {
        if after == 0 {
            return None;
        }
        match declared {
            Some(d) => Some(d.max(self.largest)),
            None => (self.estimate.count() >= after).then_some(self.largest),
        }
    }

    /// Fuel units to budget for a target not yet processed.
    pub fn mean(&self) -> f64 {
        self.estimate.mean()
    }

    /// The estimate moved more than [`RECUT_CHANGE`] since the plan ahead was cut.
    pub fn moved(&self) -> bool {
        (self.mean() - self.cut_estimate).abs() > RECUT_CHANGE * self.cut_estimate
    }

    /// The plan ahead is now cut with the current estimate.
    pub fn cut(&mut self) {
        self.cut_estimate = self.mean();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_like;
    use nalgebra::Point2;

    fn ticks(learner: &mut CostLearner, target: usize, n: u32) {
        for _ in 0..n {
            learner.processing(target);
        }
    }

    #[test]
    fn an_abandoned_attempt_bounds_the_cost_under_restart_only() {
        let params = paper_like(vec![Point2::new(5.0, 5.0), Point2::new(9.0, 9.0)]);
        let mut learner = CostLearner::new(&params);
        ticks(&mut learner, 0, 30);
        learner.abandoned(0, AbandonRule::Restart, 0.1);
        assert!((learner.floor(0) - 3.0).abs() < 1e-9);
        // A shorter later attempt does not lower what the first proved.
        ticks(&mut learner, 0, 10);
        learner.abandoned(0, AbandonRule::Restart, 0.1);
        assert!((learner.floor(0) - 3.0).abs() < 1e-9);
        // Under resume the attempt's progress is kept, and no floor is set.
        ticks(&mut learner, 1, 30);
        learner.abandoned(1, AbandonRule::Resume, 0.1);
        assert_eq!(learner.floor(1), 0.0);
        ticks(&mut learner, 1, 20);
        learner.finished(1, 0.1);
        assert!((learner.mean() - 5.0).abs() < 1e-9);
    }

    #[test]
    fn the_bound_is_the_most_a_target_is_known_to_cost_or_the_declared_largest() {
        let params = paper_like(vec![Point2::new(5.0, 5.0), Point2::new(9.0, 9.0)]);
        let mut learner = CostLearner::new(&params);
        // Declared: from the start, raised by what is seen; off at 0.
        assert_eq!(learner.bound(Some(4.0), 3), Some(4.0));
        assert_eq!(learner.bound(Some(4.0), 0), None);
        // Not declared: only once `after` targets finished.
        ticks(&mut learner, 0, 60);
        learner.finished(0, 0.1);
        assert_eq!(learner.bound(None, 2), None);
        assert!(
            learner
                .bound(Some(4.0), 3)
                .is_some_and(|b| (b - 6.0).abs() < 1e-9)
        );
        ticks(&mut learner, 1, 20);
        learner.finished(1, 0.1);
        assert!(
            learner
                .bound(None, 2)
                .is_some_and(|b| (b - 6.0).abs() < 1e-9)
        );
        // An abandoned attempt proves its target costs more than it burnt.
        ticks(&mut learner, 1, 90);
        learner.abandoned(1, AbandonRule::Restart, 0.1);
        assert!(
            learner
                .bound(None, 2)
                .is_some_and(|b| (b - 9.0).abs() < 1e-9)
        );
    }
}
