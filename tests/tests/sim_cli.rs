//! `tether sim` and `tether check` as a user runs them.

use serde_json::Value;
use tests::{out_dir, stderr, stdout, summary, tether, workspace_root};

const KEYS: [&str; 21] = [
    "status",
    "reason",
    "targets",
    "processed",
    "unserviceable",
    "uav_distance",
    "ugv_distance",
    "mission_time",
    "rendezvous",
    "site_updates",
    "backtracks",
    "deferred",
    "deferred_targets",
    "abandoned",
    "skipped",
    "min_fuel",
    "fuel_depletions",
    "ticks",
    "wall_ms",
    "version",
    "rejected_commands",
];

#[test]
fn the_paper_mission_completes_with_replanning_and_passes_the_checker() {
    let log = out_dir!("sim_cli").join("paper.jsonl");
    let o = tether!(&[
        "sim",
        "scenarios/paper.toml",
        "--events",
        log.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = summary(&o);
    for k in KEYS {
        assert!(s.get(k).is_some(), "summary misses {k}: {s}");
    }
    assert_eq!(s["status"], "completed");
    assert_eq!(s["processed"], 10);
    assert_eq!(s["fuel_depletions"], 0);
    assert!(
        s["backtracks"].as_u64().unwrap() >= 1,
        "the paper scenario must force backtracking: {s}"
    );
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.lines().any(|l| l.contains(r#""reason":"backtrack""#)));
    // deferred counts events, deferred_targets the distinct targets among them.
    let deferred: std::collections::BTreeSet<u64> = text
        .lines()
        .filter(|l| l.contains(r#""kind":"target_deferred""#))
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["target"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert!(!deferred.is_empty(), "the paper mission defers targets");
    assert_eq!(s["deferred_targets"], deferred.len() as u64, "{s}");
    assert!(
        s["deferred"].as_u64().unwrap() > deferred.len() as u64,
        "{s}"
    );
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}{}", stdout(&c), stderr(&c));
    assert!(stdout(&c).contains("check: ok"), "{}", stdout(&c));
}

#[test]
fn same_seed_same_log_byte_for_byte() {
    let (a, b) = (
        out_dir!("sim_cli").join("det_a.jsonl"),
        out_dir!("sim_cli").join("det_b.jsonl"),
    );
    for p in [&a, &b] {
        let o = tether!(&[
            "sim",
            "scenarios/paper.toml",
            "--seed",
            "7",
            "--events",
            p.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn halving_dt_changes_mission_time_by_well_under_one_percent() {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap();
    let mut times = Vec::new();
    for dt in ["0.05", "0.025"] {
        let p = out_dir!("sim_cli").join(format!("dt_{dt}.toml"));
        std::fs::write(&p, text.replace("dt = 0.05", &format!("dt = {dt}"))).unwrap();
        let o = tether!(&["sim", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        times.push(summary(&o)["mission_time"].as_f64().unwrap());
    }
    let change = (times[1] / times[0] - 1.0).abs();
    assert!(
        change < 0.005,
        "mission_time {} s at dt 0.05 vs {} s at dt 0.025: {:.3}%",
        times[0],
        times[1],
        change * 100.0
    );
}

#[test]
fn a_partial_mission_exits_1_and_its_log_still_checks() {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap();
    let body = text.replace(
        "model = \"uniform\"\nmin = 2.0\nmax = 12.0",
        "model = \"fixed\"\nvalues = [2.0, 2.0, 80.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]",
    );
    let p = out_dir!("sim_cli").join("partial.toml");
    std::fs::write(&p, body).unwrap();
    let log = out_dir!("sim_cli").join("partial.jsonl");
    let o = tether!(&[
        "sim",
        p.to_str().unwrap(),
        "--events",
        log.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let s = summary(&o);
    assert_eq!(s["status"], "partial");
    assert_eq!(s["unserviceable"], 1);
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
}

#[test]
fn check_rejects_a_tampered_log_and_garbage() {
    let log = out_dir!("sim_cli").join("tamper_src.jsonl");
    assert!(
        tether!(&[
            "sim",
            "scenarios/paper.toml",
            "--events",
            log.to_str().unwrap()
        ])
        .status
        .success()
    );
    let text = std::fs::read_to_string(&log).unwrap();
    // Teleport the UGV by 5 m in one tick.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let i = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.contains(r#""kind":"ugv""#))
        .nth(500)
        .unwrap()
        .0;
    let mut v: Value = serde_json::from_str(&lines[i]).unwrap();
    v["x"] = serde_json::json!(v["x"].as_f64().unwrap() + 5.0);
    lines[i] = v.to_string();
    let bad = out_dir!("sim_cli").join("tampered.jsonl");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let c = tether!(&["check", "--strict", bad.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(1));
    assert!(stdout(&c).contains("VIOLATION ugv_speed"), "{}", stdout(&c));

    let junk = out_dir!("sim_cli").join("junk.jsonl");
    std::fs::write(&junk, "{\"t\":0.0,\"kind\":\"mission_start\"}\nnot json\n").unwrap();
    let c = tether!(&["check", "--strict", junk.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(2));
    assert!(stderr(&c).contains("line 1"), "{}", stderr(&c));
}

#[test]
fn a_ugv_too_slow_to_turn_is_an_input_error() {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap();
    let p = out_dir!("sim_cli").join("slow_turn.toml");
    std::fs::write(&p, text.replace("turn_rate = 0.4", "turn_rate = 0.05")).unwrap();
    let o = tether!(&["sim", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("quarter turn"), "{}", stderr(&o));
}
