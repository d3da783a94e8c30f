//! The policies and the mission picture as a user meets them: `--policy` on plan, sim and run,
//! the `[planner]` table, the oracle refused outside the in-process engine, and `tether render`
//! / `--svg`.

use serde_json::Value;
use std::path::PathBuf;
use tests::{out_dir, stderr, stdout, summary, tether};

fn write(name: &str, text: &str) -> PathBuf {
    let p = out_dir!("policies").join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn every_policy_flies_the_paper_mission_and_its_log_checks() {
    for (policy, status) in [
        ("paper", "completed"),
        ("offline", "failed"),
        ("reserve", "completed"),
        ("clairvoyant", "completed"),
        ("tether", "completed"),
    ] {
        let log = out_dir!("policies").join(format!("paper-{policy}.jsonl"));
        let o = tether!(&[
            "sim",
            "scenarios/paper.toml",
            "--policy",
            policy,
            "--expected-cost",
            "7",
            "--events",
            log.to_str().unwrap(),
        ]);
        let s = summary(&o);
        assert_eq!(s["status"], status, "{policy}: {s}");
        assert_eq!(
            o.status.code(),
            Some(if status == "completed" { 0 } else { 1 })
        );
        let text = std::fs::read_to_string(&log).unwrap();
        let start: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
        assert_eq!(start["policy"], policy);
        assert_eq!(start["expected_cost"], 7.0);
        if policy == "offline" {
            assert_eq!(s["fuel_depletions"], 1);
            assert_eq!(s["backtracks"], 0);
            assert!(s["reason"].as_str().unwrap().starts_with("fuel depletion"));
        } else {
            // The checker knows nothing of policies: the same rules hold for every one.
            let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
            assert!(c.status.success(), "{policy}: {}", stdout(&c));
        }
    }
}

#[test]
fn tether_beats_paper_on_the_paper_mission() {
    let time = |policy: &str| {
        let s = summary(&tether!(&[
            "sim",
            "scenarios/paper.toml",
            "--policy",
            policy,
            "--expected-cost",
            "7",
        ]));
        s["mission_time"].as_f64().unwrap()
    };
    let (paper, tether_time) = (time("paper"), time("tether"));
    assert!(
        tether_time < paper,
        "tether {tether_time} s, paper {paper} s"
    );
}

#[test]
fn budgets_shape_phase1() {
    let segments = |extra: &[&str]| {
        let mut args = vec!["plan", "scenarios/paper.toml", "--json"];
        args.extend(extra);
        let o = tether!(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
        v["segments"].as_array().unwrap().clone()
    };
    let paper = segments(&[]);
    let reserve = segments(&["--policy", "reserve", "--reserve-per-target", "12"]);
    assert!(
        reserve.len() > paper.len(),
        "reserve {} segments, paper {}",
        reserve.len(),
        paper.len()
    );
    // The budget column: 12 fuel units per target of the segment, never more than its slack.
    for s in &reserve {
        let n = s["targets"].as_array().unwrap().len() as f64;
        let budget = s["budget"].as_f64().unwrap();
        assert!((budget - 12.0 * n).abs() < 1e-9, "{s}");
        assert!(budget <= s["slack"].as_f64().unwrap() + 1e-9, "{s}");
    }
    let o = tether!(&[
        "plan",
        "scenarios/paper.toml",
        "--policy",
        "reserve",
        "--reserve-per-target",
        "12"
    ]);
    assert!(stdout(&o).contains("budget (m)"), "{}", stdout(&o));
}

#[test]
fn the_oracle_never_leaves_the_in_process_engine() {
    let o = tether!(&["run", "scenarios/paper.toml", "--policy", "clairvoyant"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("only the in-process engine"),
        "{}",
        stderr(&o)
    );
    let o = tether!(&[
        "world",
        "scenarios/paper.toml",
        "--mission",
        "oracle",
        "--policy",
        "clairvoyant",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("clairvoyant"), "{}", stderr(&o));
}

#[test]
fn bad_policy_input_is_a_usage_error() {
    let o = tether!(&["sim", "scenarios/paper.toml", "--policy", "greedy"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown policy"), "{}", stderr(&o));
    let o = tether!(&["sim", "scenarios/paper.toml", "--policy", "reserve"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("planner.reserve_per_target"),
        "{}",
        stderr(&o)
    );
    let o = tether!(&["sim", "scenarios/paper.toml", "--expected-cost", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    let base =
        std::fs::read_to_string(tests::workspace_root().join("scenarios/paper.toml")).unwrap();
    let bad = write(
        "bad-policy.toml",
        &format!("{base}\n[planner]\npolicy = \"fast\"\n"),
    );
    let o = tether!(&["sim", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    let line = base.lines().count() + 3;
    assert!(
        e.contains("planner.policy") && e.contains(&format!(":{line}:10:")),
        "{e}"
    );
    let bad = write(
        "bad-prior.toml",
        &format!("{base}\n[planner]\nexpected_cost = -3.0\n"),
    );
    let o = tether!(&["sim", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("planner.expected_cost"),
        "{}",
        stderr(&o)
    );
    let o = tether!(&["sim", "scenarios/paper.toml", "--tether-extend=-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--tether-extend"), "{}", stderr(&o));
    let bad = write(
        "bad-extend.toml",
        &format!("{base}\n[planner]\ntether_margin = -0.5\n"),
    );
    let o = tether!(&["sim", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("planner.tether_margin"),
        "{}",
        stderr(&o)
    );
    for flag in [
        "--tether-shorten=-1",
        "--tether-patience=NaN",
        "--tether-lookahead=-3",
        "--tether-prior-weight=inf",
        "--tether-inline-retries=-1",
        "--tether-inline-retries=0.5",
        "--tether-bound-after=-1",
        "--tether-bound-after=2.5",
    ] {
        let o = tether!(&["sim", "scenarios/paper.toml", flag]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        let name = flag.split('=').next().unwrap();
        assert!(stderr(&o).contains(name), "{}", stderr(&o));
    }
    for field in [
        "tether_shorten",
        "tether_patience",
        "tether_lookahead",
        "tether_prior_weight",
        "tether_inline_retries",
        "tether_bound_after",
    ] {
        let bad = write(
            &format!("bad-{field}.toml"),
            &format!("{base}\n[planner]\n{field} = -2.0\n"),
        );
        let o = tether!(&["sim", bad.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{field}");
        assert!(
            stderr(&o).contains(&format!("planner.{field}")),
            "{}",
            stderr(&o)
        );
    }
    for field in ["tether_inline_retries", "tether_bound_after"] {
        let bad = write(
            &format!("bad-whole-{field}.toml"),
            &format!("{base}\n[planner]\n{field} = 1.5\n"),
        );
        let o = tether!(&["sim", bad.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{field}");
        let e = stderr(&o);
        let line = base.lines().count() + 3;
        assert!(
            e.contains(&format!("planner.{field}"))
                && e.contains("whole number")
                && e.contains(&format!(":{line}:")),
            "{e}"
        );
    }
}

/// A capacity-50 mission of the study's square (`tether sweep --write-scenarios` writes the
/// same): the paper's UAV, a UGV at `ugv_speed` m/s, `targets` random targets drawn from
/// `seed`, uniform costs with their mean declared, flown by `tether` at the study's 0.1 s tick.
fn study_mission(name: &str, seed: u64, ugv_speed: f64, targets: usize, max_time: f64) -> String {
    format!(
        r#"name = "{name}"
seed = {seed}
depot = [25.0, 25.0]
[area]
width = 50.0
height = 50.0
[uav]
speed = 2.0
fuel_capacity = 50.0
fuel_per_metre = 1.0
refuel_time = 10.0
[ugv]
speed = {ugv_speed:?}
turn_rate = 0.4
heading = 0.0
[targets]
random = {targets}
[processing]
model = "uniform"
min = 2.083333333333333
max = 12.5
on_abandon = "restart"
[planner]
policy = "tether"
expected_cost = 7.291666666666666
[sim]
dt = 0.1
max_time = {max_time:?}
"#
    )
}

/// One of the study's missions on which `tether` abandons a target once (10 targets, a UGV at
/// 0.6 m/s), written as `name`.toml in the test's folder.
fn one_abandonment(name: &str) -> PathBuf {
    let mission = study_mission(name, 2761556938970455618, 0.6, 10, 4838.0);
    write(&format!("{name}.toml"), &mission)
}

/// Rule 8: `tether` retries a target it abandoned as the first target of its next ordinary
/// segment, where the paper's rule (`--tether-inline-retries 0`) gives it a segment of its own
/// that lands on the target (a `site_update` with reason `retry`): one landing fewer here
/// (189.8 s against 221.5 s when written). Both logs pass the checker, and `mission_start`
/// records the setting only when given.
#[test]
fn tether_retries_an_abandoned_target_inside_its_next_segment() {
    let scenario = one_abandonment("one-abandonment");
    let scenario = scenario.to_str().unwrap();
    let retries = |log: &str| log.matches(r#""reason":"retry""#).count();
    let abandoned = |log: &str| log.matches(r#""kind":"processing_abandoned""#).count();
    let (inline, log) = fly_checked(scenario, "inline-default.jsonl", &[]);
    assert!(abandoned(&log) >= 1 && retries(&log) == 0, "{log}");
    assert!(
        !log.lines()
            .next()
            .unwrap()
            .contains("tether_inline_retries")
    );
    let (paper_rule, log) = fly_checked(
        scenario,
        "inline-0.jsonl",
        &["--tether-inline-retries", "0"],
    );
    assert!(abandoned(&log) >= 1 && retries(&log) >= 1, "{log}");
    let start = log.lines().next().unwrap();
    assert!(start.contains(r#""tether_inline_retries":0.0"#), "{start}");
    assert!(inline < paper_rule, "{inline} s against {paper_rule} s");
}

/// Rule 9: when `tether` moves its site on, it budgets no target ahead above the most one is
/// believed to cost — the declared `reserve_per_target`, or with none the largest cost seen
/// after three targets finished — where twice its estimate (14.6 units here) is more than any
/// of these costs (at most 12.5). On this study mission that keeps one landing fewer than
/// `--tether-bound-after 0` (5 stops and 189.8 s, against 6 and 203.7 s, when written), whether
/// the largest is declared or seen; every log passes the checker, and `mission_start` records
/// the setting only when given.
#[test]
fn tether_budgets_no_target_above_the_most_one_is_believed_to_cost() {
    let scenario = one_abandonment("bounded-costs");
    let scenario = scenario.to_str().unwrap();
    let stops = |log: &str| log.matches(r#""kind":"refuel_start""#).count();
    let (seen, log) = fly_checked(scenario, "bound-seen.jsonl", &[]);
    assert!(!log.lines().next().unwrap().contains("tether_bound_after"));
    let seen_stops = stops(&log);
    let (declared, log) = fly_checked(
        scenario,
        "bound-declared.jsonl",
        &["--reserve-per-target", "12.5"],
    );
    let declared_stops = stops(&log);
    let (off, log) = fly_checked(scenario, "bound-off.jsonl", &["--tether-bound-after", "0"]);
    let start = log.lines().next().unwrap();
    assert!(start.contains(r#""tether_bound_after":0.0"#), "{start}");
    let off_stops = stops(&log);
    assert!(
        seen_stops < off_stops && declared_stops < off_stops,
        "stops: {seen_stops} seen, {declared_stops} declared, {off_stops} off"
    );
    assert!(
        seen < off && declared < off,
        "{seen} s seen, {declared} s declared, {off} s off"
    );
}

/// Flies `scenario` with `extra` flags, its log written to `name` in the test's folder; the
/// run and `tether check --strict` of its log must succeed. Returns the mission time (s) and
/// the log.
fn fly_checked(scenario: &str, name: &str, extra: &[&str]) -> (f64, String) {
    let log = out_dir!("policies").join(name);
    let mut args = vec!["sim", scenario, "--events", log.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = tether!(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}{}", stdout(&c), stderr(&c));
    let text = std::fs::read_to_string(&log).unwrap();
    (summary(&o)["mission_time"].as_f64().unwrap(), text)
}

/// `tether` moving its site on and back after a target finished: by default the log shows
/// both (reason `extend`, and a `backtrack` at the tick a target finished), each can be turned
/// off, the settings given are recorded in `mission_start`, and every log passes the checker.
#[test]
fn tether_moves_its_site_on_and_back_by_default_and_its_logs_check() {
    // Rules 4 and 5 alone: rule 8 (the retry inside the next segment) is held at the paper's
    // retry, because with rule 4 off the early deferral it relies on is gone (docs/policies.md,
    // rule 8).
    let fly = |name: &str, extra: &[&str]| {
        let mut args = vec!["--policy", "tether", "--tether-inline-retries", "0"];
        args.extend_from_slice(extra);
        fly_checked("scenarios/paper.toml", name, &args)
    };
    // Backtracks at a tick where a target finished: the site moved back early.
    let early_backtracks = |log: &str| {
        let lines: Vec<Value> = log
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        let done: Vec<f64> = lines
            .iter()
            .filter(|e| e["kind"] == "processing_done")
            .map(|e| e["t"].as_f64().unwrap())
            .collect();
        lines
            .iter()
            .filter(|e| e["kind"] == "site_update" && e["reason"] == "backtrack")
            .filter(|e| done.contains(&e["t"].as_f64().unwrap()))
            .count()
    };
    let (both, log) = fly("tether-default.jsonl", &[]);
    assert!(log.contains(r#""reason":"extend""#), "no extend");
    assert!(early_backtracks(&log) >= 1, "no early backtrack");
    let first = log.lines().next().unwrap();
    assert!(!first.contains("tether_extend") && !first.contains("tether_shorten"));
    let (no_extend, log) = fly("tether-extend-0.jsonl", &["--tether-extend", "0"]);
    assert!(!log.contains(r#""reason":"extend""#));
    assert!(
        log.lines()
            .next()
            .unwrap()
            .contains(r#""tether_extend":0.0"#)
    );
    let (no_shorten, log) = fly("tether-shorten-0.jsonl", &["--tether-shorten", "0"]);
    assert_eq!(early_backtracks(&log), 0);
    assert!(
        log.lines()
            .next()
            .unwrap()
            .contains(r#""tether_shorten":0.0"#)
    );
    let (neither, _) = fly(
        "tether-neither.jsonl",
        &["--tether-extend", "0", "--tether-shorten", "0"],
    );
    // Without a prior, either move alone shortens the paper mission, and both together beat
    // the move on alone (212.3 s both, 211.75 s the move back alone, 233.5 s the move on alone,
    // 243.75 s neither, when written).
    assert!(
        no_extend < neither && no_shorten < neither && both < no_shorten,
        "{both} {no_extend} {no_shorten} {neither}"
    );
}

/// `tether`'s look ahead (rule 7) on a slow UGV with a small tank, where it matters: by default
/// it keeps some moves on shorter than the furthest, `--tether-lookahead 0` always takes the
/// furthest (and `mission_start` records it), both logs pass the checker, and on this mission
/// the look ahead lands sooner (721.9 s against 731.3 s when written).
#[test]
fn tether_looks_ahead_before_moving_its_site_on_where_the_ugv_is_slow() {
    let mission = study_mission("slow-ugv", 966882608992491936, 0.4, 40, 8550.0);
    let scenario = write("slow-ugv.toml", &mission);
    let fly = |name: &str, extra: &[&str]| fly_checked(scenario.to_str().unwrap(), name, extra);
    let extends = |log: &str| -> Vec<String> {
        log.lines()
            .filter(|l| l.contains(r#""reason":"extend""#))
            .map(str::to_string)
            .collect()
    };
    let (looked, log) = fly("slow-ugv-lookahead.jsonl", &[]);
    assert!(!log.lines().next().unwrap().contains("tether_lookahead"));
    let (furthest, off) = fly("slow-ugv-furthest.jsonl", &["--tether-lookahead", "0"]);
    assert!(
        off.lines()
            .next()
            .unwrap()
            .contains(r#""tether_lookahead":0.0"#)
    );
    assert_ne!(
        extends(&log),
        extends(&off),
        "the look ahead changed no move"
    );
    assert!(looked < furthest, "{looked} {furthest}");
}

/// Counts occurrences of `needle`.
fn count(hay: &str, needle: &str) -> usize {
    hay.matches(needle).count()
}

#[test]
fn render_draws_the_paper_figure_from_the_log() {
    let log = out_dir!("policies").join("render.jsonl");
    let o = tether!(&[
        "sim",
        "scenarios/paper.toml",
        "--events",
        log.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let svg = out_dir!("policies").join("render.svg");
    let o = tether!(&["render", log.to_str().unwrap(), "-o", svg.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).starts_with("wrote "));
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
    // Ten numbered targets, all processed (full red), two of them abandoned once.
    for i in 0..10 {
        assert!(
            s.contains(&format!("text-anchor=\"middle\">{i}</text>")),
            "target {i}"
        );
    }
    assert_eq!(
        count(&s, "fill=\"#d62728\" stroke=\"#7a1010\""),
        10 + 1,
        "10 targets + legend"
    );
    assert_eq!(
        count(&s, "stroke-dasharray=\"3 2\"/>"),
        2 + 1,
        "2 targets + legend"
    );
    // Eight rendezvous (filled rhombi) and the Phase 1 sites (hollow), paths, disks, legend.
    assert_eq!(count(&s, "fill=\"#1f5fbf\" stroke=\"#1f5fbf\""), 8 + 1);
    assert_eq!(count(&s, "fill=\"white\" stroke=\"#1f5fbf\""), 5 + 1);
    assert!(s.contains("stroke=\"#f07f0e\"") && s.contains("stroke=\"#2a9d3a\""));
    assert!(s.contains("backtrack, t = ") && s.contains("abandon, t = "));
    assert!(s.contains("marker-end=\"url(#arrow)\""));
    assert!(s.contains(">Legend</text>") && s.contains(" m</text>"));
    assert!(s.contains("paper — policy paper — completed at t = 259.1 s"));

    // --svg on sim draws the same picture and leaves no scratch log behind.
    let svg2 = out_dir!("policies").join("sim-flag.svg");
    let o = tether!(&[
        "sim",
        "scenarios/paper.toml",
        "--svg",
        svg2.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_eq!(std::fs::read_to_string(&svg2).unwrap(), s);
    let leftovers: Vec<_> = std::fs::read_dir(out_dir!("policies"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("sim-flag.svg."))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn run_flies_a_policy_as_sim_does_and_draws_it() {
    // The policy reaches the agent processes with the spec: the lockstep log equals sim's.
    let (run_log, sim_log) = (
        out_dir!("policies").join("run-tether.jsonl"),
        out_dir!("policies").join("sim-tether.jsonl"),
    );
    let (svg, html) = (
        out_dir!("policies").join("run.svg"),
        out_dir!("policies").join("run.html"),
    );
    let flags = ["--policy", "tether", "--expected-cost", "7"];
    let mut args = vec![
        "run",
        "scenarios/paper.toml",
        "--events",
        run_log.to_str().unwrap(),
    ];
    args.extend(flags);
    args.extend([
        "--svg",
        svg.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
    ]);
    let o = tether!(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut args = vec![
        "sim",
        "scenarios/paper.toml",
        "--events",
        sim_log.to_str().unwrap(),
    ];
    args.extend(flags);
    assert!(tether!(&args).status.success());
    assert!(std::fs::read(&run_log).unwrap() == std::fs::read(&sim_log).unwrap());
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(
        s.contains("paper — policy tether — completed at t = 206.9 s"),
        "{}",
        &s[..600]
    );
    let h = std::fs::read_to_string(&html).unwrap();
    assert!(h.starts_with("<!DOCTYPE html>") && h.contains("\"policy\":\"tether\""));
}

#[test]
fn a_hundred_targets_stay_readable_and_small() {
    let scen = tests::hundred_target_scenario(&out_dir!("policies"));
    let svg = out_dir!("policies").join("hundred.svg");
    let o = tether!(&[
        "sim",
        scen.to_str().unwrap(),
        "--policy",
        "tether",
        "--expected-cost",
        "7",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.contains("text-anchor=\"middle\">99</text>"));
    assert!(s.len() < 1_000_000, "{} bytes", s.len());
}

#[test]
fn render_refuses_what_is_not_a_mission_log() {
    let svg = out_dir!("policies").join("never.svg");
    for (name, body, says) in [
        ("empty.jsonl", "", "empty"),
        ("junk.jsonl", "not json\n", "line 1"),
        (
            "nostart.jsonl",
            "{\"t\":0.0,\"kind\":\"refuel_done\"}\n",
            "mission_start",
        ),
    ] {
        let p = write(name, body);
        let o = tether!(&["render", p.to_str().unwrap(), "-o", svg.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{name}");
        assert!(stderr(&o).contains(says), "{name}: {}", stderr(&o));
    }
    let o = tether!(&[
        "render",
        "/nonexistent/log.jsonl",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!svg.exists());
}

/// `--tether-prior-weight` reaches `tether`'s learner and `mission_start`: on the paper mission
/// with the right prior, trusting it (a weight of 1,000 targets) or trusting it not at all past
/// the first target (0) flies differently from the default's four (206.95 s; 206.9 s at 1,000
/// when written), and every log passes the checker.
#[test]
fn the_prior_weight_is_a_flag_the_learner_follows() {
    let fly = |name: &str, extra: &[&str]| {
        let mut args = vec!["--policy", "tether", "--expected-cost", "7"];
        args.extend_from_slice(extra);
        fly_checked("scenarios/paper.toml", name, &args)
    };
    let (default, log) = fly("prior-weight-default.jsonl", &[]);
    assert!(!log.lines().next().unwrap().contains("tether_prior_weight"));
    for w in ["0", "1000"] {
        let (t, log) = fly(
            &format!("prior-weight-{w}.jsonl"),
            &["--tether-prior-weight", w],
        );
        let start = log.lines().next().unwrap();
        assert!(
            start.contains(&format!(r#""tether_prior_weight":{w}.0"#)),
            "{start}"
        );
        assert_ne!(t, default, "weight {w}");
    }
}
