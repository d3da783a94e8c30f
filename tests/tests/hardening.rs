//! Hostile input (issue 14): scenarios and files that used to exhaust memory, run for hours,
//! overflow or be silently accepted now get a clear error and exit 2; honestly failed logs
//! check.

use tests::{out_dir, stderr, stdout, tether, workspace_root};

fn field() -> String {
    std::fs::read_to_string(workspace_root().join("scenarios/field.toml")).unwrap()
}

fn write(name: &str, text: &str) -> std::path::PathBuf {
    let p = out_dir!("hardening").join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `tether ARGS` under a 1 GB address-space ceiling, as `sh -c 'ulimit -v ...; exec ...'`.
fn under_ceiling(args: &[&str]) -> std::process::Output {
    let cmd = format!(
        "ulimit -v 1000000; exec {} {}",
        tests::bin!(),
        args.iter()
            .map(|a| format!("'{a}'"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    std::process::Command::new("sh")
        .args(["-c", &cmd])
        .current_dir(workspace_root())
        .output()
        .unwrap()
}

#[test]
fn plans_that_cannot_fit_in_memory_are_refused_naming_the_fields() {
    let f = field();
    let cases = [
        (
            "slow-ugv.toml",
            f.replace("speed = 1.5 ", "speed = 1e-300 "),
        ),
        (
            "tiny-tank.toml",
            f.replace("fuel_capacity = 300.0 ", "fuel_capacity = 1e-4 "),
        ),
        (
            "huge-area.toml",
            f.replace("width = 120.0", "width = 1e7")
                .replace("height = 80.0", "height = 1e7"),
        ),
    ];
    for (name, text) in cases {
        let p = write(name, &text);
        for cmd in ["plan", "sim", "run"] {
            let t = std::time::Instant::now();
            let o = under_ceiling(&[cmd, p.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(2), "{name} {cmd}: {}", stderr(&o));
            let err = stderr(&o);
            assert!(err.starts_with("tether: "), "{name} {cmd}: {err}");
            assert!(
                err.contains("uav.fuel_capacity"),
                "{name} {cmd}: the error names the fields: {err}"
            );
            assert!(
                t.elapsed().as_secs() < 20,
                "{name} {cmd} took {:?}",
                t.elapsed()
            );
        }
    }
}

#[test]
fn missions_of_more_ticks_than_the_limit_are_refused_unless_asked_for() {
    let p = write("tiny-dt.toml", &field().replace("dt = 0.1 ", "dt = 1e-9 "));
    for cmd in ["sim", "run", "faults"] {
        let o = tether!(&[cmd, p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("sim.max_time / sim.dt") && stderr(&o).contains("--max-ticks"),
            "{cmd}: {}",
            stderr(&o)
        );
    }
    // 20000 s at 0.001 s is 2e7 ticks: refused by default, flown when the user raises the limit
    // (the mission itself ends after some 3e5 ticks).
    let p = write("fine-dt.toml", &field().replace("dt = 0.1 ", "dt = 0.001 "));
    let o = tether!(&["sim", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = tether!(&["sim", p.to_str().unwrap(), "--max-ticks", "30000000"]);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", stderr(&o));
}

#[test]
fn overflowing_numbers_are_refused_at_the_edge() {
    let dir = out_dir!("hardening");
    for dim in ["18446744073709551615", "100000000000", "200001"] {
        let p = dir.join(format!("dim-{dim}.tsp"));
        std::fs::write(
            &p,
            format!("NAME: x\nTYPE: TSP\nDIMENSION: {dim}\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\nEOF\n"),
        )
        .unwrap();
        let o = under_ceiling(&["tsp", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{dim}: {}", stderr(&o));
        assert!(stderr(&o).contains("DIMENSION"), "{dim}: {}", stderr(&o));
    }
    for (flag, v) in [("--fault-delay", "1e18"), ("--fault-reorder-delay", "1e18")] {
        let mut args = vec!["sim", "scenarios/field.toml", flag, v];
        if flag == "--fault-reorder-delay" {
            args.extend(["--fault-reorder", "0.5"]);
        }
        let o = tether!(&args);
        assert_eq!(o.status.code(), Some(2), "{flag}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{flag}: {}", stderr(&o));
    }
    let p = write(
        "outage.toml",
        &format!(
            "{}\n[faults]\n[[faults.outage]]\nlink = \"uav_to_ugv\"\nfrom = 0.0\nto = 1e18\n",
            field()
        ),
    );
    let o = tether!(&["sim", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("outage"), "{}", stderr(&o));
}

#[test]
fn run_refuses_before_spawning_what_sim_refuses() {
    let f = field();
    let cases = [
        ("dt-100.toml", f.replace("dt = 0.1 ", "dt = 100.0 ")),
        (
            "delay-1e21.toml",
            format!("{f}\n[comms]\nmax_delay = 1e21\n"),
        ),
    ];
    for (name, text) in cases {
        let p = write(name, &text);
        let sim = tether!(&["sim", p.to_str().unwrap()]);
        let run = tether!(&["run", p.to_str().unwrap()]);
        assert_eq!(sim.status.code(), Some(2), "{name}: {}", stderr(&sim));
        assert_eq!(run.status.code(), Some(2), "{name}: {}", stderr(&run));
        assert_eq!(stderr(&run), stderr(&sim), "{name}: the same error");
    }
}

#[test]
fn run_refuses_a_realtime_mission_its_agents_could_not_plan_saying_why() {
    // 9 s of radio delay fits the paper UAV's 25 s tank in lockstep; in real time the agents
    // also keep 9.1 s of burn for late commands, and the first take-off finds no site.
    let paper = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap();
    let p = write(
        "delay-9.toml",
        &format!("{paper}\n[comms]\nmax_delay = 9.0\n"),
    );
    let plan = tether!(&["plan", p.to_str().unwrap()]);
    assert_eq!(plan.status.code(), Some(0), "{}", stderr(&plan));
    let run = tether!(&["run", p.to_str().unwrap(), "--mode", "realtime"]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    let e = stderr(&run);
    assert!(e.contains("delay-9.toml: "), "{e}");
    assert!(e.contains("first take-off finds no refuel site"), "{e}");
    assert!(
        e.contains("uav.reserve = 18.20, the scenario's 0.00 plus 18.20 fuel units"),
        "{e}"
    );
    assert!(
        !e.contains("uav-agent"),
        "refused before any process started: {e}"
    );
    // 20 s passes the quarter-turn rule (3.93 + 1 + 20 s within 25 s) but the UGV's bound
    // counts the delay twice: every command that flies the mission refuses it alike, naming
    // the delay, rather than aborting at the first take-off.
    let p = write(
        "delay-20.toml",
        &format!("{paper}\n[comms]\nmax_delay = 20.0\n"),
    );
    let mut said = Vec::new();
    for cmd in ["plan", "sim", "run"] {
        let o = tether!(&[cmd, p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("first take-off finds no refuel site") && e.contains("max_delay (20.00 s)"),
            "{cmd}: {e}"
        );
        said.push(e);
    }
    assert!(said.windows(2).all(|w| w[0] == w[1]), "{said:?}");
    // 23 s of delay leaves too little even as written: the error is the scenario's own, the
    // one lockstep gives, with no raised reserve in it.
    let p = write(
        "delay-23.toml",
        &format!("{paper}\n[comms]\nmax_delay = 23.0\n"),
    );
    let realtime = tether!(&["run", p.to_str().unwrap(), "--mode", "realtime"]);
    let lockstep = tether!(&["run", p.to_str().unwrap()]);
    assert_eq!(realtime.status.code(), Some(2), "{}", stderr(&realtime));
    assert_eq!(stderr(&realtime), stderr(&lockstep));
    assert!(
        stderr(&realtime).contains("endurance is 25.00 s"),
        "{}",
        stderr(&realtime)
    );
}

#[test]
fn points_with_a_third_coordinate_are_refused() {
    let p = write(
        "depot-3d.toml",
        &field().replace("depot = [60.0, 40.0]", "depot = [60.0, 40.0, 7.0]"),
    );
    let o = tether!(&["plan", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("depot-3d.toml:5:") && stderr(&o).contains("two numbers; got 3"),
        "{}",
        stderr(&o)
    );
    let p = write(
        "target-3d.toml",
        &field().replace("random = 30 ", "points = [[1.0, 2.0], [3.0, 4.0, 5.0]] "),
    );
    let o = tether!(&["plan", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("got 3"), "{}", stderr(&o));
}

#[test]
fn outputs_may_not_overwrite_the_scenario_or_each_other() {
    let scenario = write("mine.toml", &field());
    let s = scenario.to_str().unwrap();
    let log = out_dir!("hardening").join("same.out");
    let l = log.to_str().unwrap();
    for cmd in ["sim", "run"] {
        let o = tether!(&[cmd, s, "--events", s]);
        assert_eq!(o.status.code(), Some(2), "{cmd}");
        assert!(
            stderr(&o).contains("overwrite the scenario"),
            "{}",
            stderr(&o)
        );
        let o = tether!(&[cmd, s, "--events", l, "--svg", l]);
        assert_eq!(o.status.code(), Some(2), "{cmd}");
        assert!(
            stderr(&o).contains("--events and --svg name the same file"),
            "{}",
            stderr(&o)
        );
    }
    assert_eq!(std::fs::read_to_string(&scenario).unwrap(), field());
}

#[test]
fn a_failed_draw_leaves_no_scratch_log_behind() {
    // A folder where the picture should go: the log is written beside it, drawing fails.
    let dir = out_dir!("hardening").join("scratch");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("pic.svg")).unwrap();
    let svg = dir.join("pic.svg");
    let o = tether!(&[
        "sim",
        "scenarios/field.toml",
        "--svg",
        svg.to_str().unwrap()
    ]);
    assert_ne!(o.status.code(), Some(0), "{}", stderr(&o));
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        left,
        vec!["pic.svg".to_string()],
        "scratch files left: {left:?}"
    );
}

#[test]
fn an_honestly_failed_log_checks_and_a_dishonest_one_does_not() {
    let short = write(
        "short.toml",
        &field().replace("max_time = 20000.0 ", "max_time = 100.0 "),
    );
    let log = out_dir!("hardening").join("short.jsonl");
    let o = tether!(&[
        "sim",
        short.to_str().unwrap(),
        "--events",
        log.to_str().unwrap()
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
    assert!(stdout(&c).contains("mission failed"), "{}", stdout(&c));
    // The same log claiming success: coverage, the way home and the status are all wrong.
    let text = std::fs::read_to_string(&log).unwrap();
    let (head, last) = text.trim_end().rsplit_once('\n').unwrap();
    assert!(last.contains("\"kind\":\"mission_end\""), "{last}");
    let liar = out_dir!("hardening").join("liar.jsonl");
    std::fs::write(
        &liar,
        format!("{head}\n{}\n", last.replace("\"failed\"", "\"completed\"")),
    )
    .unwrap();
    let c = tether!(&["check", "--strict", liar.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(1), "{}", stdout(&c));
    for rule in ["coverage", "home", "status"] {
        assert!(
            stdout(&c).contains(&format!("VIOLATION {rule}")),
            "{}",
            stdout(&c)
        );
    }
}

/// Processes whose command line carries `mission` (the run's children).
fn holders_of(mission: &str) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(cmd) = std::fs::read(e.path().join("cmdline")) else {
            continue;
        };
        let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
        if cmd.contains(mission) && !cmd.starts_with("sh ") {
            out.push(cmd);
        }
    }
    out
}

/// `tether run` of the paper mission in real time, signalled with `sig` after 3 s.
fn signalled_run(sig: &str, name: &str) -> (std::process::Output, std::path::PathBuf, String) {
    let log = out_dir!("hardening").join(format!("{name}.jsonl"));
    let mission = format!("signal-{name}-{}", std::process::id());
    let child = std::process::Command::new(tests::bin!())
        .args([
            "run",
            "scenarios/paper.toml",
            "--mode",
            "realtime",
            "--mission",
            &mission,
        ])
        .arg("--events")
        .arg(&log)
        .current_dir(workspace_root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(3));
    let k = std::process::Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    (child.wait_with_output().unwrap(), log, mission)
}

fn last_line_is_an_interrupted_end(log: &std::path::Path) {
    let text = std::fs::read_to_string(log).unwrap();
    assert!(text.ends_with('\n'), "the log ends on a whole line");
    let last: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(last["kind"], "mission_end", "{last}");
    assert_eq!(last["status"], "failed", "{last}");
    assert!(
        last["reason"].as_str().unwrap().starts_with("interrupted"),
        "{last}"
    );
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
}

#[test]
fn sigterm_or_sigint_to_tether_run_ends_the_mission_and_its_children() {
    let _serial = tests::serial();
    for (sig, code) in [("-TERM", 143), ("-INT", 130)] {
        let (o, log, mission) = signalled_run(sig, &sig[1..].to_lowercase());
        assert_eq!(o.status.code(), Some(code), "{sig}: {}", stderr(&o));
        let summary: serde_json::Value =
            serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
        assert_eq!(summary["status"], "failed");
        last_line_is_an_interrupted_end(&log);
        assert!(
            holders_of(&mission).is_empty(),
            "{:?}",
            holders_of(&mission)
        );
    }
}

#[test]
fn sigkill_to_tether_run_stops_its_children_within_a_second() {
    let _serial = tests::serial();
    let (_, log, mission) = signalled_run("-KILL", "kill");
    let gone = std::time::Instant::now();
    while !holders_of(&mission).is_empty() && gone.elapsed().as_secs_f64() < 1.5 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(
        holders_of(&mission).is_empty(),
        "{:?}",
        holders_of(&mission)
    );
    last_line_is_an_interrupted_end(&log);
}

#[test]
fn a_case_4_skip_at_arrival_is_logged_counted_and_checked() {
    // A grid mission known to skip: paper, 10 targets, tank 50, ratio 0.5, seed index 2.
    let dir = out_dir!("hardening").join("skip");
    let _ = std::fs::remove_dir_all(&dir);
    let files = dir.join("scenarios");
    let o = tether!(&[
        "sweep",
        "--targets",
        "10",
        "--capacity",
        "50",
        "--ratio",
        "0.5",
        "--seeds",
        "3",
        "--policy",
        "paper",
        "--out",
        dir.to_str().unwrap(),
        "--write-scenarios",
        files.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let runs = tests::csv_rows(&dir.join("runs.csv"));
    let log = dir.join("skip.jsonl");
    let file = files.join("t10-c50-r0.5-s0.25-2.toml");
    let o = tether!(&[
        "sim",
        file.to_str().unwrap(),
        "--events",
        log.to_str().unwrap()
    ]);
    let s = tests::summary(&o);
    let text = std::fs::read_to_string(&log).unwrap();
    let logged = text
        .lines()
        .filter(|l| l.contains(r#""kind":"processing_skipped""#))
        .count();
    assert!(logged >= 1, "the mission skips a target at arrival");
    assert_eq!(s["skipped"], logged as u64, "{s}");
    assert_eq!(runs[2]["skipped"], logged.to_string());
    // `abandoned` still counts only processing that began and stopped.
    let abandoned = text
        .lines()
        .filter(|l| l.contains(r#""kind":"processing_abandoned""#))
        .count();
    assert_eq!(s["abandoned"], abandoned as u64, "{s}");
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
}

#[test]
fn a_process_without_listen_listens_on_loopback_only() {
    let child = std::process::Command::new(tests::bin!())
        .args([
            "world",
            "scenarios/field.toml",
            "--mission",
            "loopback-only",
            "--join-timeout",
            "3",
        ])
        .current_dir(workspace_root())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let mut listening = Vec::new();
    for _ in 0..100 {
        std::thread::sleep(std::time::Duration::from_millis(30));
        let ss = std::process::Command::new("ss")
            .args(["-ltnpH"])
            .output()
            .unwrap();
        listening = String::from_utf8_lossy(&ss.stdout)
            .lines()
            .filter(|l| l.contains(&format!("pid={pid},")))
            .map(|l| l.split_whitespace().nth(3).unwrap_or("").to_string())
            .collect();
        if !listening.is_empty() {
            break;
        }
    }
    let o = child.wait_with_output().unwrap();
    assert!(!listening.is_empty(), "the world listens somewhere");
    assert!(
        listening.iter().all(|a| a.starts_with("127.0.0.1:")),
        "{listening:?}"
    );
    assert!(
        stderr(&o).contains("tcp/127.0.0.1:0 (the default"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_mission_whose_plan_is_megabytes_flies_as_three_processes_as_in_process() {
    // 26,667 segments along a 1,600 km tour: the UAV's first command carries a plan of over a
    // megabyte, which goes in parts; the processes must write `sim`'s log byte for byte.
    let text = "name = \"big\"\nseed = 1\ndepot = [500000.0, 500000.0]\n\
        [area]\nwidth = 1000000.0\nheight = 1000000.0\n\
        [uav]\nspeed = 5.0\nfuel_capacity = 60.0\nfuel_per_metre = 1.0\nrefuel_time = 1.0\n\
        [ugv]\nspeed = 5.0\nturn_rate = 1.0\n\
        [targets]\npoints = [[100000.0, 500000.0], [900000.0, 500000.0]]\n\
        [processing]\nmodel = \"uniform\"\nmin = 1.0\nmax = 5.0\n\
        [sim]\ndt = 0.1\nmax_time = 20.0\n";
    let scenario = write("big-plan.toml", text);
    let dir = out_dir!("hardening");
    let (a, b) = (dir.join("big-sim.jsonl"), dir.join("big-run.jsonl"));
    let sim = tether!(&[
        "sim",
        scenario.to_str().unwrap(),
        "--events",
        a.to_str().unwrap()
    ]);
    assert_eq!(sim.status.code(), Some(1), "{}", stderr(&sim));
    let _serial = tests::serial();
    let run = tether!(&[
        "run",
        scenario.to_str().unwrap(),
        "--events",
        b.to_str().unwrap()
    ]);
    assert_eq!(run.status.code(), Some(1), "{}", stderr(&run));
    let log = std::fs::read(&a).unwrap();
    assert!(
        log.len() > 2_000_000,
        "the plan is large: {} bytes of log",
        log.len()
    );
    assert!(
        log == std::fs::read(&b).unwrap(),
        "run and sim wrote different logs"
    );
}

/// Timeouts and real-time factors a wall clock cannot hold are usage errors, not panics.
#[test]
fn impossible_timeouts_and_rates_are_usage_errors() {
    let cases: [(&[&str], &str); 5] = [
        (
            &[
                "world",
                "scenarios/paper.toml",
                "--mission",
                "x",
                "--join-timeout",
                "nan",
            ],
            "--join-timeout",
        ),
        (
            &["agent", "uav", "--mission", "x", "--join-timeout", "1e30"],
            "--join-timeout",
        ),
        (
            &["run", "scenarios/paper.toml", "--join-timeout", "0"],
            "--join-timeout",
        ),
        (
            &[
                "run",
                "scenarios/paper.toml",
                "--mode",
                "realtime",
                "--rtf",
                "1e-300",
            ],
            "--rtf",
        ),
        (
            &[
                "world",
                "scenarios/paper.toml",
                "--mission",
                "x",
                "--rtf",
                "inf",
            ],
            "--rtf",
        ),
    ];
    for (args, flag) in cases {
        let o = tether!(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
    }
}

/// Item 4: the spec of 66,000 targets (and the UAV's first plan) is far over one frame; in
/// parts it arrives, and the three processes fly the mission until its time limit.
#[test]
fn a_66000_target_mission_gets_its_spec_and_plan_across() {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap();
    let (a, b) = (
        text.find("points = [").unwrap(),
        text.find("]\n\n[processing]").unwrap() + 2,
    );
    let text = format!("{}random = 66000{}", &text[..a], &text[b..])
        .replace("width = 50.0", "width = 1000.0")
        .replace("height = 50.0", "height = 1000.0")
        .replace("fuel_capacity = 50.0", "fuel_capacity = 500.0")
        .replace("max_time = 3600.0", "max_time = 2.0");
    let sc = write("big66k.toml", &text);
    let o = tether!(&["run", sc.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let s: serde_json::Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    assert_eq!(s["targets"], 66000);
    assert_eq!(s["ticks"], 41, "flown to the time limit: {s}");
    assert!(
        s["reason"].as_str().unwrap().starts_with("time limit"),
        "{s}"
    );
    assert_eq!(s["rejected"]["garbage"], 0);
    assert_eq!(s["rejected"]["oversized"], 0);
}
