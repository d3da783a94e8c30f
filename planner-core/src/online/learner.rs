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
        }
    }

    /// `target` is processed for one more tick.
    pub fn processing(&mut self, target: usize) {
        self.processing_ticks[target] += 1;
    }

    /// `target` finished; each tick burnt `burn` fuel units.
    pub fn finished(&mut self, target: usize, burn: f64) {
        let ticks = std::mem::take(&mut self.processing_ticks[target]);
        self.estimate.observe(ticks as f64 * burn);
    }

    /// `target` was abandoned: under `restart` its next attempt starts from nothing.
    pub fn abandoned(&mut self, target: usize, rule: AbandonRule, burn: f64) {
        if rule == AbandonRule::Restart {
            let burnt = std::mem::take(&mut self.processing_ticks[target]) as f64 * burn;
            self.floor[target] = self.floor[target].max(burnt);
        }
    }

    /// Fuel units `target` is known to cost at least: the most an abandoned attempt burnt
    /// under `restart` (0 when none was abandoned, or under `resume`, whose progress is kept).
    pub fn floor(&self, target: usize) -> f64 {
        self.floor[target]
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
}
