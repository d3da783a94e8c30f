//! Means, standard deviations and 95% confidence intervals, per cell and policy (summary.csv)
//! and per policy over the whole study (the headline table), with paired differences against
//! a baseline policy (`paper` by default) on the same missions.

use super::grid::CostModel;
use super::record::{Record, quote};
use planner_core::Policy;
use std::collections::BTreeMap;
use std::fmt::Write;

/// Sample statistics of a set of values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n - 1); 0 for one value.
    pub std: f64,
    /// Half-width of the 95% confidence interval of the mean (Student's t); NaN for one value.
    pub ci95: f64,
}

impl Stat {
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Stat> {
        let v: Vec<f64> = values.into_iter().collect();
        let n = v.len();
        if n == 0 {
            return None;
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        // One value gives no interval: NaN, a blank field in the CSVs.
        let ci95 = if n > 1 {
            t975(n - 1) * std / (n as f64).sqrt()
        } else {
            f64::NAN
        };
        Some(Stat { n, mean, std, ci95 })
    }
}

/// Student's t quantile 0.975 for `dof` degrees of freedom.
pub fn t975(dof: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match dof {
        0 => f64::NAN,
        1..=30 => T[dof - 1],
        31..=60 => 2.000,
        61..=120 => 1.980,
        _ => 1.960,
    }
}

/// Rounds for the summary files: 6 significant decimals are plenty for means of this kind.
fn r(x: f64) -> String {
    if x.is_finite() {
        let v = (x * 1e6).round() / 1e6;
        // -0 prints as "-0"; keep it "0".
        if v == 0.0 { "0".into() } else { v.to_string() }
    } else {
        String::new()
    }
}

fn stat_fields(s: Option<Stat>) -> [String; 3] {
    match s {
        Some(s) => [r(s.mean), r(s.std), r(s.ci95)],
        None => [String::new(), String::new(), String::new()],
    }
}

/// Groups records by cell (in study order) and policy.
struct Groups<'a> {
    /// cell index -> policy -> records (seed order).
    cells: Vec<BTreeMap<Policy, Vec<&'a Record>>>,
    /// The cell's parameters, for the row.
    heads: Vec<&'a Record>,
}

fn group<'a>(records: &'a [Record], policies: &[Policy]) -> Groups<'a> {
    let mut cells: Vec<BTreeMap<Policy, Vec<&Record>>> = Vec::new();
    let mut heads = Vec::new();
    let per_cell_key = |r: &Record| {
        (
            r.targets,
            r.capacity.to_bits(),
            r.ratio.to_bits(),
            r.cost_scale.to_bits(),
            r.cost_model,
        )
    };
    let mut last = None;
    for rec in records {
        let k = per_cell_key(rec);
        if last != Some(k) {
            last = Some(k);
            cells.push(policies.iter().map(|&p| (p, Vec::new())).collect());
            heads.push(rec);
        }
        cells
            .last_mut()
            .expect("pushed")
            .entry(rec.policy)
            .or_default()
            .push(rec);
    }
    Groups { cells, heads }
}

/// Paired differences of mission time (s) of `policy` against the baseline's runs `base`, over
/// the missions both completed.
fn paired(of: &[&Record], base: &[&Record]) -> Option<Stat> {
    // Within a cell a mission is its seed index.
    let base: BTreeMap<u32, f64> = base
        .iter()
        .filter(|r| r.completed())
        .map(|r| (r.seed_index, r.mission_time))
        .collect();
    Stat::of(
        of.iter()
            .filter(|r| r.completed())
            .filter_map(|r| base.get(&r.seed_index).map(|b| r.mission_time - b)),
    )
}

pub const SUMMARY_COLUMNS: &str = "targets,capacity,ratio,cost_scale,policy,runs,completed,success_rate,fuel_depletions,\
mission_time_mean,mission_time_std,mission_time_ci95,\
uav_distance_mean,uav_distance_std,uav_distance_ci95,\
backtracks_mean,backtracks_std,backtracks_ci95,\
reassignments_mean,reassignments_std,reassignments_ci95,\
rendezvous_mean,rendezvous_std,rendezvous_ci95,\
paired_runs,mission_time_vs_paper_mean,mission_time_vs_paper_ci95,baseline,\
optimum_gap_pct_mean,optimum_gap_pct_ci95,cost_model";

/// The rows of summary.csv (without its header lines). The `vs_paper` columns pair with
/// `baseline` (named in the last column; `paper` unless `--baseline` says otherwise).
pub fn summary_rows(records: &[Record], policies: &[Policy], baseline: Policy) -> String {
    let g = group(records, policies);
    let mut out = String::new();
    for (cell, head) in g.cells.iter().zip(&g.heads) {
        let paper = cell.get(&baseline);
        for (&policy, rs) in cell {
            let runs = rs.len();
            let completed: Vec<&&Record> = rs.iter().filter(|r| r.completed()).collect();
            let mut f = vec![
                head.targets.to_string(),
                head.capacity.to_string(),
                head.ratio.to_string(),
                head.cost_scale.to_string(),
                policy.to_string(),
                runs.to_string(),
                completed.len().to_string(),
                r(completed.len() as f64 / runs.max(1) as f64),
                rs.iter()
                    .map(|r| r.fuel_depletions)
                    .sum::<u64>()
                    .to_string(),
            ];
            f.extend(stat_fields(Stat::of(
                completed.iter().map(|r| r.mission_time),
            )));
            f.extend(stat_fields(Stat::of(
                completed.iter().map(|r| r.uav_distance),
            )));
            f.extend(stat_fields(Stat::of(
                rs.iter().map(|r| r.backtracks as f64),
            )));
            f.extend(stat_fields(Stat::of(
                rs.iter().map(|r| r.reassignments() as f64),
            )));
            f.extend(stat_fields(Stat::of(
                rs.iter().map(|r| r.rendezvous as f64),
            )));
            match paper
                .filter(|_| policy != baseline)
                .and_then(|p| paired(rs, p))
            {
                Some(d) => f.extend([d.n.to_string(), r(d.mean), r(d.ci95)]),
                None => f.extend([String::new(), String::new(), String::new()]),
            }
            f.push(baseline.to_string());
            let gap = stat_fields(Stat::of(rs.iter().filter_map(|r| r.optimum_gap_pct())));
            f.extend([gap[0].clone(), gap[2].clone()]);
            f.push(head.cost_model.to_string());
            let _ = writeln!(
                out,
                "{}",
                f.iter().map(|s| quote(s)).collect::<Vec<_>>().join(",")
            );
        }
    }
    out
}

/// One policy's figures over the whole study.
#[derive(Debug, Clone, PartialEq)]
pub struct Headline {
    pub policy: Policy,
    pub runs: usize,
    pub completed: usize,
    pub success_rate: f64,
    pub depletions: u64,
    /// s, over completed runs.
    pub mission_time: Option<Stat>,
    pub backtracks: Option<Stat>,
    pub reassignments: Option<Stat>,
    pub rendezvous: Option<Stat>,
    /// Paired with the baseline over missions both completed: mission time difference (s), and
    /// the same as a percentage of the baseline's time.
    pub vs_base: Option<Stat>,
    pub vs_base_pct: Option<Stat>,
    /// Percent above each mission's optimum, over completed runs with one.
    pub optimum_gap_pct: Option<Stat>,
    /// Missions where this policy completed and the baseline did not, and the other way round.
    pub only_this: usize,
    pub only_base: usize,
}

pub fn headlines(records: &[Record], policies: &[Policy], baseline: Policy) -> Vec<Headline> {
    let mission = |r: &Record| r.run / policies.len();
    let paper: BTreeMap<usize, &Record> = records
        .iter()
        .filter(|r| r.policy == baseline)
        .map(|r| (mission(r), r))
        .collect();
    policies
        .iter()
        .map(|&policy| {
            let rs: Vec<&Record> = records.iter().filter(|r| r.policy == policy).collect();
            let done: Vec<&&Record> = rs.iter().filter(|r| r.completed()).collect();
            let pairs: Vec<(f64, f64)> = rs
                .iter()
                .filter_map(|r| {
                    let p = paper.get(&mission(r))?;
                    (r.completed() && p.completed()).then_some((r.mission_time, p.mission_time))
                })
                .collect();
            let has_paper = !paper.is_empty() && policy != baseline;
            Headline {
                policy,
                runs: rs.len(),
                completed: done.len(),
                success_rate: done.len() as f64 / rs.len().max(1) as f64,
                depletions: rs.iter().map(|r| r.fuel_depletions).sum(),
                mission_time: Stat::of(done.iter().map(|r| r.mission_time)),
                backtracks: Stat::of(rs.iter().map(|r| r.backtracks as f64)),
                reassignments: Stat::of(rs.iter().map(|r| r.reassignments() as f64)),
                rendezvous: Stat::of(rs.iter().map(|r| r.rendezvous as f64)),
                vs_base: has_paper
                    .then(|| Stat::of(pairs.iter().map(|(a, b)| a - b)))
                    .flatten(),
                vs_base_pct: has_paper
                    .then(|| Stat::of(pairs.iter().map(|(a, b)| 100.0 * (a - b) / b)))
                    .flatten(),
                optimum_gap_pct: Stat::of(rs.iter().filter_map(|r| r.optimum_gap_pct())),
                only_this: rs
                    .iter()
                    .filter(|r| {
                        r.completed() && paper.get(&mission(r)).is_some_and(|p| !p.completed())
                    })
                    .count(),
                only_base: rs
                    .iter()
                    .filter(|r| {
                        !r.completed() && paper.get(&mission(r)).is_some_and(|p| p.completed())
                    })
                    .count(),
            }
        })
        .collect()
}

/// The headline table as Markdown (what the README's results section shows). A mean of one
/// value has no confidence interval: it is printed alone.
pub fn headline_table(h: &[Headline], baseline: Policy) -> String {
    let mut s = format!(
        "| policy | runs | success | fuel depletions | mission time (s) | vs {baseline}, paired | replans / mission | reassignments / mission | rendezvous / mission | above the optimum |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let m = |x: Option<Stat>, d: usize| {
        x.map_or("-".to_string(), |s| {
            if s.ci95.is_finite() {
                format!("{:.*} ± {:.*}", d, s.mean, d, s.ci95)
            } else {
                format!("{:.*}", d, s.mean)
            }
        })
    };
    for x in h {
        let vs = match (x.vs_base, x.vs_base_pct) {
            (Some(a), Some(p)) if p.ci95.is_finite() => format!(
                "{:+.1} s ({:+.1} % ± {:.1}) on {}",
                a.mean, p.mean, p.ci95, a.n
            ),
            (Some(a), Some(p)) => format!("{:+.1} s ({:+.1} %) on {}", a.mean, p.mean, a.n),
            _ => "-".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} % | {} | {} | {} | {} | {} | {} | {} |",
            x.policy,
            x.runs,
            100.0 * x.success_rate,
            x.depletions,
            m(x.mission_time, 1),
            vs,
            m(x.backtracks, 2),
            m(x.reassignments, 2),
            m(x.rendezvous, 2),
            x.optimum_gap_pct
                .map_or("-".to_string(), |g| format!("{} %", m(Some(g), 1))),
        );
    }
    s
}

pub const PAIRED_COLUMNS: &str = "policy,axis,value,missions,mission_time_vs_paper_pct_mean,mission_time_vs_paper_pct_ci95,slower_than_paper,baseline";

/// paired.csv: every policy against the baseline (named in the last column; the `vs_paper`
/// columns keep their names) on the missions both completed, split by each axis value: where a
/// policy wins and where it does not.
pub fn paired_rows(records: &[Record], policies: &[Policy], baseline: Policy) -> String {
    let mut out = String::new();
    if !policies.contains(&baseline) {
        return out;
    }
    let per = policies.len();
    let paper: BTreeMap<usize, &Record> = records
        .iter()
        .filter(|r| r.policy == baseline)
        .map(|r| (r.run / per, r))
        .collect();
    type Axis = (&'static str, fn(&Record) -> f64);
    // A cost model's value is its place in the model list, printed as its name.
    let axes: [Axis; 6] = [
        ("all", |_| 0.0),
        ("targets", |r| r.targets as f64),
        ("capacity", |r| r.capacity),
        ("ratio", |r| r.ratio),
        ("cost_scale", |r| r.cost_scale),
        ("cost_model", |r| r.cost_model as u8 as f64),
    ];
    for &policy in policies.iter().filter(|&&p| p != baseline) {
        for (axis, value) in axes {
            let mut groups: BTreeMap<u64, (f64, Vec<f64>)> = BTreeMap::new();
            for r in records
                .iter()
                .filter(|r| r.policy == policy && r.completed())
            {
                let Some(p) = paper.get(&(r.run / per)).filter(|p| p.completed()) else {
                    continue;
                };
                let v = value(r);
                groups
                    .entry(v.to_bits())
                    .or_insert((v, Vec::new()))
                    .1
                    .push(100.0 * (r.mission_time - p.mission_time) / p.mission_time);
            }
            let mut rows: Vec<&(f64, Vec<f64>)> = groups.values().collect();
            rows.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (v, d) in rows {
                let s = Stat::of(d.iter().copied()).expect("a group is never empty");
                let _ = writeln!(
                    out,
                    "{policy},{axis},{},{},{},{},{},{baseline}",
                    match axis {
                        "all" => "all".to_string(),
                        "cost_model" => model_name(*v),
                        _ => v.to_string(),
                    },
                    s.n,
                    r(s.mean),
                    r(s.ci95),
                    d.iter().filter(|x| **x > 0.0).count()
                );
            }
        }
    }
    out
}

/// The name of the cost model at `index` in [`CostModel`]'s declaration order.
fn model_name(index: f64) -> String {
    CostModel::EVERY
        .into_iter()
        .find(|m| *m as u8 as f64 == index)
        .map_or(String::new(), |m| m.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_a_small_sample() {
        let s = Stat::of([1.0, 2.0, 3.0]).unwrap();
        assert_eq!(s.mean, 2.0);
        assert_eq!(s.std, 1.0);
        assert!((s.ci95 - 4.303 / 3f64.sqrt()).abs() < 1e-12);
        assert!(Stat::of([5.0]).unwrap().ci95.is_nan());
        assert!(Stat::of(std::iter::empty()).is_none());
    }
}
