//! A new user's first hour (issue 18): comparing policies on their own scenario, the sweep on a
//! scenario file, the fault matrix's policy flags and its in-bound profile, the warning for
//! faults beyond the declared bound, and errors that read alike.

use tests::{csv_rows, free_port, out_dir, stderr, stdout, summary, tether, workspace_root};

const FIELD: &str = "scenarios/field.toml";

#[test]
fn compare_flies_a_users_scenario_with_every_policy_paired_and_reproducible() {
    let dir = out_dir!("compare");
    let (table, runs) = (dir.join("table.csv"), dir.join("runs.csv"));
    let o = tether!(&[
        "compare",
        FIELD,
        "--seeds",
        "3",
        "--out",
        table.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    // No [planner] in the file: reserve has no reserve to budget, and says so.
    assert!(out.contains("reserve left out"), "{out}");
    assert!(
        out.contains("3 missions x 4 policies, paired against paper"),
        "{out}"
    );
    for p in ["paper", "offline", "clairvoyant", "tether"] {
        assert!(out.contains(&format!("| {p} | 3 |")), "{out}");
    }
    assert!(out.contains("vs paper, paired"), "{out}");
    let t = csv_rows(&table);
    assert_eq!(t.len(), 4);
    let tether_row = t.iter().find(|r| r["policy"] == "tether").unwrap();
    assert_eq!(tether_row["baseline"], "paper");
    assert_eq!(tether_row["runs"], "3");
    assert!(!tether_row["mission_time_ci95"].is_empty());
    assert!(t.iter().find(|r| r["policy"] == "paper").unwrap()["paired_missions"].is_empty());

    // Every run is `tether sim FILE --seed SEED --policy P`, as the output says.
    let r = csv_rows(&runs);
    assert_eq!(r.len(), 12);
    for row in r
        .iter()
        .filter(|r| r["policy"] == "tether" || r["policy"] == "paper")
    {
        let o = tether!(&[
            "sim",
            FIELD,
            "--seed",
            &row["seed"],
            "--policy",
            &row["policy"]
        ]);
        let s = summary(&o);
        assert_eq!(s["status"], row["status"].as_str());
        let t: f64 = row["mission_time"].parse().unwrap();
        assert!(
            (s["mission_time"].as_f64().unwrap() - t).abs() < 1e-9,
            "{row:?}"
        );
    }

    // The same missions as the sweep on the same file draws.
    let sweep = dir.join("sweep");
    let _ = std::fs::remove_dir_all(&sweep);
    let o = tether!(&[
        "sweep",
        "--scenario",
        FIELD,
        "--seeds",
        "3",
        "--policy",
        "paper,offline,clairvoyant,tether",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(sweep.join("runs.csv")).unwrap(),
        std::fs::read_to_string(&runs).unwrap()
    );
}

#[test]
fn compare_pairs_against_the_baseline_and_one_mission_has_no_interval() {
    let o = tether!(&[
        "compare",
        FIELD,
        "--seeds",
        "1",
        "--policy",
        "tether,reserve",
        "--reserve-per-target",
        "40",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    // No paper: the first policy given is the baseline, and the table says which.
    assert!(
        out.contains("1 mission x 2 policies, paired against tether"),
        "{out}"
    );
    assert!(out.contains("vs tether, paired"), "{out}");
    assert!(!out.contains('±'), "no interval from one mission: {out}");
    let o = tether!(&[
        "compare",
        FIELD,
        "--seeds",
        "2",
        "--policy",
        "paper,tether",
        "--baseline",
        "tether",
    ]);
    assert!(
        stdout(&o).contains("paired against tether (--baseline)"),
        "{}",
        stdout(&o)
    );
    for bad in [
        vec!["--policy", "tether", "--baseline", "paper"],
        vec!["--policy", "reserve"],
        vec!["--seeds", "0"],
        vec!["--expected-cost", "-3"],
    ] {
        let mut args = vec!["compare", FIELD];
        args.extend(bad.iter());
        let o = tether!(&args);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
        assert!(stderr(&o).starts_with("tether: "), "{}", stderr(&o));
    }
    let o = tether!(&["compare", FIELD, "--policy", "reserve"]);
    assert!(
        stderr(&o).contains("--reserve-per-target") && stderr(&o).contains("--expected-cost"),
        "the error names the flags: {}",
        stderr(&o)
    );
}

#[test]
fn a_sweep_on_a_scenario_file_overrides_only_the_axes_given() {
    let dir = out_dir!("compare").join("sweep-axes");
    let _ = std::fs::remove_dir_all(&dir);
    let files = dir.join("scenarios");
    let o = tether!(&[
        "sweep",
        "--scenario",
        FIELD,
        "--ratio",
        "0.5,1.5",
        "--targets",
        "8",
        "--seeds",
        "2",
        "--policy",
        "tether,paper",
        "--out",
        dir.to_str().unwrap(),
        "--write-scenarios",
        files.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("ratio 1.5 is outside the paper's range"),
        "{}",
        stderr(&o)
    );
    let r = csv_rows(&dir.join("runs.csv"));
    assert_eq!(r.len(), 8);
    assert!(
        r.iter()
            .all(|r| r["targets"] == "8" && r["capacity"] == "300")
    );
    // Without paper first, paired.csv pairs with the baseline (paper is flown: it is the one).
    let paired = csv_rows(&dir.join("paired.csv"));
    assert!(!paired.is_empty());
    assert!(
        paired
            .iter()
            .all(|p| p["baseline"] == "paper" && p["policy"] == "tether")
    );
    // The file's own fields stay; the axes given are rewritten.
    let one = std::fs::read_dir(&files)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let s =
        world_sim::Scenario::from_toml_str(&std::fs::read_to_string(&one).unwrap(), "x").unwrap();
    assert_eq!(s.area.width, 120.0);
    assert_eq!(s.params.uav.speed, 5.0);
    assert_eq!(s.params.targets.len(), 8);
    assert!(
        [2.5, 7.5].contains(&s.params.ugv.speed),
        "{}",
        s.params.ugv.speed
    );
    let study = std::fs::read_to_string(dir.join("study.json")).unwrap();
    assert!(study.contains("\"fnv1a64\""), "{study}");
    assert!(
        study.contains("--scenario scenarios/field.toml --targets 8 --ratio 0.5,1.5"),
        "{study}"
    );

    let o = tether!(&["sweep", "--scenario", FIELD, "--area", "100", "--out", "x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--area"), "{}", stderr(&o));
}

#[test]
fn the_fault_matrix_takes_the_policy_flags_and_its_in_bound_profile_is_within_at_every_dt() {
    let text = std::fs::read_to_string(workspace_root().join(FIELD)).unwrap();
    let dir = out_dir!("compare");
    for dt in ["0.05", "0.1", "0.25"] {
        let file = dir.join(format!("field-dt{dt}.toml"));
        std::fs::write(&file, text.replace("dt = 0.1 ", &format!("dt = {dt} "))).unwrap();
        let csv = dir.join(format!("faults-dt{dt}.csv"));
        let o = tether!(&[
            "faults",
            file.to_str().unwrap(),
            "--seeds",
            "1",
            "--max-delay",
            "1.0",
            "--policy",
            "tether",
            "--out",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "dt {dt}: {}{}",
            stdout(&o),
            stderr(&o)
        );
        let r = csv_rows(&csv);
        let within = r
            .iter()
            .find(|r| r["profile"] == "radio_within_bound")
            .unwrap();
        assert_eq!(within["within_bound"], "true", "dt {dt}: {within:?}");
        assert_eq!(within["completed"], "1", "dt {dt}: {within:?}");
    }
    let o = tether!(&["faults", FIELD, "--seeds", "1", "--policy", "reserve"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--reserve-per-target"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn faults_beyond_the_declared_bound_are_warned_of_naming_the_link_and_the_ticks() {
    // comms.max_delay = 0 (the paper's radio), 0.5 s of delay on the radio.
    let o = tether!(&["sim", FIELD, "--fault-delay", "0.5"]);
    let err = stderr(&o);
    for link in ["uav_to_ugv", "ugv_to_uav"] {
        assert!(
            err.contains(&format!(
                "warning: the faults on {link} can hold a message up to 5 ticks"
            )),
            "{err}"
        );
    }
    assert!(
        err.contains("comms.max_delay = 0 s (0 ticks at dt 0.1 s)"),
        "{err}"
    );
    let o = tether!(&["sim", FIELD, "--fault-delay", "0.5", "--max-delay", "0.5"]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let o = tether!(&[
        "sim",
        FIELD,
        "--fault-drop",
        "0.1",
        "--fault-links",
        "world_to_uav"
    ]);
    assert!(
        stderr(&o).contains("warning: faults on world_to_uav"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn usage_errors_read_like_every_other_error() {
    let o = tether!(&["sim", FIELD, "--bogus"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("tether: unexpected argument '--bogus'"),
        "{}",
        stderr(&o)
    );
    let o = tether!(&["sim", "no/such.toml"]);
    assert!(
        stderr(&o).starts_with("tether: cannot read scenario"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_join_timeout_names_the_missing_processes_and_the_endpoints_in_one_plain_sentence() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let o = tether!(&[
        "world",
        FIELD,
        "--mission",
        "nobody-comes",
        "--join-timeout",
        "1",
        "--connect",
        &endpoint,
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("the uav-agent and the ugv-agent"), "{err}");
    assert!(err.contains(&endpoint), "{err}");
    assert!(err.contains("nobody-comes"), "{err}");
    assert!(
        !err.contains("ERROR"),
        "no Zenoh error at a clean exit: {err}"
    );
    assert!(!err.contains('\u{1b}'), "no colour on a pipe: {err:?}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn the_scenario_docs_open_with_the_complete_minimal_scenario() {
    let docs = std::fs::read_to_string(workspace_root().join("docs/scenario.md")).unwrap();
    let block = docs
        .split("```toml\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a toml block");
    let file = std::fs::read_to_string(workspace_root().join(FIELD)).unwrap();
    assert_eq!(
        block, file,
        "docs/scenario.md shows scenarios/field.toml as it is"
    );
    world_sim::Scenario::from_toml_str(&file, FIELD).unwrap();
    // Every field in it but `seed` is required: without any one, the file is refused.
    for line in file
        .lines()
        .filter(|l| l.contains(" = ") && !l.starts_with('#'))
    {
        let key = line.split(" = ").next().unwrap().trim();
        if key == "seed" {
            continue;
        }
        let without = file.replace(&format!("{line}\n"), "");
        assert!(
            world_sim::Scenario::from_toml_str(&without, "x").is_err(),
            "{key} is optional but the docs say required"
        );
    }
}
