//! `tether sweep` as a user runs it: the files, their contracts, reproducibility across
//! threads, shards merged byte for byte, rows equal to `tether sim`, and bad flags.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use tests::{stderr, stdout, tether};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("sweep")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small grid that still exercises every policy and both ends of each axis.
const GRID: [&str; 10] = [
    "--targets",
    "5,25",
    "--capacity",
    "50,200",
    "--ratio",
    "0.2,1.0",
    "--seeds",
    "3",
    "--cost-scale",
    "0.25",
];

/// Everything a whole study writes.
const FILES: [&str; 7] = [
    "runs.csv",
    "summary.csv",
    "paired.csv",
    "mission_time_vs_targets.svg",
    "replans_vs_capacity.svg",
    "reassignments_vs_ratio.svg",
    "success_rate_vs_targets.svg",
];

fn sweep(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["sweep"];
    args.extend(GRID);
    args.extend(extra);
    args.extend(["--out", out.to_str().unwrap()]);
    let o = tether!(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

/// runs.csv as rows of column -> value (comment lines dropped).
fn rows(path: &Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            let f = split_csv(l);
            assert_eq!(f.len(), header.len(), "{l}");
            header.iter().cloned().zip(f).collect()
        })
        .collect()
}

/// Splits a CSV line with RFC 4180 quoting (as any CSV reader would).
fn split_csv(line: &str) -> Vec<String> {
    let (mut out, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut field)),
            (c, _) => field.push(c),
        }
    }
    out.push(field);
    out
}

#[test]
fn a_small_study_writes_every_file_and_compares_the_policies() {
    let out = dir("small");
    let o = sweep(&out, &[]);
    let text = stdout(&o);
    // Headline table and the speed line.
    assert!(text.contains("| policy | runs | success |"), "{text}");
    let last = text.lines().last().unwrap();
    assert!(
        last.starts_with("120 runs (24 missions x 5 policies)") && last.contains("missions/s"),
        "{last}"
    );
    for f in FILES {
        let p = out.join(f);
        let body = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{f}: {e}"));
        if f.ends_with(".csv") {
            assert!(body.starts_with("# tether sweep"), "{f}");
            assert!(body.contains("\n# dt: 0.1 s\n"), "{f}");
            assert!(
                body.contains("\n# command: tether sweep --targets 5,25 "),
                "{f}"
            );
        } else {
            assert!(body.starts_with("<svg"), "{f}");
            for p in ["paper", "offline", "reserve", "clairvoyant", "tether"] {
                assert!(
                    body.contains(&format!(">\n{p}\n</text>"))
                        || body.contains(&format!(">\n{p} (no completed runs)\n</text>")),
                    "{f}: legend lacks {p}"
                );
            }
            assert!(
                body.contains("(s)") || body.contains("(%)") || body.contains("per mission"),
                "{f}: no unit"
            );
        }
    }
    let runs = rows(&out.join("runs.csv"));
    assert_eq!(runs.len(), 120);
    let count = |policy: &str, pred: &dyn Fn(&HashMap<String, String>) -> bool| {
        runs.iter()
            .filter(|r| r["policy"] == policy && pred(r))
            .count()
    };
    // Without Phase 2 the UAV runs dry; the world records it as a failure.
    assert!(count("offline", &|r| r["fuel_depletions"] == "1") > 0);
    assert!(
        count("offline", &|r| r["status"] == "failed"
            && r["reason"].starts_with("fuel depletion"))
            > 0
    );
    // Every replanning policy: no depletion, every mission completed.
    for p in ["paper", "reserve", "clairvoyant", "tether"] {
        assert_eq!(count(p, &|r| r["fuel_depletions"] != "0"), 0, "{p}");
        assert_eq!(count(p, &|r| r["status"] == "completed"), 24, "{p}");
    }
    // Policies share a mission's seed.
    for chunk in runs.chunks(5) {
        assert!(chunk.iter().all(|r| r["seed"] == chunk[0]["seed"]));
    }
    // summary.csv: one row per cell and policy.
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(
        summary.lines().filter(|l| !l.starts_with('#')).count(),
        1 + 8 * 5
    );
}

#[test]
fn threads_do_not_change_a_byte_and_shards_merge_into_the_same_files() {
    let one = dir("threads1");
    let two = dir("threads2");
    sweep(
        &one,
        &["--threads", "1", "--policy", "paper,tether,offline"],
    );
    sweep(
        &two,
        &["--threads", "2", "--policy", "paper,tether,offline"],
    );
    for f in FILES {
        assert_eq!(
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(two.join(f)).unwrap(),
            "{f} depends on the thread count"
        );
    }
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let d = dir(&format!("shard{k}"));
            let o = sweep(
                &d,
                &[
                    "--policy",
                    "paper,tether,offline",
                    "--shard",
                    &format!("{k}/3"),
                ],
            );
            assert!(stdout(&o).contains(&format!("shard {k}/3")));
            assert!(!d.join("summary.csv").exists());
            d
        })
        .collect();
    let merged = dir("merged");
    let o = tether!(&[
        "sweep",
        "--merge",
        shards[2].to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in FILES {
        assert_eq!(
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
            "{f}: merged shards differ from one run"
        );
    }
    // A missing shard is refused, naming what is there.
    let o = tether!(&[
        "sweep",
        "--merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        dir("bad_merge").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("1/3, 2/3"), "{}", stderr(&o));
    // Grid flags make no sense with --merge.
    let o = tether!(&[
        "sweep",
        "--merge",
        shards[0].to_str().unwrap(),
        "--targets",
        "5",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn each_row_is_what_tether_sim_gives() {
    let out = dir("rows");
    let scen = dir("rows_scenarios");
    sweep(&out, &["--write-scenarios", scen.to_str().unwrap()]);
    let runs = rows(&out.join("runs.csv"));
    // A few rows of every policy, across the grid.
    for r in runs.iter().step_by(7) {
        let file = scen.join(format!(
            "t{}-c{}-r{}-s{}-{}.toml",
            r["targets"], r["capacity"], r["ratio"], r["cost_scale"], r["seed_index"]
        ));
        let o = tether!(&["sim", file.to_str().unwrap(), "--policy", &r["policy"]]);
        let s: serde_json::Value =
            serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
        for key in [
            "status",
            "processed",
            "uav_distance",
            "ugv_distance",
            "mission_time",
            "rendezvous",
            "site_updates",
            "backtracks",
            "deferred",
            "abandoned",
            "min_fuel",
            "fuel_depletions",
            "ticks",
        ] {
            let v = match &s[key] {
                serde_json::Value::String(x) => x.clone(),
                other => other.to_string(),
            };
            let want: f64 = r[key].parse().unwrap_or(f64::NAN);
            let got: f64 = v.parse().unwrap_or(f64::NAN);
            // serde_json parses floats to within an ulp (no float_roundtrip): compare to 1e-12.
            assert!(
                v == r[key] || (want - got).abs() <= 1e-12 * want.abs().max(1.0),
                "run {} ({}) {key}: sweep {} sim {v}",
                r["run"],
                r["policy"],
                r[key]
            );
        }
    }
}

#[test]
fn bad_flags_are_usage_errors_naming_the_flag() {
    for (args, says) in [
        (vec!["sweep", "--targets", "0"], "--targets"),
        (vec!["sweep", "--targets", "10..5:1"], "--targets"),
        (vec!["sweep", "--ratio", "0.2..1.0"], "needs a step"),
        (vec!["sweep", "--capacity=-50"], "--capacity"),
        (vec!["sweep", "--policy", "paper,greedy"], "unknown policy"),
        (vec!["sweep", "--seeds", "0"], "--seeds"),
        (vec!["sweep", "--shard", "4/3"], "--shard"),
        (vec!["sweep", "--dt", "0"], "--dt"),
    ] {
        let o = tether!(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
}
