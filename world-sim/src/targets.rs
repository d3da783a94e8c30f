//! The hidden side of the targets: their costs and how much processing each still needs.

use planner_core::AbandonRule;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetState {
    Pending,
    Processing,
    Done,
    /// Given up by the UAV (judged just or not by `tether check`, from the costs in the log).
    Unserviceable,
}

#[derive(Debug, Clone)]
pub struct TargetBook {
    /// fuel units: the hidden cost tau of each target.
    costs: Vec<f64>,
    /// fuel units of processing still needed.
    left: Vec<f64>,
    state: Vec<TargetState>,
    rule: AbandonRule,
}

/// Work below this (fuel units) counts as finished.
const DONE_TOL: f64 = 1e-9;

impl TargetBook {
    pub fn new(costs: Vec<f64>, rule: AbandonRule) -> Self {
        let n = costs.len();
        Self {
            left: costs.clone(),
            costs,
            state: vec![TargetState::Pending; n],
            rule,
        }
    }

    pub fn costs(&self) -> &[f64] {
        &self.costs
    }

    pub fn state(&self, t: usize) -> TargetState {
        self.state[t]
    }

    pub fn len(&self) -> usize {
        self.costs.len()
    }

    /// Starts (or continues) processing `t`. Returns true when this is a (re)start.
    pub fn begin(&mut self, t: usize) -> bool {
        let fresh = self.state[t] != TargetState::Processing;
        self.state[t] = TargetState::Processing;
        fresh
    }

    /// One tick of processing worth `work` fuel units. Returns true when `t` is finished. Every
    /// (re)start takes at least one tick, even for a zero cost.
    pub fn work(&mut self, t: usize, work: f64) -> bool {
        self.left[t] -= work;
        if self.left[t] <= DONE_TOL {
            self.left[t] = 0.0;
            self.state[t] = TargetState::Done;
            true
        } else {
            false
        }
    }

    /// The UAV stopped processing `t` before it finished.
    pub fn abandon(&mut self, t: usize) {
        self.state[t] = TargetState::Pending;
        if self.rule == AbandonRule::Restart {
            self.left[t] = self.costs[t];
        }
    }

    pub fn declare_unserviceable(&mut self, t: usize) {
        if self.state[t] != TargetState::Done {
            self.state[t] = TargetState::Unserviceable;
        }
    }

    pub fn count(&self, s: TargetState) -> usize {
        self.state.iter().filter(|&&x| x == s).count()
    }

    /// Every target is done or given up.
    pub fn all_accounted(&self) -> bool {
        self.state
            .iter()
            .all(|&s| matches!(s, TargetState::Done | TargetState::Unserviceable))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restart_forgets_and_resume_keeps() {
        let mut b = TargetBook::new(vec![1.0], AbandonRule::Restart);
        b.begin(0);
        assert!(!b.work(0, 0.6));
        b.abandon(0);
        assert!(!b.work(0, 0.6));
        assert!(b.work(0, 0.6));
        let mut b = TargetBook::new(vec![1.0], AbandonRule::Resume);
        b.begin(0);
        b.work(0, 0.6);
        b.abandon(0);
        assert!(b.work(0, 0.6));
        let mut z = TargetBook::new(vec![0.0], AbandonRule::Restart);
        assert!(z.begin(0));
        assert!(z.work(0, 0.1), "a zero cost still takes one tick");
    }
}
