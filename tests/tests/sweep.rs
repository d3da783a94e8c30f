//! `tether sweep` as a user runs it: the files, their contracts, reproducibility across
//! threads, shards merged byte for byte, interrupted studies resumed to the same bytes, rows
//! equal to `tether sim`, the CSVs read by pandas with its defaults, and bad flags.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use tests::{csv_rows, stderr, stdout, tether};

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
const FILES: [&str; 8] = [
    "study.json",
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
            // The header row first: no preamble for a data tool to trip on.
            let first = body.lines().next().unwrap();
            assert!(body.lines().all(|l| !l.starts_with('#')), "{f}");
            assert!(first.split(',').count() > 3, "{f}: {first}");
        } else if f == "study.json" {
            let v: serde_json::Value = serde_json::from_str(&body).unwrap();
            assert_eq!(v["dt"], 0.1);
            assert_eq!(v["shard"], serde_json::Value::Null);
            assert_eq!(v["seeds"], 3);
            assert_eq!(v["grid"]["targets"], serde_json::json!([5, 25]));
            let command = v["command"].as_str().unwrap();
            assert!(
                command.starts_with("tether sweep --targets 5,25 "),
                "{command}"
            );
            assert!(!body.contains("wall") && !body.contains("host"), "{body}");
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
    let runs = csv_rows(&out.join("runs.csv"));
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
    assert!(summary.starts_with("targets,"), "{summary}");
    assert_eq!(summary.lines().count(), 1 + 8 * 5);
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
            let study = std::fs::read_to_string(d.join("study.json")).unwrap();
            assert!(study.contains(&format!("\"shard\": \"{k}/3\"")), "{study}");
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

/// A grid big enough to take a few seconds, so a study can be interrupted partway.
const LONG: [&str; 10] = [
    "--targets",
    "100",
    "--capacity",
    "50,100",
    "--ratio",
    "0.2,0.4",
    "--seeds",
    "12",
    "--policy",
    "paper,tether",
];

fn long_sweep(out: &Path) -> std::process::Command {
    let mut c = std::process::Command::new(tests::bin!());
    c.arg("sweep")
        .args(LONG)
        .args(["--threads", "2", "--out", out.to_str().unwrap()])
        .current_dir(tests::workspace_root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    c
}

/// Rows in the checkpoint (the header aside), 0 when there is none.
fn checkpointed(out: &Path) -> usize {
    std::fs::read_to_string(out.join("runs.partial.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// Starts the long study in `out` and interrupts it with `signal` once it has flown `after`
/// more runs than the checkpoint held.
fn interrupt(out: &Path, signal: &str, after: usize) {
    let before = checkpointed(out);
    let mut child = long_sweep(out).spawn().unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while checkpointed(out) < before + after {
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before the interruption"
        );
        assert!(std::time::Instant::now() < deadline, "no progress in 60 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status();
    let status = child.wait().unwrap();
    assert!(!status.success(), "{signal} did not stop it: {status}");
}

#[test]
fn an_interrupted_study_resumes_to_the_bytes_of_an_uninterrupted_one() {
    let whole = dir("resume_whole");
    assert!(long_sweep(&whole).status().unwrap().success());
    let cut = dir("resume_cut");
    interrupt(&cut, "-KILL", 10);
    let kept = checkpointed(&cut);
    interrupt(&cut, "-TERM", 10);
    assert!(
        checkpointed(&cut) >= kept + 10,
        "the second run kept the first's rows"
    );
    let o = std::process::Command::new(tests::bin!())
        .arg("sweep")
        .args(LONG)
        .args(["--threads", "2", "--out", cut.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("resuming"), "{}", stdout(&o));
    for f in FILES {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(cut.join(f)).unwrap(),
            "{f}: the resumed study differs from an uninterrupted one"
        );
    }
    assert!(
        !cut.join("runs.partial.csv").exists(),
        "the checkpoint is removed at the end"
    );
}

#[test]
fn another_studys_folder_and_old_shards_are_refused() {
    let out = dir("another");
    sweep(&out, &["--policy", "paper"]);
    let mut args = vec!["sweep"];
    args.extend(GRID);
    args.extend(["--policy", "tether", "--out", out.to_str().unwrap()]);
    let o = tether!(&args);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("another study"), "{}", stderr(&o));
    // A shard from a version that wrote a `#` preamble.
    let old = dir("old_shard");
    std::fs::write(
        old.join("runs.csv"),
        "# tether sweep runs, version 0.1.0\n# dt: 0.1 s\nrun,targets\n",
    )
    .unwrap();
    let o = tether!(&[
        "sweep",
        "--merge",
        old.to_str().unwrap(),
        "--out",
        dir("old_merged").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("preamble"), "{}", stderr(&o));
    // Files of a study without its study.json are not mixed with a new one either.
    let o = tether!(&["sweep", "--targets", "5", "--out", old.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("without a study.json"),
        "{}",
        stderr(&o)
    );
}

/// pandas reads every CSV with its defaults: the header row is the first, the types are
/// numbers where they should be. Needs Python's pandas (`TETHER_REQUIRE_PANDAS=1` in CI).
#[test]
fn pandas_reads_the_files_with_its_defaults() {
    let have = std::process::Command::new("python3")
        .args(["-c", "import pandas"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        assert_ne!(
            std::env::var("TETHER_REQUIRE_PANDAS").as_deref(),
            Ok("1"),
            "pandas is required (TETHER_REQUIRE_PANDAS=1) but python3 cannot import it"
        );
        eprintln!("SKIPPED: python3 cannot import pandas");
        return;
    }
    let out = dir("pandas");
    sweep(&out, &["--policy", "paper,tether"]);
    let script = r#"
import sys, pandas as pd
d = sys.argv[1]
runs = pd.read_csv(d + "/runs.csv")
assert len(runs) == 48, len(runs)
assert runs["mission_time"].dtype.kind == "f", runs.dtypes
assert runs["targets"].dtype.kind == "i", runs.dtypes
assert set(runs["policy"]) == {"paper", "tether"}
summary = pd.read_csv(d + "/summary.csv")
assert len(summary) == 16 and summary["mission_time_mean"].dtype.kind == "f", summary.dtypes
paired = pd.read_csv(d + "/paired.csv")
assert list(paired.columns)[0] == "policy" and len(paired) > 0, paired
print("pandas ok", len(runs), len(summary), len(paired))
"#;
    let o = std::process::Command::new("python3")
        .args(["-c", script, out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).starts_with("pandas ok"), "{}", stdout(&o));
}

#[test]
fn each_row_is_what_tether_sim_gives() {
    let out = dir("rows");
    let scen = dir("rows_scenarios");
    sweep(&out, &["--write-scenarios", scen.to_str().unwrap()]);
    let runs = csv_rows(&out.join("runs.csv"));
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

/// The cost-model axis, `--prior none` and `--seed-offset`: uniform rows keep the missions of a
/// study without the axis, the other models fly other missions with the same mean, a study
/// without a prior writes scenarios without one, and an offset study flies the later seeds.
#[test]
fn cost_models_no_prior_and_seed_offsets_fly_the_missions_they_name() {
    let plain = dir("models_plain");
    let mixed = dir("models_mixed");
    let scen = dir("models_scenarios");
    let policy = ["--policy", "paper,tether"];
    sweep(&plain, &policy);
    sweep(
        &mixed,
        &[
            &policy[..],
            &[
                "--cost-model",
                "uniform,exponential,lognormal,bimodal",
                "--prior",
                "none",
                "--seed-offset",
                "1",
                "--write-scenarios",
                scen.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    let study = std::fs::read_to_string(mixed.join("study.json")).unwrap();
    for want in [
        "--cost-model uniform,exponential,lognormal,bimodal",
        "--seed-offset 1",
        "--prior none",
    ] {
        assert!(study.contains(want), "{study}");
    }
    let plain_rows = csv_rows(&plain.join("runs.csv"));
    let rows = csv_rows(&mixed.join("runs.csv"));
    assert_eq!(
        rows.len(),
        4 * plain_rows.len(),
        "four models, three seeds each"
    );
    let header = std::fs::read_to_string(mixed.join("runs.csv")).unwrap();
    assert!(
        header
            .lines()
            .next()
            .unwrap()
            .ends_with(",skipped,optimum,lower_bound,cost_model")
    );
    let key = |r: &HashMap<String, String>| {
        ["targets", "capacity", "ratio", "seed_index", "policy"].map(|k| r[k].clone())
    };
    let plain_by: HashMap<_, _> = plain_rows.iter().map(|r| (key(r), r)).collect();
    let mut seen_models = std::collections::BTreeSet::new();
    let mut shared = 0;
    for r in &rows {
        seen_models.insert(r["cost_model"].clone());
        assert_ne!(r["seed_index"], "0", "--seed-offset 1 starts at index 1");
        // Indices 1 and 2 are in both studies, 3 only in the offset one.
        let Some(p) = plain_by.get(&key(r)) else {
            assert_eq!(r["seed_index"], "3");
            continue;
        };
        if r["cost_model"] == "uniform" {
            // The same mission as the plain study's, flown without a prior.
            assert_eq!(p["seed"], r["seed"]);
            assert_eq!(p["cost_model"], "uniform");
            shared += 1;
        } else {
            assert_ne!(
                p["seed"], r["seed"],
                "{} flies its own missions",
                r["cost_model"]
            );
        }
    }
    assert_eq!(shared, plain_rows.len() * 2 / 3);
    assert_eq!(seen_models.len(), 4, "{seen_models:?}");
    model_files_fly_their_rows(&scen, &rows);
    let summary = std::fs::read_to_string(mixed.join("summary.csv")).unwrap();
    assert!(
        summary
            .lines()
            .next()
            .unwrap()
            .ends_with(",baseline,optimum_gap_pct_mean,optimum_gap_pct_ci95,cost_model")
    );
    let paired = std::fs::read_to_string(mixed.join("paired.csv")).unwrap();
    assert!(paired.contains("tether,cost_model,lognormal,"), "{paired}");
}

/// The files `--write-scenarios` wrote name their model, declare no prior and keep the uniform
/// model's mean, and a bimodal row is what `tether sim` gives for its file.
fn model_files_fly_their_rows(scen: &Path, rows: &[HashMap<String, String>]) {
    // The files name their model and declare no prior; the mean is the uniform model's.
    let file = scen.join("t5-c50-r0.2-s0.25-bimodal-1.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("model = \"bimodal\""), "{text}");
    assert!(text.contains("p_high = 0.5"), "{text}");
    assert!(
        !text.contains("expected_cost") && !text.contains("reserve_per_target"),
        "{text}"
    );
    for model in ["exponential", "lognormal"] {
        let f = scen.join(format!("t25-c200-r1-s0.25-{model}-2.toml"));
        let text = std::fs::read_to_string(&f).unwrap();
        // The uniform model's mean at scale 0.25 and capacity 200: (50/6 + 50) / 2.
        assert!(
            text.contains("mean = 29.166666666666664"),
            "{model}: {text}"
        );
    }
    // A bimodal row is what tether sim gives for its file.
    let r = rows
        .iter()
        .find(|r| r["cost_model"] == "bimodal" && r["policy"] == "tether")
        .unwrap();
    let file = scen.join(format!(
        "t{}-c{}-r{}-s{}-bimodal-{}.toml",
        r["targets"], r["capacity"], r["ratio"], r["cost_scale"], r["seed_index"]
    ));
    let o = tether!(&["sim", file.to_str().unwrap(), "--policy", "tether"]);
    let s: serde_json::Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    assert_eq!(s["ticks"].to_string(), r["ticks"]);
    assert_eq!(s["status"], r["status"].as_str());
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
        (vec!["sweep", "--shard", "slurm"], "SLURM_ARRAY_TASK_ID"),
        (vec!["sweep", "--dt", "0"], "--dt"),
        (vec!["sweep", "--cost-model", "gaussian"], "--cost-model"),
        (vec!["sweep", "--cost-model", "uniform,uniform"], "twice"),
        (vec!["sweep", "--prior", "some"], "--prior"),
        (
            vec!["sweep", "--prior", "none", "--prior-bias", "2"],
            "--prior",
        ),
        (
            vec!["sweep", "--seed-offset", "4294967295", "--seeds", "2"],
            "--seed-offset",
        ),
        (
            vec![
                "sweep",
                "--scenario",
                "scenarios/paper.toml",
                "--cost-model",
                "bimodal",
            ],
            "--cost-scale",
        ),
    ] {
        let o = tether!(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
}

/// `tether sweep-diff`: two studies of the same grid at two ticks pair mission for mission; the
/// means it prints are the runs' own, a study against itself moves nothing, and studies that
/// share no mission are refused.
#[test]
fn sweep_diff_pairs_two_studies_of_the_same_missions() {
    let (a, b, c) = (dir("diff_a"), dir("diff_b"), dir("diff_c"));
    let policies = ["--policy", "paper,tether"];
    sweep(&a, &[&policies[..], &["--dt", "0.1"]].concat());
    sweep(&b, &[&policies[..], &["--dt", "0.05"]].concat());
    sweep(&c, &[&policies[..], &["--seed-offset", "3"]].concat());
    let csv = a.join("diff.csv");
    let o = tether!(&[
        "sweep-diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap()
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("(dt 0.1 s)") && text.contains("(dt 0.05 s)"),
        "{text}"
    );
    let rows = csv_rows(&csv);
    let names: Vec<&str> = rows.iter().map(|r| r["policy"].as_str()).collect();
    assert_eq!(names, ["paper", "tether", "optimum"]);
    let (ra, rb) = (csv_rows(&a.join("runs.csv")), csv_rows(&b.join("runs.csv")));
    for row in &rows[..2] {
        let p = &row["policy"];
        let done = |rs: &[HashMap<String, String>], seed: &str| {
            rs.iter()
                .find(|r| &r["policy"] == p && r["seed"] == seed && r["status"] == "completed")
                .map(|r| r["mission_time"].parse::<f64>().unwrap())
        };
        let pairs: Vec<(f64, f64)> = ra
            .iter()
            .filter(|r| &r["policy"] == p)
            .filter_map(|r| Some((done(&ra, &r["seed"])?, done(&rb, &r["seed"])?)))
            .collect();
        let n = pairs.len() as f64;
        let mean_a = pairs.iter().map(|x| x.0).sum::<f64>() / n;
        let mean_b = pairs.iter().map(|x| x.1).sum::<f64>() / n;
        assert_eq!(row["paired"], pairs.len().to_string());
        let got: f64 = row["mean_change_pct"].parse().unwrap();
        assert!(
            (got - (mean_b / mean_a - 1.0) * 100.0).abs() < 1e-9,
            "{p}: {got}"
        );
    }
    let same = tether!(&["sweep-diff", a.to_str().unwrap(), a.to_str().unwrap()]);
    let same = stdout(&same);
    assert!(
        same.contains("| paper | 24 |") && same.contains("| +0.00 % | 0 | 0 |"),
        "{same}"
    );
    let none = tether!(&["sweep-diff", a.to_str().unwrap(), c.to_str().unwrap()]);
    assert_eq!(none.status.code(), Some(2));
    assert!(
        stderr(&none).contains("share no completed mission"),
        "{}",
        stderr(&none)
    );
    let missing = tether!(&["sweep-diff", a.to_str().unwrap(), "/nonexistent/study"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(
        stderr(&missing).contains("/nonexistent/study"),
        "{}",
        stderr(&missing)
    );
}
