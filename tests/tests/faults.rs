//! `tether faults`: the fault matrix, with fewer seeds than the README's 200. Within the radio's
//! declared bound every mission completes with no depletion and a log that checks; beyond it
//! the table still comes out (no panic), and the columns are the documented ones.

use tests::{bin, run_cli, stderr, stdout};

#[test]
fn within_the_bound_every_mission_completes_and_beyond_it_the_table_still_comes_out() {
    let csv = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("faults.csv");
    let o = run_cli(
        bin!(),
        &[
            "faults",
            "scenarios/paper-radio.toml",
            "--seeds",
            "24",
            "--out",
            csv.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "profile",
        "within_bound",
        "runs",
        "completed",
        "fuel_depletions",
        "mean_mission_time",
        "mean_mission_time_no_faults",
    ] {
        assert!(header.contains(&col), "column {col} in {header:?}");
    }
    let at = |row: &[&str], col: &str| -> String {
        row[header.iter().position(|h| *h == col).unwrap()].to_string()
    };
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let within: Vec<&Vec<&str>> = rows
        .iter()
        .filter(|r| at(r, "within_bound") == "true")
        .collect();
    assert!(
        within
            .iter()
            .any(|r| at(r, "profile") == "radio_within_bound"),
        "{text}"
    );
    for r in &within {
        assert_eq!(at(r, "runs"), "24", "{r:?}");
        assert_eq!(at(r, "completed"), "24", "{r:?}");
        assert_eq!(at(r, "fuel_depletions"), "0", "{r:?}");
        assert_eq!(at(r, "check_failures"), "0", "{r:?}");
    }
    let beyond = rows
        .iter()
        .filter(|r| at(r, "within_bound") == "false")
        .count();
    assert!(beyond >= 4, "profiles beyond the bound: {text}");
    // The faults really were injected within the bound.
    let radio = within
        .iter()
        .find(|r| at(r, "profile") == "radio_within_bound")
        .unwrap();
    assert!(at(radio, "mean_faults").parse::<f64>().unwrap() > 1000.0);
    // The table on stdout has the same rows.
    assert_eq!(stdout(&o).lines().count(), rows.len() + 2);
}

#[test]
fn bad_fault_flags_are_usage_errors() {
    let cases: [(&[&str], &str); 4] = [
        (&["--fault-drop", "2"], "probability"),
        (&["--fault-links", "wifi"], "unknown link"),
        (&["--fault-outage", "radio@5"], "--fault-outage"),
        (&["--max-delay", "30"], "max_delay"),
    ];
    for (flags, needle) in cases {
        let mut args = vec!["sim", "scenarios/paper.toml"];
        args.extend_from_slice(flags);
        let o = run_cli(bin!(), &args);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{flags:?}: {}", stderr(&o));
    }
}
