//! Regression bounds on real TSPLIB instances with the deterministic mission budget. The bounds
//! are generous: they guard correctness (a broken move shows as a large gap), not speed.

use planner_core::tsp::{self, StopRule, TsplibEuc2d};
use planner_core::tsplib::parse_tsplib;
use tests::shared_dir;

fn optimum(dir: &std::path::Path, name: &str) -> f64 {
    let text = std::fs::read_to_string(dir.join("tsplib/optimal.txt")).unwrap();
    text.lines()
        .find_map(|l| {
            let (n, v) = l.split_once(':')?;
            (n.trim() == name).then(|| v.trim().parse().unwrap())
        })
        .unwrap()
}

fn check(name: &str, max_gap: f64) {
    let Some(dir) = shared_dir() else { return };
    let inst =
        parse_tsplib(&std::fs::read_to_string(dir.join(format!("tsplib/{name}.tsp"))).unwrap())
            .unwrap();
    let metric = TsplibEuc2d::new(&inst.points);
    let r = tsp::solve(
        &metric,
        1,
        StopRule::Kicks(tsp::mission_kicks(inst.points.len())),
    );
    let mut seen = vec![false; inst.points.len()];
    assert!(
        r.order
            .iter()
            .all(|&c| !std::mem::replace(&mut seen[c], true))
    );
    assert!(seen.iter().all(|&s| s), "{name}: not a permutation");
    assert_eq!(r.length, tsp::tour_length(&metric, &r.order));
    let opt = optimum(&dir, name);
    let gap = r.length / opt - 1.0;
    assert!(
        gap >= 0.0,
        "{name}: {} beats the proven optimum {opt}: metric is wrong",
        r.length
    );
    assert!(
        gap <= max_gap,
        "{name}: {} is {:.2}% over {opt}",
        r.length,
        gap * 100.0
    );
}

#[test]
fn eil51_within_3_percent() {
    check("eil51", 0.03);
}

#[test]
fn berlin52_within_3_percent() {
    check("berlin52", 0.03);
}

#[test]
fn kroa100_within_3_percent() {
    check("kroA100", 0.03);
}

#[test]
fn every_shared_instance_parses() {
    let Some(dir) = shared_dir() else { return };
    let mut count = 0;
    for entry in std::fs::read_dir(dir.join("tsplib")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "tsp") {
            let inst = parse_tsplib(&std::fs::read_to_string(&p).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(inst.points.len() >= 51);
            count += 1;
        }
    }
    assert!(count >= 14, "found {count} instances");
}
