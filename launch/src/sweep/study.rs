//! `study.json`: what a study's files are the results of — the build, the tick, the canonical
//! command, the grid and which shard — beside runs.csv, summary.csv and paired.csv, so the CSVs
//! begin with their header row and any data tool reads them with its defaults. Nothing in it
//! depends on the machine or the time, so a study gives the same bytes wherever it runs.

use super::canonical_command;
use super::grid::{Grid, Prior, Shard};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file's name in a study's folder.
pub const FILE: &str = "study.json";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    pub tool: String,
    pub version: String,
    /// s per tick.
    pub dt: f64,
    /// The command that reproduces the study, flags in a fixed order and defaults spelled out.
    pub command: String,
    pub grid: GridAxes,
    /// Missions per cell.
    pub seeds: u32,
    /// `K/N` for a shard, `null` for a whole study.
    pub shard: Option<String>,
    /// The base scenario file (`--scenario`); absent for the built-in square.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<ScenarioFile>,
}

/// The base scenario a study was flown from: a file changed since is another study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioFile {
    pub path: String,
    /// FNV-1a 64 of the file's bytes, hex.
    pub fnv1a64: String,
}

/// The grid's axes and fixed parameters, as numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridAxes {
    pub targets: Vec<u32>,
    /// fuel units
    pub capacity: Vec<f64>,
    pub ratio: Vec<f64>,
    /// `null`: the base scenario's own cost model.
    pub cost_scale: Vec<Option<f64>>,
    pub policies: Vec<String>,
    /// m (the base scenario's width)
    pub area: f64,
    /// `null`: the base scenario's own priors, or none (`prior`).
    pub prior_bias: Option<f64>,
    /// `"none"` when the study declares no prior (`--prior none`); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior: Option<String>,
    /// The hidden cost models (`--cost-model`); absent when uniform only (or a base file's own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost_model: Option<Vec<String>>,
    /// The first seed index (`--seed-offset`); absent when 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed_offset: Option<u32>,
    /// `--tether-margin`; absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tether_margin: Option<f64>,
    /// `--tether-extend`; absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tether_extend: Option<f64>,
    /// `--tether-shorten`; absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tether_shorten: Option<f64>,
    /// `--tether-patience` (s); absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tether_patience: Option<f64>,
    /// `--tether-lookahead` (s); absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tether_lookahead: Option<f64>,
    /// `--tether-prior-weight` (observed targets); absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tether_prior_weight: Option<f64>,
    /// `--tether-inline-retries` (abandonments); absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tether_inline_retries: Option<f64>,
    /// `--tether-bound-after` (finished targets); absent when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tether_bound_after: Option<f64>,
}

impl Study {
    pub fn new(g: &Grid, shard: Shard) -> Self {
        Self {
            tool: "tether sweep".into(),
            version: protocol::VERSION.into(),
            dt: g.fixed.dt,
            command: canonical_command(g),
            grid: GridAxes {
                targets: g.targets.clone(),
                capacity: g.capacity.clone(),
                ratio: g.ratio.clone(),
                cost_scale: g
                    .cost_scale
                    .iter()
                    .map(|c| c.is_finite().then_some(*c))
                    .collect(),
                policies: g.policies.iter().map(|p| p.as_str().to_string()).collect(),
                area: g.fixed.area,
                prior_bias: match g.fixed.prior {
                    Prior::Bias(b) => Some(b),
                    Prior::File | Prior::None => None,
                },
                prior: (g.fixed.prior == Prior::None).then(|| "none".to_string()),
                cost_model: g
                    .cost_models_given()
                    .map(|m| m.iter().map(|m| m.as_str().to_string()).collect()),
                seed_offset: (g.seed_offset != 0).then_some(g.seed_offset),
                tether_margin: g.fixed.tether.margin,
                tether_extend: g.fixed.tether.extend,
                tether_shorten: g.fixed.tether.shorten,
                tether_patience: g.fixed.tether.patience,
                tether_lookahead: g.fixed.tether.lookahead,
                tether_prior_weight: g.fixed.tether.prior_weight,
                tether_inline_retries: g.fixed.tether.inline_retries,
                tether_bound_after: g.fixed.tether.bound_after,
            },
            seeds: g.seeds,
            shard: (shard != Shard::WHOLE).then(|| format!("{}/{}", shard.k, shard.n)),
            scenario: g.base.as_ref().map(|b| ScenarioFile {
                path: b.path.display().to_string(),
                fnv1a64: b.hash(),
            }),
        }
    }

    /// The file's text: pretty JSON, one key a line, ending in a newline.
    pub fn to_text(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("a study serializes");
        s.push('\n');
        s
    }

    /// Reads `dir`'s study.json; `Ok(None)` when there is none.
    pub fn read(dir: &Path) -> Result<Option<Study>, String> {
        let path = dir.join(FILE);
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text)
                .map(Some)
                .map_err(|e| format!("{}: not a tether study.json: {e}", path.display())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(format!("cannot read {}: {e}", path.display())),
        }
    }

    /// Whether `other` is the same study, the shard aside.
    pub fn same_study(&self, other: &Study) -> bool {
        Study {
            shard: other.shard.clone(),
            ..self.clone()
        } == *other
    }
}
