//! A user's scenario as the base of a study (`tether sweep --scenario FILE`, `tether compare`):
//! every mission is the file's text with only what the study varies rewritten — the seed, the
//! policy, and each axis given on the command line — so a mission with no axis given is
//! exactly `tether sim FILE --seed SEED --policy P`.
//!
//! The file is edited as TOML, not rebuilt from the parsed scenario: whatever the file says
//! that the study does not vary (targets listed by hand, faults, comms, the UGV's heading)
//! stays as written, and `--write-scenarios` writes files a user can read next to their own.

use super::cell::{Cell, CostModel, Fixed, Prior};
use super::scenario::cost_bounds;
use planner_core::Policy;
use std::path::{Path, PathBuf};
use toml::{Table, Value};
use world_sim::Scenario;

/// What the command line overrides in the base file (an axis not given keeps the file's value).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Given {
    pub targets: bool,
    pub capacity: bool,
    pub ratio: bool,
    pub cost_scale: bool,
    pub dt: bool,
    /// Fuel units, `planner.expected_cost` for every mission (`tether compare --expected-cost`).
    pub expected_cost: Option<f64>,
    /// Fuel units, `planner.reserve_per_target` for every mission.
    pub reserve_per_target: Option<f64>,
}

/// The base file, read and validated once.
#[derive(Debug, Clone, PartialEq)]
pub struct FileBase {
    /// As given on the command line (it goes into the canonical command).
    pub path: PathBuf,
    /// The file's text, whose hash study.json records (a changed file is another study).
    pub text: String,
    table: Table,
    /// The file as `tether sim` reads it.
    pub scenario: Scenario,
    pub given: Given,
}

impl FileBase {
    pub fn load(path: &Path, given: Given) -> Result<FileBase, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read scenario {}: {e}", path.display()))?;
        let scenario = Scenario::from_toml_str(&text, &path.display().to_string())
            .map_err(|e| e.to_string())?;
        let table: Table = text
            .parse()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(FileBase {
            path: path.to_path_buf(),
            text,
            table,
            scenario,
            given,
        })
    }

    /// The file's own value on each axis: what an axis not given stands at.
    pub fn own_cell(&self) -> Cell {
        let p = &self.scenario.params;
        Cell {
            targets: p.targets.len() as u32,
            capacity: p.uav.fuel_capacity,
            ratio: p.ugv.speed / p.uav.speed,
            // The file's own cost model has no scale: NaN in runs.csv, `null` in study.json.
            cost_scale: f64::NAN,
            cost_model: CostModel::File,
        }
    }

    /// A 64-bit FNV-1a hash of the file's bytes, in hex.
    pub fn hash(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in self.text.bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
        format!("{h:016x}")
    }

    /// The text of one mission: the file with the seed, the policy and every given axis
    /// rewritten.
    pub fn mission_toml(&self, cell: &Cell, fixed: &Fixed, seed: u64, policy: Policy) -> String {
        let g = self.given;
        let s = &self.scenario;
        let mut t = self.table.clone();
        // Seeds are below 2^63 (`grid::mission_seed`), so they fit TOML's integers.
        t.insert("seed".into(), Value::Integer(seed as i64));
        if g.targets {
            let mut targets = Table::new();
            targets.insert("random".into(), Value::Integer(cell.targets as i64));
            t.insert("targets".into(), Value::Table(targets));
        }
        if g.capacity {
            set(&mut t, "uav", "fuel_capacity", Value::Float(cell.capacity));
        }
        if g.ratio {
            let speed = cell.ratio * s.params.uav.speed;
            set(&mut t, "ugv", "speed", Value::Float(speed));
        }
        let model = if g.cost_scale {
            let model = super::scenario::processing_model(cell);
            let p = super::scenario::processing_table(&model, s.params.on_abandon.as_str());
            t.insert("processing".into(), Value::Table(p));
            model
        } else {
            s.processing.clone()
        };
        if g.dt {
            set(&mut t, "sim", "dt", Value::Float(fixed.dt));
        }
        if g.targets || g.capacity || g.cost_scale {
            let n = cell.targets as f64;
            let u = &s.params.uav;
            let side = s.area.width.max(s.area.height);
            let time = super::scenario::generous_max_time(
                u.speed,
                u.fuel_per_metre,
                u.refuel_time,
                side,
                n,
                cost_bounds(&model).1,
            )
            .max(s.sim.max_time);
            set(&mut t, "sim", "max_time", Value::Float(time));
        }
        set(&mut t, "planner", "policy", policy.as_str().into());
        let priors = super::scenario::declared_priors(&model, fixed.prior);
        if fixed.prior == Prior::None {
            if let Some(Value::Table(planner)) = t.get_mut("planner") {
                planner.remove("expected_cost");
                planner.remove("reserve_per_target");
            }
        }
        let expected = g.expected_cost.or(priors.map(|p| p.0));
        let reserve = g.reserve_per_target.or(priors.map(|p| p.1));
        if let Some(c) = expected {
            set(&mut t, "planner", "expected_cost", Value::Float(c));
        }
        if let Some(r) = reserve {
            set(&mut t, "planner", "reserve_per_target", Value::Float(r));
        }
        for (field, _, v) in fixed.tether.given() {
            set(&mut t, "planner", field, Value::Float(v));
        }
        let mut out = format!(
            "# tether study mission from {} (seed {seed}, policy {policy})\n",
            self.path.display()
        );
        out.push_str(&toml::to_string(&t).expect("a TOML table prints"));
        out
    }
}

/// Sets `table.key` in `t`, making the table if the file has none.
fn set(t: &mut Table, table: &str, key: &str, v: Value) {
    let entry = t
        .entry(table.to_string())
        .or_insert_with(|| Value::Table(Table::new()));
    if let Value::Table(inner) = entry {
        inner.insert(key.into(), v);
    }
}
