//! The CLI as a user runs it: the README's main job, JSON contracts, exit codes on bad input.

use planner_core::{SegmentOptions, plan_mission, validate_plan};
use serde_json::Value;
use std::path::Path;
use tests::{stderr, stdout, tether, workspace_root};

fn scenario_text() -> String {
    std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap()
}

/// Writes `text` to a fresh file under the target dir and returns its path.
fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn plan_json_for_the_paper_scenario_is_a_valid_plan() {
    let o = tether!(&["plan", "scenarios/paper.toml", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_str(stdout(&o).trim()).expect("one JSON object");
    for key in ["tour_length", "ugv_length", "segments"] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    let segs = v["segments"].as_array().unwrap();
    assert!(!segs.is_empty());
    for s in segs {
        for key in [
            "start", "end", "targets", "length", "slack", "budget", "ugv_hop", "ugv_time",
        ] {
            assert!(s.get(key).is_some(), "segment misses {key}");
        }
        assert_eq!(s["start"].as_array().unwrap().len(), 2);
        let slack = s["slack"].as_f64().unwrap();
        let length = s["length"].as_f64().unwrap();
        assert!((slack + length - 50.0).abs() < 1e-9, "z_k = U - U_k");
        assert_eq!(s["budget"], 0.0, "paper budgets nothing");
        assert!(length <= 50.0 + 1e-9);
    }

    // The JSON is the library's plan, and that plan passes the independent validator.
    let scenario = world_sim::Scenario::from_toml_str(&scenario_text(), "paper.toml").unwrap();
    let plan = plan_mission(
        &scenario.params,
        SegmentOptions {
            seed: scenario.seed,
            tsp_kicks: None,
        },
    )
    .unwrap();
    validate_plan(&scenario.params, &plan).unwrap();
    assert_eq!(segs.len(), plan.segments.len());
    assert!((v["tour_length"].as_f64().unwrap() - plan.tour_length).abs() < 1e-9);
    let mut all: Vec<u64> = segs
        .iter()
        .flat_map(|s| {
            s["targets"]
                .as_array()
                .unwrap()
                .iter()
                .map(|t| t.as_u64().unwrap())
        })
        .collect();
    all.sort();
    assert_eq!(
        all,
        (0..scenario.params.targets.len() as u64).collect::<Vec<_>>()
    );
}

#[test]
fn plan_table_is_readable() {
    let o = tether!(&["plan", "scenarios/paper.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("refuel stops"), "{out}");
    assert!(out.contains("U_k (m)") && out.contains("z_k (m)"), "{out}");
}

#[test]
fn plan_is_deterministic_across_processes() {
    let a = tether!(&["plan", "scenarios/paper.toml", "--json"]);
    let b = tether!(&["plan", "scenarios/paper.toml", "--json"]);
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn bad_scenarios_exit_2_naming_field_and_line() {
    let text = scenario_text();
    let cases = [
        (
            "neg_speed.toml",
            text.replace("speed = 2.0", "speed = -2.0"),
            "uav.speed must be positive",
        ),
        (
            "unknown.toml",
            text.replace("refuel_time = 10.0", "refuel_time = 10.0\nwings = 2"),
            "unknown field `wings`",
        ),
        (
            "outside.toml",
            text.replace("[47.0, 26.0]", "[47.0, 260.0]"),
            "targets.points[9]",
        ),
        (
            "nan.toml",
            text.replace("fuel_capacity = 50.0", "fuel_capacity = nan"),
            "finite",
        ),
        (
            "type.toml",
            text.replace("turn_rate = 0.4", "turn_rate = \"slow\""),
            "invalid type",
        ),
        (
            "fixed.toml",
            text.replace(
                "model = \"uniform\"\nmin = 2.0\nmax = 12.0",
                "model = \"fixed\"\nvalues = [1.0]",
            ),
            "one per target",
        ),
    ];
    for (name, body, needle) in cases {
        let p = temp_file(name, &body);
        let o = tether!(&["plan", p.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        // file:line:col: message
        assert!(err.contains(&format!("{name}:")), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
}

#[test]
fn missing_files_and_bad_usage_exit_2() {
    let o = tether!(&["plan", "no/such/file.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("cannot read scenario no/such/file.toml"),
        "{}",
        stderr(&o)
    );
    let o = tether!(&["plan"]);
    assert_eq!(o.status.code(), Some(2));
    let o = tether!(&["fly"]);
    assert_eq!(o.status.code(), Some(2));
    let o = tether!(&["tsp", "x.tsp", "--time-ms", "soon"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn tsp_reads_tsplib_and_prints_one_json_line() {
    let text = "NAME : square\nTYPE: TSP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 0 10\n3 10 10\n4 10 0\n";
    let p = temp_file("square.tsp", text);
    let o = tether!(&["tsp", p.to_str().unwrap(), "--seed", "3"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let line = stdout(&o);
    assert_eq!(line.lines().count(), 1);
    let v: Value = serde_json::from_str(line.trim()).unwrap();
    assert_eq!(v["name"], "square");
    assert_eq!(v["n"], 4);
    assert_eq!(v["length"], 40.0);
    assert!(v["ms"].as_f64().unwrap() >= 0.0);

    let o = tether!(&["tsp", p.to_str().unwrap(), "--time-ms", "20"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn tsp_errors_carry_the_line_number() {
    let text = "NAME: bad\nTYPE: TSP\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 zero 1\n";
    let p = temp_file("bad.tsp", text);
    let o = tether!(&["tsp", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("line 7") && err.contains("x coordinate"),
        "{err}"
    );
}

/// `tether bench online` prints every figure it promises (values are the machine's; only their
/// shape and their order are checked): three decision rows, a take-off row per policy with
/// take-offs counted and mean <= p99 <= max, and three engine rows.
#[test]
fn bench_online_prints_every_figure() {
    let o = tether!(&["bench", "online", "--seconds", "0.01"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    let rows = |after: &str, n: usize| -> Vec<Vec<String>> {
        let block: Vec<&str> = text
            .split(after)
            .nth(1)
            .unwrap_or_else(|| panic!("no {after:?} in {text}"))
            .lines()
            .skip(2)
            .take(n)
            .collect();
        block
            .iter()
            .map(|l| l.split_whitespace().map(String::from).collect())
            .collect()
    };
    let decisions = rows("decision cost per tick", 3);
    assert_eq!(decisions.len(), 3, "{text}");
    let take_offs = rows("re-plan at a take-off", 3);
    for (row, name) in take_offs.iter().zip(["paper", "tether", "tether,"]) {
        assert_eq!(row[0], name, "{text}");
        let v: Vec<f64> = row[row.len() - 4..]
            .iter()
            .map(|x| x.parse().unwrap())
            .collect();
        assert!(v[0] >= 1.0, "take-offs counted: {text}");
        assert!(
            v[1] <= v[3] && v[2] <= v[3],
            "mean and p99 within the max: {text}"
        );
    }
    let engine = rows("engine speed", 3);
    let numbers = |r: &[String]| r[r.len() - 4..].iter().all(|x| x.parse::<f64>().is_ok());
    assert!(engine.iter().all(|r| r.len() >= 5 && numbers(r)), "{text}");
    assert!(decisions.iter().all(|r| r.len() >= 6), "{text}");
}

/// `tether bench transport` prints every figure it promises: the round trip's p50 and p99 and
/// the bound they give, the lockstep run's ticks/s and its ratio to the bound, and the peak RSS
/// of all four processes (values are the machine's; only that each is a number is checked).
/// Its ping side once waited 20 s for a pong token it had already seen.
#[test]
fn bench_transport_prints_every_figure() {
    let _serial = tests::serial();
    let o = tether!(&["bench", "transport", "--pings", "300"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    let number_after = |key: &str| -> f64 {
        let rest = text
            .split(key)
            .nth(1)
            .unwrap_or_else(|| panic!("no {key:?} in {text}"));
        let word = rest.split_whitespace().next().unwrap_or("");
        word.trim_end_matches(|c: char| !c.is_ascii_digit())
            .parse()
            .unwrap_or_else(|_| panic!("{key:?} is not followed by a number in {text}"))
    };
    for key in ["p50", "p99", "bound", "ticks in", "bound:"] {
        assert!(number_after(key) > 0.0, "{key} in {text}");
    }
    assert!(text.contains("ticks/s"), "{text}");
    for role in ["world-sim", "ugv-agent", "uav-agent", "pong"] {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(role))
            .unwrap_or_else(|| panic!("no peak RSS of {role} in {text}"));
        assert!(line.ends_with("MB"), "{line}");
    }
}
