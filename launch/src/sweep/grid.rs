//! The study's grid: axes parsed from the command line, the missions they span, the seed of
//! each mission, and the share of runs a shard takes.
//!
//! A mission is a cell (targets, capacity, ratio, cost scale) and a seed index; a run is a
//! mission flown with one policy. The scenario seed comes from the cell and the seed index
//! only, never from the policy, so every policy flies the same missions and differences are
//! paired. Runs are numbered in one fixed order, which is what makes shards, merges and any
//! thread count give the same files.

use super::base::FileBase;
use planner_core::{Policy, SplitMix64};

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
}

/// Parameters every mission of a study shares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fixed {
    /// m, side of the square area.
    pub area: f64,
    /// s per tick.
    pub dt: f64,
    /// The declared priors (expected cost, reserve) as a multiple of the true figures: 1 is an
    /// operator who knows the cost model, 0.5 one who expects half of it. `None` (a user's
    /// scenario as the base, no `--prior-bias`): the file's own `[planner]` priors.
    pub prior_bias: Option<f64>,
    /// The base file's `seed`, mixed into every mission's seed (`None` for the built-in square).
    pub base_seed: Option<u64>,
}

/// The axes of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub targets: Vec<u32>,
    pub capacity: Vec<f64>,
    pub ratio: Vec<f64>,
    pub cost_scale: Vec<f64>,
    pub seeds: u32,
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
                        out.push(Cell {
                            targets,
                            capacity,
                            ratio,
                            cost_scale,
                        });
                    }
                }
            }
        }
        out
    }

    pub fn missions(&self) -> usize {
        self.cells().len() * self.seeds as usize
    }

    /// Every run in the study's order: cell, then seed, then policy.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut out = Vec::with_capacity(self.missions() * self.policies.len());
        for cell in self.cells() {
            for seed_index in 0..self.seeds {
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

/// The scenario seed of a mission: a hash of the cell, the area, the base file's seed (if any)
/// and the seed index — never the policy, the tick or the priors, so studies that vary only
/// those fly the same missions.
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

    #[test]
    fn shards_partition_the_runs() {
        let g = Grid {
            targets: vec![10, 20],
            capacity: vec![50.0],
            ratio: vec![0.5, 1.0],
            cost_scale: vec![0.25],
            seeds: 3,
            policies: vec![Policy::Paper, Policy::Tether],
            baseline: Policy::Paper,
            fixed: Fixed {
                area: 50.0,
                dt: 0.1,
                prior_bias: Some(1.0),
                base_seed: None,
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
