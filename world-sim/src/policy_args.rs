//! Command-line overrides of a scenario's `[planner]` (docs/policies.md), shared by every
//! command that loads a scenario, so `--policy` means the same on `sim`, `run`, `plan` and the
//! world process. `tether run` hands them on to the world, which gives the agents the result
//! with the mission spec.

use crate::scenario::Scenario;
use clap::Args;
use planner_core::{PlannerParams, Policy};

#[derive(Debug, Clone, Default, Args)]
pub struct PolicyArgs {
    /// Planning policy: paper, offline, reserve, clairvoyant or tether (overrides
    /// planner.policy).
    #[arg(long, value_name = "NAME")]
    pub policy: Option<Policy>,
    /// Fuel units: the declared prior on a target's processing cost (overrides
    /// planner.expected_cost).
    #[arg(long, value_name = "FUEL")]
    pub expected_cost: Option<f64>,
    /// Fuel units Phase 1 sets aside per target under `reserve` (overrides
    /// planner.reserve_per_target).
    #[arg(long, value_name = "FUEL")]
    pub reserve_per_target: Option<f64>,
    /// `tether`: the multiple of its cost estimate budgeted per target when it cuts the tour
    /// (overrides planner.tether_margin; default 1.3).
    #[arg(long, value_name = "X")]
    pub tether_margin: Option<f64>,
    /// `tether`: move the site on after a target finished under budget, budgeting this multiple
    /// of its cost estimate per target ahead; 0 never moves it on (overrides
    /// planner.tether_extend; default 2).
    #[arg(long, value_name = "X")]
    pub tether_extend: Option<f64>,
    /// `tether`: move the site back as soon as a target finishes when the segment's targets
    /// left, budgeted at this multiple of its cost estimate each, no longer fit; 0 never does
    /// (overrides planner.tether_shorten; default 1.3).
    #[arg(long, value_name = "X")]
    pub tether_shorten: Option<f64>,
    /// s: `tether` moves the site on only as far as the UGV gets within this long after the
    /// UAV's budgeted arrival (overrides planner.tether_patience; default: a quarter of
    /// uav.refuel_time).
    #[arg(long, value_name = "S")]
    pub tether_patience: Option<f64>,
    /// s: before `tether` moves the site on, it moves it less far (or not at all) only when
    /// that is predicted this much sooner to a point a few tanks ahead; 0 always moves it to
    /// the furthest (overrides planner.tether_lookahead; default: half of uav.refuel_time).
    #[arg(long, value_name = "S")]
    pub tether_lookahead: Option<f64>,
    /// Observed targets `tether` counts the declared prior (planner.expected_cost) as when it
    /// learns its cost estimate; 0 trusts the prior only until the first target finishes
    /// (overrides planner.tether_prior_weight; default 4).
    #[arg(long, value_name = "N")]
    pub tether_prior_weight: Option<f64>,
    /// Abandonments of a target `tether` retries inside an ordinary segment before the paper's
    /// retry on the target itself, a whole number; 0 retries on the target from the first
    /// (overrides planner.tether_inline_retries; default 1).
    #[arg(long, value_name = "N")]
    pub tether_inline_retries: Option<f64>,
    /// Targets `tether` must see finish before the largest cost among them caps what it
    /// budgets per target when it moves the site on, where no largest cost is declared
    /// (planner.reserve_per_target caps it from the start), a whole number; 0 turns the cap
    /// off (overrides planner.tether_bound_after; default 3).
    #[arg(long, value_name = "N")]
    pub tether_bound_after: Option<f64>,
}

/// A numeric flag of [`PolicyArgs`]: its name, what its value is (for the error), the value
/// given, and the planner field it overrides.
type Knob = (
    &'static str,
    &'static str,
    fn(&PolicyArgs) -> Option<f64>,
    fn(&mut PlannerParams) -> &mut Option<f64>,
);

const FUEL: &str = "number of fuel units";

/// Every numeric flag, once: `apply` checks and sets them, `to_args` hands them on.
const KNOBS: [Knob; 10] = [
    (
        "--tether-margin",
        "multiple",
        |a| a.tether_margin,
        |p| &mut p.tether_margin,
    ),
    (
        "--tether-extend",
        "multiple",
        |a| a.tether_extend,
        |p| &mut p.tether_extend,
    ),
    (
        "--tether-shorten",
        "multiple",
        |a| a.tether_shorten,
        |p| &mut p.tether_shorten,
    ),
    (
        "--tether-patience",
        "number of seconds",
        |a| a.tether_patience,
        |p| &mut p.tether_patience,
    ),
    (
        "--tether-lookahead",
        "number of seconds",
        |a| a.tether_lookahead,
        |p| &mut p.tether_lookahead,
    ),
    (
        "--tether-prior-weight",
        "number of targets",
        |a| a.tether_prior_weight,
        |p| &mut p.tether_prior_weight,
    ),
    (
        "--tether-inline-retries",
        "whole number of abandonments",
        |a| a.tether_inline_retries,
        |p| &mut p.tether_inline_retries,
    ),
    (
        "--tether-bound-after",
        "whole number of finished targets",
        |a| a.tether_bound_after,
        |p| &mut p.tether_bound_after,
    ),
    (
        "--expected-cost",
        FUEL,
        |a| a.expected_cost,
        |p| &mut p.expected_cost,
    ),
    (
        "--reserve-per-target",
        FUEL,
        |a| a.reserve_per_target,
        |p| &mut p.reserve_per_target,
    ),
];

impl PolicyArgs {
    /// Applies the overrides and checks the policy has what it needs (the oracle aside: only
    /// the caller knows whether it can give one). The error names the flag or field.
    pub fn apply(&self, scenario: &mut Scenario) -> Result<(), String> {
        let p = &mut scenario.params.planner;
        for (flag, what, given, slot) in KNOBS {
            if let Some(v) = given(self) {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(format!("{flag} must be a non-negative {what}, got {v}"));
                }
                *slot(p) = Some(v);
            }
        }
        if let Some(policy) = self.policy {
            p.policy = policy;
        }
        p.check_declared().map_err(|e| e.to_string())
    }

    /// The flags again, for a child process.
    pub fn to_args(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(p) = self.policy {
            out.extend(["--policy".to_string(), p.to_string()]);
        }
        for (flag, _, given, _) in KNOBS {
            if let Some(v) = given(self) {
                out.extend([flag.to_string(), v.to_string()]);
            }
        }
        out
    }
}

/// Refuses a policy that needs the hidden costs where no in-process engine can give them.
pub fn refuse_oracle(scenario: &Scenario) -> Result<(), String> {
    scenario
        .params
        .planner
        .check(None)
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct T {
        #[command(flatten)]
        p: PolicyArgs,
    }

    fn scenario() -> Scenario {
        Scenario::from_toml_str(crate::scenario::tests::EXAMPLE, "s.toml").unwrap()
    }

    /// Every flag a child process is handed sets the planner as the parent's flags did.
    #[test]
    fn flags_round_trip_through_to_args() {
        let argv = [
            "t",
            "--policy",
            "tether",
            "--expected-cost",
            "7",
            "--reserve-per-target",
            "12.5",
            "--tether-margin",
            "1.2",
            "--tether-extend",
            "1.8",
            "--tether-shorten",
            "1.4",
            "--tether-patience",
            "2",
            "--tether-lookahead",
            "4",
            "--tether-prior-weight",
            "6",
            "--tether-inline-retries",
            "2",
            "--tether-bound-after",
            "5",
        ];
        let t = T::parse_from(argv);
        assert_eq!(t.p.to_args().len(), argv.len() - 1);
        let mut a = scenario();
        t.p.apply(&mut a).unwrap();
        let again = T::parse_from(std::iter::once("t".to_string()).chain(t.p.to_args()));
        let mut b = scenario();
        again.p.apply(&mut b).unwrap();
        assert_eq!(a, b);
        let p = &a.params.planner;
        assert_eq!(p.policy, Policy::Tether);
        assert_eq!(
            (p.reserve_per_target, p.tether_bound_after),
            (Some(12.5), Some(5.0))
        );
        assert_eq!(p.tether_prior_weight, Some(6.0));
    }
}
