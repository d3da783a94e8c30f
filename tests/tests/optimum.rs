//! `tether optimum` as a user runs it, and the optimum as the floor of every study run: no
//! policy flies a mission faster than the optimum of its own tour, and none beats the bound.

use tests::{csv_rows, stderr, stdout, tether, workspace_root};

#[test]
fn the_paper_missions_optimum_is_above_its_bound_and_below_every_policy() {
    let paper = workspace_root().join("scenarios/paper.toml");
    let o = tether!(&["optimum", paper.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    let optimum = j["optimum"].as_f64().unwrap();
    let bound = j["lower_bound"].as_f64().unwrap();
    assert!(bound > 0.0 && optimum >= bound, "{j}");
    assert_eq!(
        j["refuel_stops"].as_u64().unwrap() as usize,
        j["sites"].as_array().unwrap().len()
    );
    let ticks_s = j["ticks"].as_f64().unwrap() * j["dt"].as_f64().unwrap();
    assert!((ticks_s - optimum).abs() < 1e-9, "{j}");
    for policy in ["paper", "reserve", "clairvoyant", "tether"] {
        let o = tether!(&[
            "sim",
            paper.to_str().unwrap(),
            "--policy",
            policy,
            "--expected-cost",
            "7"
        ]);
        let s: serde_json::Value =
            serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
        let t = s["mission_time"].as_f64().unwrap();
        assert!(
            t >= optimum,
            "{policy} flew {t} s, under the optimum {optimum} s"
        );
    }
    // clairvoyant's Phase 1 is the optimum's sites.
    let o = tether!(&[
        "plan",
        paper.to_str().unwrap(),
        "--policy",
        "clairvoyant",
        "--json"
    ]);
    let plan: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    let ends: Vec<[f64; 2]> = plan["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| [s["end"][0].as_f64().unwrap(), s["end"][1].as_f64().unwrap()])
        .collect();
    let sites: Vec<[f64; 2]> = j["sites"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| [s["x"].as_f64().unwrap(), s["y"].as_f64().unwrap()])
        .collect();
    assert_eq!(&ends[..ends.len() - 1], &sites[..], "{plan}");
    // The table names the same figure.
    let o = tether!(&["optimum", paper.to_str().unwrap()]);
    assert!(
        stdout(&o).starts_with(&format!("optimum {optimum:.2} s")),
        "{}",
        stdout(&o)
    );
}

#[test]
fn bad_input_is_a_usage_error() {
    let paper = workspace_root().join("scenarios/paper.toml");
    for (args, says) in [
        (
            vec!["optimum", paper.to_str().unwrap(), "--spacing", "0"],
            "--spacing",
        ),
        (
            vec!["optimum", paper.to_str().unwrap(), "--spacing", "nan"],
            "--spacing",
        ),
        (vec!["optimum", "no/such.toml"], "no/such.toml"),
    ] {
        let o = tether!(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
}

/// Over a small grid of every cost model, no completed run is faster than its mission's
/// optimum, every optimum is at least the physical bound, and `clairvoyant` flies its optimum
/// without the string model moving a site.
#[test]
fn no_study_run_beats_its_missions_optimum() {
    let out = tests::out_dir!("optimum_floor");
    let o = tether!(&[
        "sweep",
        "--targets",
        "5,30",
        "--capacity",
        "50,250",
        "--ratio",
        "0.2,1.0",
        "--seeds",
        "2",
        "--cost-model",
        "uniform,exponential,lognormal,bimodal",
        "--policy",
        "paper,reserve,clairvoyant,tether",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = csv_rows(&out.join("runs.csv"));
    let mut with_optimum = 0;
    for r in &rows {
        let (opt, lb): (f64, f64) = (
            r["optimum"].parse().unwrap(),
            r["lower_bound"].parse().unwrap(),
        );
        if opt.is_nan() {
            continue;
        }
        with_optimum += 1;
        // The bound counts the whole tour; landing at home within the rendezvous radius
        // (0.5 m at 2 m/s in the study's square) may save 0.25 s of it.
        assert!(
            opt >= lb - 0.25 - 1e-9,
            "run {}: optimum {opt} under the bound {lb}",
            r["run"]
        );
        // clairvoyant flies the optimum as it is: the string model never moves its sites.
        if r["policy"] == "clairvoyant" {
            for field in ["deferred", "backtracks", "abandoned"] {
                assert_eq!(r[field], "0", "run {}: clairvoyant {field}", r["run"]);
            }
        }
        if r["status"] == "completed" {
            let t: f64 = r["mission_time"].parse().unwrap();
            assert!(
                t >= opt - 1e-9,
                "run {} ({}): {t} s under the optimum {opt} s",
                r["run"],
                r["policy"]
            );
        }
    }
    assert!(
        with_optimum * 10 >= rows.len() * 9,
        "{with_optimum} of {} rows",
        rows.len()
    );
    assert!(stdout(&o).contains("above the optimum"), "{}", stdout(&o));
}
