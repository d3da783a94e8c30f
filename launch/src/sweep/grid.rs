//! The study's grid: axes parsed from the command line, the missions they span, the seed of
//! each mission, and the share of runs a shard takes.
//!
//! A mission is a cell (targets, capacity, ratio, cost scale, cost model) and a seed index; a run is a
//! mission flown with one policy. The scenario seed comes from the cell and the seed index
//! only, never from the policy, so every policy flies the same missions and differences are
//! paired. Runs are numbered in one fixed order, which is what makes shards, merges and any
//! thread count give the same files.

use super::base::FileBase;
pub use super::cell::{Cell, CostModel, Fixed, Prior, TetherKnobs};
use planner_core::{Policy, SplitMix64};

/// The axes of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub targets: Vec<u32>,
    pub capacity: Vec<f64>,
    pub ratio: Vec<f64>,
    pub cost_scale: Vec<f64>,
    pub cost_model: Vec<CostModel>,
    pub seeds: u32,
    /// The first seed index (`--seed-offset`): missions `seed_offset..seed_offset + seeds` of
    /// each cell, so a tuning grid and a reported one can share no mission.
    pub seed_offset: u32,
    /// m, the candidate spacing of every mission's optimum (`--optimum-spacing`).
    pub optimum_spacing: f64,
    pub policies: Vec<Policy>,
    /// The policy the others are paired against (one of `policies`).
    pub baseline: Policy,
    pub fixed: Fixed,
    /// A user's scenario the missions are made from; `None`: the built-in square of the paper's
    /// vehicles (`scenario::scenario_toml`).
    pub base: Option<Box<FileBase>>,
}

/// One run: a mission and a policy, with its place in the study's order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpec {
    pub index: usize,
    pub cell: Cell,
    pub seed_index: u32,
    /// The scenario seed (targets, costs, TSP kicks).
    pub seed: u64,
    pub policy: Policy,
}

impl Grid {
    pub fn cells(&self) -> Vec<Cell> {
        let mut out = Vec::new();
        for &targets in &self.targets {
            for &capacity in &self.capacity {
                for &ratio in &self.ratio {
                    for &cost_scale in &self.cost_scale {
                        for &cost_model in &self.cost_model {
                            out.push(Cell {
                                targets,
                                capacity,
                                ratio,
                                cost_scale,
                                cost_model,
                            });
                        }
                    }
                }
            }
        }
        out
    }

    /// The cost models as given by `--cost-model`; `None` at the default (uniform, or a base
    /// file's own model), which the command and study.json leave out.
    pub fn cost_models_given(&self) -> Option<&[CostModel]> {
        match self.cost_model.as_slice() {
            [CostModel::Uniform] | [CostModel::File] => None,
            models => Some(models),
        }
    }

    /// The seed indices of every cell's missions.
    pub fn seed_indices(&self) -> std::ops::Range<u32> {
        self.seed_offset..self.seed_offset.saturating_add(self.seeds)
    }

    pub fn missions(&self) -> usize {
        self.cells().len() * self.seeds as usize
    }

    /// Every run in the study's order: cell, then seed, then policy.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut out = Vec::with_capacity(self.missions() * self.policies.len());
        for cell in self.cells() {
            for seed_index in self.seed_indices() {
                let seed = mission_seed(&cell, &self.fixed, seed_index);
                for &policy in &self.policies {
                    out.push(RunSpec {
                        index: out.len(),
                        cell,
                        seed_index,
                        seed,
                        policy,
                    });
                }
            }
        }
        out
    }
}

/// The baseline when none is given: `paper` if flown, else the first policy.
pub fn default_baseline(policies: &[Policy]) -> Policy {
    if policies.contains(&Policy::Paper) {
        Policy::Paper
    } else {
        policies[0]
    }
}

/// The scenario seed of a mission: a hash of the cell (its cost model only when not
/// `uniform`), the area, the base file's seed (if any) and the seed index — never the policy,
/// the tick or the priors, so studies that vary only those fly the same missions.
pub fn mission_seed(cell: &Cell, fixed: &Fixed, seed_index: u32) -> u64 {
    let mut h = SplitMix64::new(0x7e7e_5eed);
    let words = [
        cell.targets as u64,
        cell.capacity.to_bits(),
        cell.ratio.to_bits(),
        cell.cost_scale.to_bits(),
        fixed.area.to_bits(),
    ];
    for word in words
        .into_iter()
        .chain(cell.cost_model.seed_word())
        .chain(fixed.base_seed)
        .chain([seed_index as u64])
    {
        h = SplitMix64::new(h.next_u64() ^ word);
    }
    // Scenario seeds are u64, but keep them readable in CSVs and on command lines.
    h.next_u64() >> 1
}

/// A shard: the K-th (1-based) of N shares of the runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: u32,
    pub n: u32,
}

impl Shard {
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Whether this shard flies the mission of run `r` (whole missions go to one shard, so a
    /// shard's rows are complete for paired comparisons, and shares stay balanced).
    pub fn takes(&self, r: &RunSpec, policies: usize) -> bool {
        let mission = r.index / policies.max(1);
        mission % self.n as usize == (self.k - 1) as usize
    }

    /// `--shard slurm`: this task's share of a Slurm job array, from the variables Slurm sets
    /// in every array task (`get` reads the environment). Task ids may start anywhere
    /// (`SLURM_ARRAY_TASK_MIN`); the array's step must be 1.
    pub fn from_slurm(get: impl Fn(&str) -> Option<String>) -> Result<Shard, String> {
        let num = |name: &str| -> Result<Option<u32>, String> {
            match get(name) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| format!("--shard slurm: {name}={v:?} is not a whole number")),
            }
        };
        let (Some(id), Some(count)) = (num("SLURM_ARRAY_TASK_ID")?, num("SLURM_ARRAY_TASK_COUNT")?)
        else {
            return Err(
                "--shard slurm takes its shard from SLURM_ARRAY_TASK_ID and \
                        SLURM_ARRAY_TASK_COUNT, which only a Slurm job array's tasks have: submit \
                        it with sbatch --array (examples/slurm/sweep.sbatch), or give --shard K/N"
                    .into(),
            );
        };
        let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        if num("SLURM_ARRAY_TASK_STEP")?.is_some_and(|s| s != 1) {
            return Err(
                "--shard slurm needs an array of consecutive task ids (--array=A-B, \
                        step 1)"
                    .into(),
            );
        }
        if id < min || id - min >= count || count == 0 {
            return Err(format!(
                "--shard slurm: task {id} is not one of {count} consecutive ids from {min} \
                 (SLURM_ARRAY_TASK_ID, _COUNT, _MIN)"
            ));
        }
        Ok(Shard {
            k: id - min + 1,
            n: count,
        })
    }

    pub fn parse(s: &str) -> Result<Shard, String> {
        let err = || format!("--shard wants K/N with 1 <= K <= N (e.g. 2/3), got {s:?}");
        let (k, n) = s.split_once('/').ok_or_else(err)?;
        let k: u32 = k.trim().parse().map_err(|_| err())?;
        let n: u32 = n.trim().parse().map_err(|_| err())?;
        if n == 0 || k == 0 || k > n {
            return Err(err());
        }
        Ok(Shard { k, n })
    }
}

/// Parses an axis: a comma-separated list of values and ranges `A..B:STEP` (both ends
/// included). Values are rounded to 9 decimals, so 0.2..1.0:0.1 gives 0.3, not
/// 0.30000000000000004.
pub fn parse_axis(flag: &str, text: &str) -> Result<Vec<f64>, String> {
    let num = |s: &str| -> Result<f64, String> {
        let x: f64 = s
            .trim()
            .parse()
            .map_err(|_| format!("{flag}: {s:?} is not a number"))?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("{flag}: {s:?} is not a finite number"))
        }
    };
    let mut out = Vec::new();
    for part in text.split(',') {
        let part = part.trim();
        if part.is_empty() {
            return Err(format!("{flag}: empty value in {text:?}"));
        }
        match part.split_once("..") {
            None => out.push(round9(num(part)?)),
            Some((a, rest)) => {
                let (b, step) = rest.split_once(':').ok_or_else(|| {
                    format!(
                        "{flag}: a range needs a step, A..B:STEP (e.g. 10..100:10), got {part:?}"
                    )
                })?;
                let (a, b, step) = (num(a)?, num(b)?, num(step)?);
                if step <= 0.0 || b < a {
                    return Err(format!(
                        "{flag}: range {part:?} needs A <= B and a positive step"
                    ));
                }
                let count = ((b - a) / step + 1e-9).floor() as u64 + 1;
                if count > 10_000 {
                    return Err(format!(
                        "{flag}: range {part:?} has {count} values (at most 10000)"
                    ));
                }
                out.extend((0..count).map(|i| round9(a + i as f64 * step)));
            }
        }
    }
    let mut seen = Vec::with_capacity(out.len());
    for &v in &out {
        if seen.contains(&v) {
            return Err(format!("{flag}: {v} appears twice"));
        }
        seen.push(v);
    }
    Ok(out)
}

fn round9(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// Parses a comma-separated list of cost models.
pub fn parse_cost_models(text: &str) -> Result<Vec<CostModel>, String> {
    let mut out = Vec::new();
    for m in text.split(',') {
        let m: CostModel = m.trim().parse().map_err(|e| format!("--cost-model: {e}"))?;
        if m == CostModel::File {
            return Err("--cost-model: \"file\" is a --scenario study's own model, which is what an absent --cost-scale flies".into());
        }
        if out.contains(&m) {
            return Err(format!("--cost-model: {m} appears twice"));
        }
        out.push(m);
    }
    Ok(out)
}

/// Parses a comma-separated policy list.
pub fn parse_policies(text: &str) -> Result<Vec<Policy>, String> {
    let mut out = Vec::new();
    for p in text.split(',') {
        let p: Policy = p.trim().parse().map_err(|e| format!("--policy: {e}"))?;
        if out.contains(&p) {
            return Err(format!("--policy: {p} appears twice"));
        }
        out.push(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_lists_and_ranges() {
        assert_eq!(
            parse_axis("--ratio", "0.2..1.0:0.1").unwrap(),
            vec![0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
        );
        assert_eq!(
            parse_axis("--targets", "10, 50,100").unwrap(),
            vec![10.0, 50.0, 100.0]
        );
        assert_eq!(parse_axis("--t", "10..30:10,50").unwrap().len(), 4);
        for bad in ["", "1,,2", "a", "10..5:1", "1..2", "1..2:0", "1,1", "inf"] {
            assert!(parse_axis("--t", bad).is_err(), "{bad:?}");
        }
    }

    /// `mission_seed` of targets 10, capacity 50, ratio 0.5, scale 0.25, area 50, index 0, as the
    /// studies before `--cost-model` computed it.
    const PINNED_T10_C50_R05: u64 = 1_865_656_978_443_830_231;

    #[test]
    fn cost_models_and_offsets_pick_other_missions() {
        let cell = |cost_model| Cell {
            targets: 10,
            capacity: 50.0,
            ratio: 0.5,
            cost_scale: 0.25,
            cost_model,
        };
        let fixed = Fixed {
            area: 50.0,
            dt: 0.1,
            prior: Prior::None,
            base_seed: None,
            tether: TetherKnobs::default(),
        };
        let seeds: Vec<u64> = CostModel::ALL
            .iter()
            .map(|&m| mission_seed(&cell(m), &fixed, 0))
            .collect();
        assert_eq!(seeds[0], PINNED_T10_C50_R05);
        for (i, a) in seeds.iter().enumerate() {
            assert!(seeds[i + 1..].iter().all(|b| b != a), "{seeds:?}");
        }
        assert_eq!(
            parse_cost_models("bimodal, uniform").unwrap(),
            [CostModel::Bimodal, CostModel::Uniform]
        );
        assert!(parse_cost_models("uniform,uniform").is_err());
        assert!(
            parse_cost_models("gaussian")
                .unwrap_err()
                .contains("gaussian")
        );
    }

    #[test]
    fn shards_partition_the_runs() {
        let g = Grid {
            targets: vec![10, 20],
            capacity: vec![50.0],
            ratio: vec![0.5, 1.0],
            cost_scale: vec![0.25],
            cost_model: vec![CostModel::Uniform],
            seeds: 3,
            seed_offset: 0,
            optimum_spacing: 0.25,
            policies: vec![Policy::Paper, Policy::Tether],
            baseline: Policy::Paper,
            fixed: Fixed {
                area: 50.0,
                dt: 0.1,
                prior: Prior::Bias(1.0),
                base_seed: None,
                tether: TetherKnobs::default(),
            },
            base: None,
        };
        let runs = g.runs();
        assert_eq!(runs.len(), 2 * 2 * 3 * 2);
        for r in &runs {
            let owners = (1..=3).filter(|&k| Shard { k, n: 3 }.takes(r, 2)).count();
            assert_eq!(owners, 1);
        }
        // Policies share a mission's seed; missions do not share seeds.
        assert_eq!(runs[0].seed, runs[1].seed);
        assert_ne!(runs[0].seed, runs[2].seed);
        // The missions of the study before the cost-model axis existed keep their seeds.
        assert_eq!(runs[0].seed, PINNED_T10_C50_R05);
        assert!(Shard::parse("0/3").is_err() && Shard::parse("4/3").is_err());
        assert_eq!(Shard::parse("2/3"), Ok(Shard { k: 2, n: 3 }));
    }
}

#[cfg(test)]
mod slurm_tests {
    use super::Shard;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn array_tasks_map_to_shards_from_any_first_id() {
        let s = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "5"),
        ]));
        assert_eq!(s, Ok(Shard { k: 3, n: 3 }));
        let s = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]));
        assert_eq!(s, Ok(Shard { k: 1, n: 4 }));
    }

    #[test]
    fn outside_an_array_or_with_gaps_it_refuses() {
        let e = Shard::from_slurm(env(&[])).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_ID"), "{e}");
        let e = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]))
        .unwrap_err();
        assert!(e.contains("step"), "{e}");
        let e = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]))
        .unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_ID"), "{e}");
    }
}
