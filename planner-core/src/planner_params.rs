//! The planner's configuration as the operator declares it (the scenario's `[planner]`): which
//! policy the UAV runs and what it is told about processing costs. Public knowledge, part of
//! the mission's parameters; what the policies do with it is `policy`.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Which planner the UAV runs.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Default,
)]
#[serde(rename_all = "lowercase")]
pub enum Policy {
    /// The paper's string model on a zero-slack Phase 1 plan.
    #[default]
    Paper,
    /// The Phase 1 plan flown as it is: no backtracking, no deferral, no abandonment.
    Offline,
    /// Phase 1 budgets `planner.reserve_per_target` fuel units for every target.
    Reserve,
    /// Phase 1 budgets each target's true cost (an oracle input: the in-process engine only).
    Clairvoyant,
    /// Budgets the declared expected cost, refined by the costs it observes, and re-cuts the
    /// remaining tour at every rendezvous.
    Tether,
}

impl Policy {
    pub const ALL: [Policy; 5] = [
        Policy::Paper,
        Policy::Offline,
        Policy::Reserve,
        Policy::Clairvoyant,
        Policy::Tether,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Policy::Paper => "paper",
            Policy::Offline => "offline",
            Policy::Reserve => "reserve",
            Policy::Clairvoyant => "clairvoyant",
            Policy::Tether => "tether",
        }
    }

    /// Whether the policy runs the online string model (backtracking, Case 4, Case 5).
    pub fn replans(self) -> bool {
        self != Policy::Offline
    }

    /// Whether the policy needs the hidden costs (only an in-process engine can give them).
    pub fn needs_oracle(self) -> bool {
        self == Policy::Clairvoyant
    }
}

impl fmt::Display for Policy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[derive(Debug, Error, PartialEq)]
#[error("unknown policy \"{0}\": expected one of paper, offline, reserve, clairvoyant, tether")]
pub struct UnknownPolicy(pub String);

impl FromStr for Policy {
    type Err = UnknownPolicy;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Policy::ALL
            .into_iter()
            .find(|p| p.as_str() == s)
            .ok_or_else(|| UnknownPolicy(s.to_string()))
    }
}

/// `tether` budgets this multiple of the expected cost per target: a segment's costs vary
/// around their mean, and an overrun costs more (a backtrack, deferrals, at worst a restart)
/// than the spare fuel of an underrun. Chosen on a tuning grid disjoint from the default study
/// (docs/policies.md): 1.0 -20.2 %, 1.15 -22.6 %, 1.3 -23.4 %, 1.45 -22.7 %, 1.6 -21.5 % mission
/// time against `paper`.
pub const TETHER_MARGIN: f64 = 1.3;

/// `tether` moves the site on along the tour when a target finishes under budget, as far as
/// both vehicles reach with `planner.tether_extend` times the cost estimate budgeted for each
/// target ahead, and no further than the UGV gets to within a refuel's time of the UAV's
/// budgeted arrival. Chosen on
/// the tuning grids of docs/policies.md (seeds 200..209, lognormal; uniform and bimodal), with
/// [`TETHER_SHORTEN`]; 0 never moves it on.
pub const TETHER_EXTEND: f64 = 2.0;

/// After a target finishes, `tether` moves the site back at once when the segment's targets left,
/// each budgeted at `planner.tether_shorten` times the cost estimate, no longer fit before it
/// (rather than waiting for processing to use up the slack, when the UGV may no longer follow).
/// Chosen with [`TETHER_EXTEND`] on the same tuning grids; 0 never moves it back early.
pub const TETHER_SHORTEN: f64 = 1.3;

/// `tether` moves the site on only as far as the UGV gets within this share of the UAV's refuel
/// time after the UAV's budgeted arrival (the default `planner.tether_patience`): a UGV later
/// than that keeps the UAV hovering longer than the move saves. Chosen on the tuning grids of
/// docs/policies.md, where 0.1 to 0.3 of the refuel time do about as well and 1 (the earlier
/// default) and 0 worse.
pub const TETHER_PATIENCE_SHARE: f64 = 0.25;

/// Weight of the declared prior, in observed targets, when `tether` refines its estimate
/// (`planner.tether_prior_weight`). Heavier priors were measured and not taken
/// (docs/policies.md, "a heavier prior").
pub const PRIOR_WEIGHT: f64 = 4.0;

/// Abandonments of a target `tether` retries inside an ordinary segment before the paper's
/// retry on the target itself (`planner.tether_inline_retries`; docs/policies.md, rule 8).
pub const TETHER_INLINE_RETRIES: u32 = 1;

/// Targets `tether` must have seen finish, when no largest cost is declared, before the largest
/// cost among them bounds what it budgets per target when it moves the site on
/// (`planner.tether_bound_after`; docs/policies.md, rule 9): a single sample is a poor guess
/// of the largest. Chosen on the tuning grids without a prior, where 1 and 3 do about as well
/// and 10 slightly worse.
pub const TETHER_BOUND_AFTER: u32 = 3;

/// Before `tether` moves the site on, it predicts the time to a point a few tanks ahead from
/// each site it could choose (the current one, and the furthest on each leg it may move to)
/// and moves the site less far, or not at all, only when that is predicted this share of the
/// refuel time sooner than the furthest (the default `planner.tether_lookahead`). The
/// prediction is a cut on estimates, so small differences are noise; where the UGV is slow,
/// the furthest site can drag it off its line for the hops after and the difference is real.
/// Chosen on the tuning grids of docs/policies.md.
pub const TETHER_LOOKAHEAD_SHARE: f64 = 0.5;

/// The planner's configuration: public, declared by the operator in the scenario's `[planner]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct PlannerParams {
    pub policy: Policy,
    /// Fuel units per target: the operator's prior on the mean processing cost (`tether`).
    pub expected_cost: Option<f64>,
    /// Fuel units Phase 1 budgets for every target under `reserve`.
    pub reserve_per_target: Option<f64>,
    /// `tether`: the multiple of its cost estimate budgeted per target when it cuts the tour
    /// (default [`TETHER_MARGIN`]).
    pub tether_margin: Option<f64>,
    /// `tether`: the multiple of its cost estimate budgeted per target ahead when a target
    /// finishes under budget and the site moves on (default [`TETHER_EXTEND`]; 0: never).
    pub tether_extend: Option<f64>,
    /// `tether`: the multiple of its cost estimate budgeted per target left in the segment when
    /// a target finishes, below which the site moves back at once (default
    /// [`TETHER_SHORTEN`]; 0: never).
    pub tether_shorten: Option<f64>,
    /// s: how much later than the UAV's budgeted arrival the UGV may reach a site `tether`
    /// moves on (default: a quarter of the UAV's refuel time, see
    /// [`PlannerParams::tether_patience`]).
    pub tether_patience: Option<f64>,
    /// s: how much sooner a nearer site must be predicted to reach a point ahead than the
    /// furthest one `tether` may move its site on to, for it to be chosen instead (default:
    /// half the UAV's refuel time, see [`PlannerParams::tether_lookahead`]; 0: always the
    /// furthest).
    pub tether_lookahead: Option<f64>,
    /// Observed targets the declared prior counts as when `tether` learns its cost estimate
    /// (default [`PRIOR_WEIGHT`]; 0: the prior only until the first target
    /// finishes).
    pub tether_prior_weight: Option<f64>,
    /// Abandonments of a target that `tether` retries inside an ordinary segment before the
    /// paper's retry on the target (a whole number; default [`TETHER_INLINE_RETRIES`]; 0: the
    /// paper's retry from the first).
    pub tether_inline_retries: Option<f64>,
    /// Targets `tether` must see finish before the largest cost among them bounds its budget
    /// per target when it moves the site on, if no largest cost is declared (a whole number;
    /// default [`TETHER_BOUND_AFTER`]; 0: no bound, declared or seen).
    pub tether_bound_after: Option<f64>,
}

#[derive(Debug, Error, PartialEq)]
pub enum PolicyError {
    #[error(
        "policy \"clairvoyant\" plans with the true processing costs, which only the in-process \
         engine has (tether sim, tether sweep); tether run and the agent processes cannot use it"
    )]
    NoOracle,
    #[error(
        "policy \"reserve\" needs a reserve per target: give --reserve-per-target FUEL (or \
         planner.reserve_per_target in the scenario), or --expected-cost FUEL \
         (planner.expected_cost) to derive it from"
    )]
    NoReserve,
    #[error("planner.{field} (--{flag}) must be a whole number of {what}, got {got}", flag = .field.replace('_', "-"))]
    NotWhole {
        field: &'static str,
        what: &'static str,
        got: f64,
    },
    #[error("the oracle gave {got} costs for {want} targets")]
    OracleSize { got: usize, want: usize },
}

impl PlannerParams {
    /// `tether`'s cut margin, declared or the default.
    pub fn tether_margin(&self) -> f64 {
        self.tether_margin.unwrap_or(TETHER_MARGIN)
    }

    /// `tether`'s budget multiple for moving the site on, declared or the default.
    pub fn tether_extend(&self) -> f64 {
        self.tether_extend.unwrap_or(TETHER_EXTEND)
    }

    /// `tether`'s budget multiple for moving the site back early, declared or the default.
    pub fn tether_shorten(&self) -> f64 {
        self.tether_shorten.unwrap_or(TETHER_SHORTEN)
    }

    /// s the UGV may reach a site moved on after the UAV's budgeted arrival, declared or the
    /// default [`TETHER_PATIENCE_SHARE`] of `refuel_time` (s).
    pub fn tether_patience(&self, refuel_time: f64) -> f64 {
        self.tether_patience
            .unwrap_or(TETHER_PATIENCE_SHARE * refuel_time)
    }

    /// s a nearer site must be predicted to gain over the furthest one the site may move on to,
    /// declared or the default [`TETHER_LOOKAHEAD_SHARE`] of `refuel_time` (s); 0: never looks.
    pub fn tether_lookahead(&self, refuel_time: f64) -> f64 {
        self.tether_lookahead
            .unwrap_or(TETHER_LOOKAHEAD_SHARE * refuel_time)
    }

    /// Observed targets the prior counts as, declared or the default
    /// [`PRIOR_WEIGHT`].
    pub fn tether_prior_weight(&self) -> f64 {
        self.tether_prior_weight.unwrap_or(PRIOR_WEIGHT)
    }

    /// Abandonments of a target retried inside an ordinary segment, declared or the default
    /// [`TETHER_INLINE_RETRIES`].
    pub fn tether_inline_retries(&self) -> u32 {
        self.tether_inline_retries
            .map_or(TETHER_INLINE_RETRIES, |n| n as u32)
    }

    /// The reserve `reserve` budgets per target: declared, else twice the expected cost.
    pub fn reserve(&self) -> Option<f64> {
        self.reserve_per_target
            .or(self.expected_cost.map(|c| 2.0 * c))
    }

    /// Targets that must finish before the largest cost seen bounds rule 9's budget, declared or
    /// the default [`TETHER_BOUND_AFTER`]; 0: rule 9 off.
    pub fn tether_bound_after(&self) -> u32 {
        self.tether_bound_after
            .map_or(TETHER_BOUND_AFTER, |n| n as u32)
    }

    /// The knobs that count things, as `(planner field, what they count)`: a declared value
    /// must be a whole number.
    const WHOLE_KNOBS: [(&'static str, &'static str); 2] = [
        ("tether_inline_retries", "abandonments"),
        ("tether_bound_after", "finished targets"),
    ];

    /// A declared value `n` of the planner field `field`: a knob that counts things (an entry
    /// of `WHOLE_KNOBS`) must be a whole number from 0 to `u32::MAX`; any other passes.
    pub fn check_knob(field: &str, n: f64) -> Result<(), PolicyError> {
        let Some(&(field, what)) = Self::WHOLE_KNOBS.iter().find(|(f, _)| *f == field) else {
            return Ok(());
        };
        if n >= 0.0 && n.fract() == 0.0 && n <= u32::MAX as f64 {
            return Ok(());
        }
        Err(PolicyError::NotWhole {
            field,
            what,
            got: n,
        })
    }

    /// What the declaration must hold: `reserve` needs its reserve (or a prior to derive it),
    /// and the declared counts are whole numbers.
    pub fn check_declared(&self) -> Result<(), PolicyError> {
        for (field, v) in [
            ("tether_inline_retries", self.tether_inline_retries),
            ("tether_bound_after", self.tether_bound_after),
        ] {
            if let Some(n) = v {
                Self::check_knob(field, n)?;
            }
        }
        match self.policy {
            Policy::Reserve if self.reserve().is_none() => Err(PolicyError::NoReserve),
            _ => Ok(()),
        }
    }

    /// What a policy may be run with: the declaration, and `clairvoyant` its oracle.
    pub fn check(&self, oracle: Option<&[f64]>) -> Result<(), PolicyError> {
        self.check_declared()?;
        match self.policy {
            Policy::Clairvoyant if oracle.is_none() => Err(PolicyError::NoOracle),
            _ => Ok(()),
        }
    }
}
