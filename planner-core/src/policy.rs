//! Planning policies: how Phase 1 leaves room for processing and how much Phase 2 replans.
//!
//! Every policy but `offline` runs the same string model online, so the safety invariant (the
//! refuel site reachable by both vehicles at every tick) is the one the paper's policy keeps;
//! what differs is where Phase 1 puts the sites (how much processing fuel each segment budgets)
//! and, for `tether`, that the remaining tour is cut afresh at every rendezvous. docs/policies.md
//! has the comparison.

use crate::optimum::{self, Optimum, OptimumOptions};
use crate::params::MissionParams;
use crate::plan::Plan;
pub use crate::planner_params::{
    PRIOR_WEIGHT, PlannerParams, Policy, PolicyError, TETHER_BOUND_AFTER, TETHER_EXTEND,
    TETHER_INLINE_RETRIES, TETHER_MARGIN, TETHER_PATIENCE_SHARE, TETHER_SHORTEN, UnknownPolicy,
};
use crate::segment::{HopLimit, PlanError, SegmentOptions, segment_tour_limited, tsp_order};

/// `tether` re-cuts the tour ahead when its cost estimate moved by more than this share since
/// the last cut (or the site left the plan).
pub const RECUT_CHANGE: f64 = 0.1;

/// Largest share of a tank's range one target's budget may take: beyond it no segmentation might
/// exist, and the online model handles whatever the budget does not cover.
pub const MAX_BUDGET_SHARE: f64 = 0.5;

/// Fuel units Phase 1 budgets for each target (scenario order), capped at
/// [`MAX_BUDGET_SHARE`] of the usable tank. `oracle`: the true costs, for `clairvoyant` only
/// (ignored by every other policy).
pub fn phase1_budget(
    params: &MissionParams,
    oracle: Option<&[f64]>,
) -> Result<Vec<f64>, PolicyError> {
    let n = params.targets.len();
    let p = &params.planner;
    p.check(oracle)?;
    let raw: Vec<f64> = match p.policy {
        Policy::Paper | Policy::Offline => vec![0.0; n],
        Policy::Reserve => vec![p.reserve().unwrap_or(0.0); n],
        Policy::Tether => vec![p.expected_cost.unwrap_or(0.0) * p.tether_margin(); n],
        Policy::Clairvoyant => {
            let costs = oracle.ok_or(PolicyError::NoOracle)?;
            if costs.len() != n {
                return Err(PolicyError::OracleSize {
                    got: costs.len(),
                    want: n,
                });
            }
            costs.to_vec()
        }
    };
    Ok(cap_budget(params, raw))
}

/// What only `clairvoyant` is handed: the true costs (fuel units, scenario order) and, when the
/// caller has already computed it (a study's reference), the optimum for those costs at the
/// default spacing and the mission's tick, so Phase 1 need not compute it again.
#[derive(Debug, Clone, Copy)]
pub struct Oracle<'a> {
    pub costs: &'a [f64],
    pub optimum: Option<&'a Optimum>,
}

impl<'a> Oracle<'a> {
    /// The true costs alone: Phase 1 computes the optimum itself.
    pub fn costs(costs: &'a [f64]) -> Self {
        Self {
            costs,
            optimum: None,
        }
    }
}

/// Phase 1 for the spec's policy: the TSP tour (seeded by `options`) cut with the policy's
/// budgets; for `clairvoyant` (handed the true costs in `oracle`), the optimum's sites on that
/// tour at `dt` s per tick (`optimum::optimum`, or the oracle's own if it was computed on this
/// tour, either way round: the optimum does not depend on the way it is given), or the cut
/// with the true costs as budgets when the optimum has no plan the online planner flies.
pub fn phase1_plan(
    params: &MissionParams,
    options: SegmentOptions,
    dt: f64,
    oracle: Option<Oracle>,
) -> Result<Plan, PlanError> {
    phase1_plan_on(params, options, dt, oracle, None)
}

/// As [`phase1_plan`], on `tour` when the caller already solved the TSP these `options` give
/// (a study flies every policy on one mission: the tour is the same for all, so it is solved
/// once). A `tour` that does not visit every target once is ignored.
pub fn phase1_plan_on(
    params: &MissionParams,
    options: SegmentOptions,
    dt: f64,
    oracle: Option<Oracle>,
    tour: Option<&[usize]>,
) -> Result<Plan, PlanError> {
    let budget = phase1_budget(params, oracle.map(|o| o.costs))?;
    params.check()?;
    let solved;
    let order = match tour.filter(|t| crate::tsp::is_permutation(t, params.targets.len())) {
        Some(t) => t,
        None => {
            solved = tsp_order(params, options);
            &solved
        }
    };
    let limit = hop_limit(params.planner.policy, dt);
    let cut = segment_tour_limited(params, order, &budget, limit)?;
    let (Policy::Clairvoyant, Some(oracle)) = (params.planner.policy, oracle) else {
        return Ok(cut);
    };
    let on_tour = |x: &&Optimum| x.order == cut.order || x.order.iter().rev().eq(&cut.order);
    let given = oracle.optimum.filter(on_tour).cloned();
    let best = given.or_else(|| {
        let o = OptimumOptions {
            spacing_m: optimum::DEFAULT_SPACING_M,
            dt,
        };
        optimum::optimum(params, &cut.order, oracle.costs, o).ok()
    });
    Ok(best
        .and_then(|x| optimum::plan_of(params, &x))
        .unwrap_or(cut))
}

/// The bound `policy`'s cuts hold each UGV hop to at `dt` s per tick: `tether` plans only hops
/// its take-off check lets it fly, so its sites are not moved back at take-off (on a slow UGV
/// every hop sits at the paper's bound, and about a third of the take-offs moved their site
/// back, often past a target: docs/policies.md, rule 6); the other policies keep the paper's
/// cut.
pub fn hop_limit(policy: Policy, dt: f64) -> HopLimit {
    match policy {
        Policy::Tether => HopLimit::TakeOff { dt },
        _ => HopLimit::Endurance,
    }
}

/// Fuel units: the most one target's budget may be, [`MAX_BUDGET_SHARE`] of the usable tank.
pub fn budget_cap(params: &MissionParams) -> f64 {
    MAX_BUDGET_SHARE * params.uav.usable_fuel()
}

/// Caps every budget at [`budget_cap`] (negative or NaN read as 0).
pub fn cap_budget(params: &MissionParams, mut budget: Vec<f64>) -> Vec<f64> {
    let cap = budget_cap(params);
    for b in &mut budget {
        *b = if b.is_finite() {
            b.clamp(0.0, cap)
        } else {
            0.0
        };
    }
    budget
}

/// `tether`'s running estimate of a target's cost: the declared prior counted as `weight`
/// observations (default [`PRIOR_WEIGHT`]), plus every cost observed so far (fuel units).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CostEstimate {
    prior: Option<f64>,
    weight: f64,
    sum: f64,
    count: u32,
}

impl CostEstimate {
    pub fn new(prior: Option<f64>, weight: f64) -> Self {
        Self {
            prior,
            weight,
            sum: 0.0,
            count: 0,
        }
    }

    /// A target finished after `fuel` units of processing.
    pub fn observe(&mut self, fuel: f64) {
        if fuel.is_finite() && fuel >= 0.0 {
            self.sum += fuel;
            self.count += 1;
        }
    }

    /// Costs observed so far (the prior not counted).
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Fuel units to budget for a target not yet processed.
    pub fn mean(&self) -> f64 {
        let k = self.count as f64;
        match self.prior {
            Some(p) if self.count == 0 => p,
            Some(p) => (self.weight * p + self.sum) / (self.weight + k),
            None if self.count > 0 => self.sum / k,
            None => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_known_tour_gives_the_plan_phase1_would_solve_and_a_wrong_one_is_ignored() {
        use nalgebra::Point2;
        let targets: Vec<Point2<f64>> = (0..12)
            .map(|i| Point2::new((i * 7 % 50) as f64, (i * 13 % 50) as f64))
            .collect();
        let mut params = crate::fixtures::paper_like(targets);
        params.uav.fuel_capacity = 80.0;
        let options = SegmentOptions {
            seed: 5,
            tsp_kicks: None,
        };
        for policy in [Policy::Paper, Policy::Tether] {
            params.planner.policy = policy;
            params.planner.expected_cost = Some(3.0);
            let solved = phase1_plan(&params, options, 0.05, None).unwrap();
            let tour = crate::segment::tsp_order(&params, options);
            let known = phase1_plan_on(&params, options, 0.05, None, Some(&tour)).unwrap();
            assert_eq!(known, solved, "{policy:?}");
            let mut twice = tour.clone();
            twice[1] = twice[0];
            for bad in [&tour[1..], &twice[..]] {
                let ignored = phase1_plan_on(&params, options, 0.05, None, Some(bad)).unwrap();
                assert_eq!(
                    ignored, solved,
                    "{policy:?}: a tour that is not a permutation"
                );
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for p in Policy::ALL {
            assert_eq!(p.as_str().parse::<Policy>(), Ok(p));
        }
        assert!("greedy".parse::<Policy>().is_err());
    }

    #[test]
    fn estimate_moves_from_prior_to_data() {
        let mut e = CostEstimate::new(Some(10.0), PRIOR_WEIGHT);
        assert_eq!(e.mean(), 10.0);
        for _ in 0..4 {
            e.observe(2.0);
        }
        assert_eq!(e.mean(), 6.0);
        let mut data_only = CostEstimate::new(Some(10.0), 0.0);
        assert_eq!(data_only.mean(), 10.0, "the prior until the first cost");
        data_only.observe(2.0);
        assert_eq!(data_only.mean(), 2.0);
        let mut none = CostEstimate::new(None, PRIOR_WEIGHT);
        assert_eq!(none.mean(), 0.0);
        none.observe(3.0);
        assert_eq!(none.mean(), 3.0);
    }

    #[test]
    fn clairvoyant_needs_its_oracle() {
        let mut p = PlannerParams {
            policy: Policy::Clairvoyant,
            ..Default::default()
        };
        assert_eq!(p.check(None), Err(PolicyError::NoOracle));
        assert_eq!(p.check(Some(&[1.0])), Ok(()));
        p.policy = Policy::Reserve;
        assert_eq!(p.check(None), Err(PolicyError::NoReserve));
        p.expected_cost = Some(3.0);
        assert_eq!(p.reserve(), Some(6.0));
    }
}
