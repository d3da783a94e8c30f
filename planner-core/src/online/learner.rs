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
    pub fn abandoned(&mut self, target: usize, rule: AbandonRule) {
        if rule == AbandonRule::Restart {
            self.processing_ticks[target] = 0;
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
