//! What one mission of a study is made of: its cell (targets, capacity, ratio, cost scale, cost
//! model), the settings every mission shares, and the priors it declares. The grid spans cells;
//! the scenario text and a user's base file are written from them.

/// One point of the grid (the fixed parameters live in [`Fixed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub targets: u32,
    /// fuel units
    pub capacity: f64,
    /// UGV speed / UAV speed
    pub ratio: f64,
    /// The largest processing cost as a fraction of the tank.
    pub cost_scale: f64,
    pub cost_model: CostModel,
}

/// The hidden cost model of a study's missions (`--cost-model`); every model has the uniform
/// model's mean at the same cost scale (`scenario::processing_model`, docs/sweep.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CostModel {
    Uniform,
    Exponential,
    Lognormal,
    Bimodal,
    /// A `--scenario` study's own `[processing]`, kept as the file has it (no cost scale).
    File,
}

impl CostModel {
    pub const ALL: [CostModel; 4] = [
        CostModel::Uniform,
        CostModel::Exponential,
        CostModel::Lognormal,
        CostModel::Bimodal,
    ];
    /// Every value, `file` included, in declaration order (what runs.csv may hold).
    pub const EVERY: [CostModel; 5] = [
        CostModel::Uniform,
        CostModel::Exponential,
        CostModel::Lognormal,
        CostModel::Bimodal,
        CostModel::File,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            CostModel::Uniform => "uniform",
            CostModel::Exponential => "exponential",
            CostModel::Lognormal => "lognormal",
            CostModel::Bimodal => "bimodal",
            CostModel::File => "file",
        }
    }

    /// The word a mission's seed mixes in: none for `uniform`, so the studies flown before
    /// the axis existed keep their missions.
    pub(super) fn seed_word(self) -> Option<u64> {
        match self {
            CostModel::Uniform | CostModel::File => None,
            m => Some(0xc057_0000 + m as u64),
        }
    }
}

impl std::fmt::Display for CostModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for CostModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        CostModel::EVERY
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| {
                format!("unknown cost model {s:?} (uniform, exponential, lognormal or bimodal)")
            })
    }
}

/// The declared priors of a study's missions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Prior {
    /// `planner.expected_cost` and `planner.reserve_per_target` at this multiple of the cost
    /// model's mean and largest cost (`--prior-bias`; 1 is an operator who knows the model).
    Bias(f64),
    /// The base file's own `[planner]` priors (a `--scenario` study without a prior flag).
    File,
    /// No prior declared (`--prior none`): as a user's own scenario without them.
    None,
}

/// Parameters every mission of a study shares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fixed {
    /// m, side of the square area.
    pub area: f64,
    /// s per tick.
    pub dt: f64,
    /// The declared priors (expected cost, reserve).
    pub prior: Prior,
    /// The base file's `seed`, mixed into every mission's seed (`None` for the built-in square).
    pub base_seed: Option<u64>,
    /// `planner.tether_margin`, `tether_extend`, `tether_shorten`, `tether_patience`, `tether_lookahead`, `tether_prior_weight`, `tether_inline_retries` and `tether_bound_after` for
    /// every mission (`--tether-margin`, `--tether-extend`, ...; `None`: the file's, or the
    /// default). Not in the seed: an ablation
    /// flies the same missions.
    pub tether: TetherKnobs,
}

/// `tether`'s constants as a study sets them (docs/policies.md).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TetherKnobs {
    pub margin: Option<f64>,
    pub extend: Option<f64>,
    pub shorten: Option<f64>,
    /// s
    pub patience: Option<f64>,
    /// s
    pub lookahead: Option<f64>,
    /// observed targets
    pub prior_weight: Option<f64>,
    /// abandonments (a whole number)
    pub inline_retries: Option<f64>,
    /// finished targets (a whole number)
    pub bound_after: Option<f64>,
}

impl TetherKnobs {
    /// The knobs as `(planner field, flag, value)`, those set only.
    pub fn given(&self) -> Vec<(&'static str, &'static str, f64)> {
        [
            ("tether_margin", "--tether-margin", self.margin),
            ("tether_extend", "--tether-extend", self.extend),
            ("tether_shorten", "--tether-shorten", self.shorten),
            ("tether_patience", "--tether-patience", self.patience),
            ("tether_lookahead", "--tether-lookahead", self.lookahead),
            (
                "tether_prior_weight",
                "--tether-prior-weight",
                self.prior_weight,
            ),
            (
                "tether_inline_retries",
                "--tether-inline-retries",
                self.inline_retries,
            ),
            (
                "tether_bound_after",
                "--tether-bound-after",
                self.bound_after,
            ),
        ]
        .into_iter()
        .filter_map(|(field, flag, v)| v.map(|v| (field, flag, v)))
        .collect()
    }
}
