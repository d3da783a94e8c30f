//! `tether sweep-diff A B`: how much two studies that fly the same missions differ, policy by
//! policy. A mission's seed depends on its cell and index, never on the tick, the priors or the
//! tether knobs (docs/sweep.md), so two studies that change one of those pair run for run by
//! (seed, policy); the table says how far each policy's mean moved and which mission moved most.
//! It is what docs/phase2.md's tick study is printed with.

use super::record::Record;
use crate::cli::SweepDiffArgs;
use crate::exit::{CliError, EXIT_OK};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// % a mission must move by to be counted as moved.
const MOVED_PCT: f64 = 5.0;

/// One row of the table: a policy (or the optimum) across the two studies.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    name: String,
    /// Missions completed in both.
    paired: usize,
    mean_a: f64,
    mean_b: f64,
    /// Missions completed in one study only.
    status_changed: usize,
    /// Missions whose time moved by more than [`MOVED_PCT`].
    moved: usize,
    /// The largest move, % of A's time, with the mission.
    worst: Option<(f64, Mission)>,
}

#[derive(Debug, Clone, PartialEq)]
struct Mission {
    targets: u32,
    capacity: f64,
    ratio: f64,
    seed_index: u32,
    a: f64,
    b: f64,
}

impl Row {
    fn change_pct(&self) -> f64 {
        (self.mean_b / self.mean_a - 1.0) * 100.0
    }
}

/// One mission's run in A (its parameters) and the times (s) in A and B.
type Pair<'a> = (&'a Record, f64, f64);

/// Times of both studies for one name, each with its mission.
fn row(name: &str, pairs: &[Pair], status_changed: usize) -> Row {
    let n = pairs.len();
    let mean = |f: fn(&Pair) -> f64| pairs.iter().map(f).sum::<f64>() / n as f64;
    let pct = |p: &Pair| (p.2 / p.1 - 1.0) * 100.0;
    let worst = pairs
        .iter()
        .max_by(|x, y| pct(x).abs().total_cmp(&pct(y).abs()))
        .map(|p| {
            let r = p.0;
            let m = Mission {
                targets: r.targets,
                capacity: r.capacity,
                ratio: r.ratio,
                seed_index: r.seed_index,
                a: p.1,
                b: p.2,
            };
            (pct(p), m)
        });
    Row {
        name: name.to_string(),
        paired: n,
        mean_a: mean(|p| p.1),
        mean_b: mean(|p| p.2),
        status_changed,
        moved: pairs.iter().filter(|p| pct(p).abs() > MOVED_PCT).count(),
        worst,
    }
}

/// Every policy's row, in the first study's order, then the optimum's.
fn rows(a: &[Record], b: &[Record]) -> Vec<Row> {
    let by_key: BTreeMap<(u64, String), &Record> = b
        .iter()
        .map(|r| ((r.seed, r.policy.to_string()), r))
        .collect();
    let mut order: Vec<String> = Vec::new();
    // Per policy: the pairs completed in both, and the missions completed in one only.
    let mut pairs: BTreeMap<String, (Vec<Pair>, usize)> = BTreeMap::new();
    let mut optimum: BTreeMap<u64, Pair> = BTreeMap::new();
    for ra in a {
        let name = ra.policy.to_string();
        let Some(rb) = by_key.get(&(ra.seed, name.clone())) else {
            continue;
        };
        if !order.contains(&name) {
            order.push(name.clone());
        }
        let entry = pairs.entry(name).or_default();
        match (ra.completed(), rb.completed()) {
            (true, true) => entry.0.push((ra, ra.mission_time, rb.mission_time)),
            (false, false) => {}
            _ => entry.1 += 1,
        }
        if ra.optimum.is_finite() && rb.optimum.is_finite() {
            optimum.insert(ra.seed, (ra, ra.optimum, rb.optimum));
        }
    }
    let mut out: Vec<Row> = order
        .iter()
        .map(|name| {
            let (p, changed) = &pairs[name];
            row(name, p, *changed)
        })
        .filter(|r| r.paired > 0)
        .collect();
    let opt: Vec<_> = optimum.into_values().collect();
    if !opt.is_empty() {
        out.push(row("optimum", &opt, 0));
    }
    out
}

fn read(dir: &std::path::Path) -> Result<Vec<Record>, CliError> {
    let path = if dir.is_dir() {
        dir.join("runs.csv")
    } else {
        dir.to_path_buf()
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::Input(format!("cannot read {}: {e}", path.display())))?;
    super::parse_runs(&path, &text).map_err(CliError::Input)
}

/// The dt of a study's runs, if they share one.
fn dt(records: &[Record]) -> String {
    match records.first() {
        Some(r) if records.iter().all(|x| x.dt == r.dt) => format!("dt {} s", r.dt),
        _ => "mixed dt".into(),
    }
}

pub fn run(args: &SweepDiffArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let (a, b) = (read(&args.a)?, read(&args.b)?);
    let table = rows(&a, &b);
    if table.is_empty() {
        return Err(CliError::Input(format!(
            "{} and {} share no completed mission (pairs are by seed and policy: studies of the same grid and seeds)",
            args.a.display(),
            args.b.display()
        )));
    }
    let mut s = String::new();
    let missions = table.iter().map(|r| r.paired).max().unwrap_or(0);
    let _ = writeln!(
        s,
        "A = {} ({}), B = {} ({}): up to {missions} missions paired per policy",
        args.a.display(),
        dt(&a),
        args.b.display(),
        dt(&b)
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "| policy | paired | A mean (s) | B mean (s) | mean moved | missions moved > {MOVED_PCT} % | completed in one only | the mission that moved most |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for r in &table {
        let worst = match &r.worst {
            Some((pct, m)) => format!(
                "{pct:+.1} %: {} targets, capacity {}, ratio {}, seed index {} ({:.1} -> {:.1} s)",
                m.targets, m.capacity, m.ratio, m.seed_index, m.a, m.b
            ),
            None => "-".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.1} | {:+.2} % | {} | {} | {worst} |",
            r.name,
            r.paired,
            r.mean_a,
            r.mean_b,
            r.change_pct(),
            r.moved,
            r.status_changed
        );
    }
    out.write_all(s.as_bytes())
        .map_err(|e| CliError::Input(format!("cannot write the table: {e}")))?;
    if let Some(path) = &args.out {
        std::fs::write(path, csv(&table))
            .map_err(|e| CliError::Input(format!("cannot write {}: {e}", path.display())))?;
    }
    Ok(EXIT_OK)
}

/// The table as CSV (docs/sweep.md, "Comparing two studies").
fn csv(table: &[Row]) -> String {
    let mut s = String::from(
        "policy,paired,mean_a,mean_b,mean_change_pct,moved_over_5pct,completed_in_one_only,worst_change_pct,worst_targets,worst_capacity,worst_ratio,worst_seed_index,worst_a,worst_b\n",
    );
    for r in table {
        let w = match &r.worst {
            Some((pct, m)) => format!(
                "{pct},{},{},{},{},{},{}",
                m.targets, m.capacity, m.ratio, m.seed_index, m.a, m.b
            ),
            None => ",,,,,,".into(),
        };
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{w}",
            r.name,
            r.paired,
            r.mean_a,
            r.mean_b,
            r.change_pct(),
            r.moved,
            r.status_changed
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(seed: u64, policy: &str, time: f64, status: &str) -> Record {
        let line = format!(
            "0,10,50,0.2,0.25,50,0.1,{seed},{seed},{policy},{status},r,10,0,1,1,{time},1,1,0,0,0,1,0,1,0,0,0,0,{},1,uniform",
            time * 0.9
        );
        Record::from_csv(&line).unwrap()
    }

    #[test]
    fn pairs_by_seed_and_policy_and_finds_the_mission_that_moved_most() {
        let a = [
            rec(1, "paper", 100.0, "completed"),
            rec(2, "paper", 200.0, "completed"),
            rec(3, "paper", 300.0, "completed"),
            rec(1, "tether", 90.0, "completed"),
        ];
        let b = [
            rec(2, "paper", 260.0, "completed"),
            rec(1, "paper", 101.0, "completed"),
            rec(3, "paper", 300.0, "failed"),
            rec(1, "tether", 90.0, "completed"),
        ];
        let t = rows(&a, &b);
        assert_eq!(t.len(), 3, "{t:?}");
        let paper = &t[0];
        assert_eq!(
            (paper.name.as_str(), paper.paired, paper.status_changed),
            ("paper", 2, 1)
        );
        assert!((paper.mean_a - 150.0).abs() < 1e-9 && (paper.mean_b - 180.5).abs() < 1e-9);
        assert_eq!(paper.moved, 1);
        let (pct, m) = paper.worst.clone().unwrap();
        assert!((pct - 30.0).abs() < 1e-9 && m.seed_index == 2);
        assert_eq!(t[1].change_pct(), 0.0);
        assert_eq!(t[2].name, "optimum");
    }
}
