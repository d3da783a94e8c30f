//! `tether run`: three real processes over real Zenoh on loopback.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tests::{
    Host, bin, out_dir, serial, start_mission, stderr, stdout, summary, tether, workspace_root,
};

/// A scenario file derived from the paper's with `edit` applied.
fn scenario(name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap();
    let p = out_dir!("processes").join(format!("{name}.toml"));
    std::fs::write(&p, edit(text)).unwrap();
    p
}

#[test]
fn lockstep_logs_equal_the_in_process_engine_byte_for_byte() {
    let _serial = serial();
    let random = scenario("random25", |t| {
        let start = t.find("points = [").unwrap();
        let end = t.find("]\n\n[processing]").unwrap() + 2;
        format!("{}random = 25{}", &t[..start], &t[end..])
    });
    // Faults on every link, beyond the bound too: the same faults in both engines.
    let all_links = [
        "--fault-links",
        "all",
        "--fault-drop",
        "0.1",
        "--fault-burst",
        "2",
        "--fault-delay",
        "0..0.2",
        "--fault-duplicate",
        "0.1",
        "--fault-reorder",
        "0.1",
        "--fault-reorder-delay",
        "0.15",
        "--fault-outage",
        "ugv_to_uav@40..45",
    ];
    let radio = workspace_root().join("scenarios/paper-radio.toml");
    let cases: Vec<(PathBuf, &str, &[&str])> = vec![
        (workspace_root().join("scenarios/paper.toml"), "1", &[]),
        (workspace_root().join("scenarios/paper.toml"), "8", &[]),
        (random.clone(), "3", &[]),
        (radio.clone(), "2", &[]),
        (radio.clone(), "5", &all_links),
    ];
    for (i, (path, seed, extra)) in cases.iter().enumerate() {
        let p = path.to_str().unwrap();
        let (a, b) = (
            out_dir!("processes").join(format!("sim{i}.jsonl")),
            out_dir!("processes").join(format!("run{i}.jsonl")),
        );
        let with = |cmd: &'static str, log: &Path| {
            let mut v = vec![cmd, p, "--seed", seed, "--events", log.to_str().unwrap()];
            v.extend_from_slice(extra);
            tether!(&v)
        };
        let s = with("sim", &a);
        assert!(s.status.code().is_some_and(|c| c <= 1), "{}", stderr(&s));
        let r = with("run", &b);
        assert_eq!(r.status.code(), s.status.code(), "{}", stderr(&r));
        let sum = summary(&r);
        assert_eq!(sum["mode"], "lockstep");
        assert_eq!(sum["rejected"]["garbage"], 0);
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "case {i}: logs differ"
        );
        if extra.is_empty() {
            let c = tether!(&["check", "--strict", b.to_str().unwrap()]);
            assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
        }
        if i >= 3 {
            let log = std::fs::read_to_string(&b).unwrap();
            assert!(
                log.contains(r#""kind":"fault""#),
                "case {i}: faults are logged"
            );
        }
    }
}

/// Three of the paper's targets: a short mission, over a radio whose declared bound covers the
/// real latency between processes at ten times real time (docs/faults.md).
fn short() -> PathBuf {
    scenario("short", |t| three_targets(&t))
}

/// The paper's scenario with three of its targets and a radio bound of 0.5 s.
fn three_targets(t: &str) -> String {
    let start = t.find("points = [").unwrap();
    let end = t.find("]\n\n[processing]").unwrap() + 2;
    format!(
        "{}points = [[5.0, 40.0], [12.0, 8.0], [40.0, 12.0]]{}\n[comms]\nmax_delay = 0.5\n",
        &t[..start],
        &t[end..]
    )
}

#[test]
fn realtime_mode_completes_and_its_log_checks() {
    let _serial = serial();
    // At ten times real time: 5 ms per tick.
    let short = short();
    let log = out_dir!("processes").join("realtime.jsonl");
    let r = tether!(&[
        "run",
        short.to_str().unwrap(),
        "--mode",
        "realtime",
        "--rtf",
        "10",
        "--events",
        log.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(0), "{}\n{}", stdout(&r), stderr(&r));
    let s = summary(&r);
    assert_eq!(s["mode"], "realtime");
    let rtf = s["rtf"].as_f64().unwrap();
    assert!(rtf > 5.0 && rtf < 10.5, "achieved rtf {rtf}");
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
}

/// Processes whose command line mentions `needle`.
fn processes_with(needle: &str) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        if let Ok(cmd) = std::fs::read(format!("/proc/{pid}/cmdline"))
            && String::from_utf8_lossy(&cmd).contains(needle)
        {
            out.push(pid);
        }
    }
    out
}

#[test]
fn a_killed_child_fails_the_run_fast_and_leaves_no_orphans() {
    let _serial = serial();
    let mission = format!("killtest-{}", std::process::id());
    let mut run = Command::new(bin!())
        .args([
            "run",
            "scenarios/paper.toml",
            "--mode",
            "realtime",
            "--rtf",
            "1",
            "--mission",
            &mission,
        ])
        .current_dir(workspace_root())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the three children, then kill the UAV's.
    let deadline = Instant::now() + Duration::from_secs(20);
    let uav = loop {
        let agents: Vec<u32> = processes_with(&mission)
            .into_iter()
            .filter(|&p| {
                std::fs::read(format!("/proc/{p}/cmdline"))
                    .is_ok_and(|c| String::from_utf8_lossy(&c).contains("agent\0uav"))
            })
            .collect();
        if let Some(&p) = agents.first() {
            break p;
        }
        assert!(Instant::now() < deadline, "the uav-agent never started");
        std::thread::sleep(Duration::from_millis(50));
    };
    std::thread::sleep(Duration::from_millis(500));
    let killed_at = Instant::now();
    Command::new("kill")
        .args(["-9", &uav.to_string()])
        .status()
        .unwrap();
    let status = loop {
        if let Some(s) = run.try_wait().unwrap() {
            break s;
        }
        assert!(
            killed_at.elapsed() < Duration::from_secs(10),
            "tether run hangs after a child died"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    use std::io::Read;
    run.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert_eq!(status.code(), Some(3), "{err}");
    assert!(
        err.contains("uav-agent"),
        "the message names the dead process: {err}"
    );
    std::thread::sleep(Duration::from_millis(200));
    assert!(
        processes_with(&mission).is_empty(),
        "orphans left: {:?}",
        processes_with(&mission)
    );
}

#[test]
fn a_bad_scenario_is_a_usage_error_before_anything_starts() {
    let _serial = serial();
    let bad = scenario("bad_run", |t| t.replace("speed = 2.0", "speed = -1.0"));
    let r = tether!(&["run", bad.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(stderr(&r).contains("uav.speed must be positive"));
}

#[test]
fn the_role_processes_run_by_hand_with_a_zenoh_config_file() {
    let _serial = serial();
    // What a user does across machines, here on loopback: three processes, own endpoints,
    // settings from a json5 file, the flags adding the endpoints.
    let cfg = out_dir!("processes").join("zenoh.json5");
    std::fs::write(
        &cfg,
        "{ mode: \"peer\", scouting: { multicast: { enabled: false } } }\n",
    )
    .unwrap();
    let port = tests::free_port;
    let (pw, pa, pg) = (port(), port(), port());
    let ep = |p: u16| format!("tcp/127.0.0.1:{p}");
    let mission = format!("byhand-{}", std::process::id());
    let log = out_dir!("processes").join("byhand.jsonl");
    let common = |c: &mut Command| {
        c.current_dir(workspace_root()).args([
            "--mission",
            &mission,
            "--zenoh-config",
            cfg.to_str().unwrap(),
        ]);
    };
    let mut world = Command::new(bin!());
    world
        .args([
            "world",
            "scenarios/paper.toml",
            "--listen",
            &ep(pw),
            "--events",
            log.to_str().unwrap(),
        ])
        .stdout(Stdio::piped());
    common(&mut world);
    let mut uav = Command::new(bin!());
    uav.args(["agent", "uav", "--listen", &ep(pa), "--connect", &ep(pw)]);
    common(&mut uav);
    let mut ugv = Command::new(bin!());
    ugv.args([
        "agent",
        "ugv",
        "--listen",
        &ep(pg),
        "--connect",
        &ep(pw),
        "--connect",
        &ep(pa),
    ]);
    common(&mut ugv);
    let (w, a, g) = (
        world.spawn().unwrap(),
        uav.spawn().unwrap(),
        ugv.spawn().unwrap(),
    );
    let w = w.wait_with_output().unwrap();
    let (a, g) = (a.wait_with_output().unwrap(), g.wait_with_output().unwrap());
    assert_eq!(
        (w.status.code(), a.status.code(), g.status.code()),
        (Some(0), Some(0), Some(0))
    );
    let sim = out_dir!("processes").join("byhand_sim.jsonl");
    assert!(
        tether!(&[
            "sim",
            "scenarios/paper.toml",
            "--events",
            sim.to_str().unwrap()
        ])
        .status
        .success()
    );
    assert!(
        std::fs::read(&log).unwrap() == std::fs::read(&sim).unwrap(),
        "the hand-started run's log differs"
    );

    // A configuration file that cannot be read is the user's error: exit 2, naming it.
    let o = tether!(&[
        "agent",
        "uav",
        "--mission",
        "x",
        "--zenoh-config",
        "no/such.json5",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no/such.json5"), "{}", stderr(&o));
    let o = tether!(&["agent", "ugv", "--mission", "bad/id"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// `tether run` in real time with `extra` flags, on a mission id of its own; returns the output
/// and the mission id (to look for orphans).
fn run_realtime(name: &str, extra: &[&str]) -> (std::process::Output, String) {
    let mission = format!("{name}-{}", std::process::id());
    let short = short();
    let mut args = vec![
        "run",
        short.to_str().unwrap(),
        "--mode",
        "realtime",
        "--mission",
        &mission,
    ];
    args.extend_from_slice(extra);
    let o = tether!(&args);
    std::thread::sleep(Duration::from_millis(200));
    assert!(
        processes_with(&mission).is_empty(),
        "orphans left: {:?}",
        processes_with(&mission)
    );
    (o, mission)
}

#[test]
fn a_restarted_ugv_agent_resynchronises_and_the_mission_completes() {
    let _serial = serial();
    let log = out_dir!("processes").join("restart.jsonl");
    let (r, _) = run_realtime(
        "restart",
        &[
            "--rtf",
            "10",
            "--kill",
            "ugv@10",
            "--restart",
            "ugv@13",
            "--events",
            log.to_str().unwrap(),
        ],
    );
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(0), "{}\n{err}", stdout(&r));
    assert!(
        err.contains("killed the ugv-agent process at t = 1"),
        "{err}"
    );
    assert!(err.contains("a ugv-agent joined"), "{err}");
    assert_eq!(summary(&r)["status"], "completed");
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
    // The new agent drove: the UGV's position changes after the restart.
    let text = std::fs::read_to_string(&log).unwrap();
    let after: Vec<(f64, f64)> = text
        .lines()
        .filter(|l| l.contains(r#""kind":"ugv""#))
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .filter(|v| v["t"].as_f64().unwrap() > 20.0)
        .map(|v| (v["x"].as_f64().unwrap(), v["y"].as_f64().unwrap()))
        .collect();
    assert!(
        after.windows(2).any(|w| w[0] != w[1]),
        "the UGV moved again"
    );
}

#[test]
fn a_killed_world_makes_both_agents_exit_3_within_2_s() {
    let _serial = serial();
    let (r, _) = run_realtime("killworld", &["--rtf", "5", "--kill", "world@5"]);
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(3), "{err}");
    for agent in ["uav-agent", "ugv-agent"] {
        assert!(
            err.contains(&format!("{agent}: lost the world process")),
            "{agent} says why: {err}"
        );
        let line = err
            .lines()
            .find(|l| l.starts_with("tether: the world-sim process was killed"))
            .unwrap_or_else(|| panic!("the run reports the agents: {err}"));
        let part = line
            .split("; ")
            .find(|p| p.starts_with(agent))
            .unwrap_or_else(|| panic!("{agent} in {line}"));
        assert!(part.contains("exit code 3"), "{part}");
        let secs: f64 = part
            .rsplit(' ')
            .nth(2)
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("seconds in {part}"));
        assert!(secs < 2.0, "{agent} took {secs} s to exit");
    }
}

#[test]
fn a_killed_uav_agent_ends_the_mission_failed_naming_it() {
    let _serial = serial();
    let log = out_dir!("processes").join("killuav.jsonl");
    let (r, _) = run_realtime(
        "killuav",
        &[
            "--rtf",
            "5",
            "--kill",
            "uav@5",
            "--events",
            log.to_str().unwrap(),
        ],
    );
    assert_eq!(r.status.code(), Some(1), "{}", stderr(&r));
    let s = summary(&r);
    assert_eq!(s["status"], "failed");
    let reason = s["reason"].as_str().unwrap();
    assert!(reason.contains("lost the uav-agent process"), "{reason}");
    let last = std::fs::read_to_string(&log).unwrap();
    let end: Value = serde_json::from_str(last.lines().last().unwrap()).unwrap();
    assert_eq!(end["kind"], "mission_end");
    assert_eq!(end["reason"], reason);
}

#[test]
fn scripted_process_faults_are_checked_before_anything_starts() {
    let _serial = serial();
    let bad: [(&[&str], &str); 4] = [
        (&["--kill", "ugv@5"], "--mode realtime"),
        (&["--mode", "realtime", "--kill", "boat@5"], "ROLE must be"),
        (
            &["--mode", "realtime", "--restart", "uav@5"],
            "only the ugv-agent",
        ),
        (&["--mode", "realtime", "--kill", "ugv@soon"], "sim seconds"),
    ];
    for (args, needle) in bad {
        let mut v = vec!["run", "scenarios/paper.toml"];
        v.extend_from_slice(args);
        let r = tether!(&v);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        assert!(stderr(&r).contains(needle), "{args:?}: {}", stderr(&r));
    }
}

#[test]
fn a_lost_ugv_agent_not_replaced_ends_the_mission_after_the_join_timeout() {
    let _serial = serial();
    // Refuelling takes 60 s: the UGV agent dies under the landed UAV, which never takes off on
    // a silent link, so without a limit the mission would wait for sim.max_time.
    let path = scenario("longrefuel", |t| {
        three_targets(&t.replace("refuel_time = 10.0", "refuel_time = 60.0"))
    });
    let mission = format!("noreplace-{}", std::process::id());
    let started = Instant::now();
    let r = tether!(&[
        "run",
        path.to_str().unwrap(),
        "--mode",
        "realtime",
        "--mission",
        &mission,
        "--rtf",
        "5",
        "--kill",
        "ugv@40",
        "--join-timeout",
        "4",
    ]);
    std::thread::sleep(Duration::from_millis(200));
    assert!(processes_with(&mission).is_empty(), "orphans left");
    assert_eq!(r.status.code(), Some(1), "{}", stderr(&r));
    let s = summary(&r);
    assert_eq!(s["status"], "failed");
    let reason = s["reason"].as_str().unwrap();
    assert!(
        reason.contains("lost the ugv-agent") && reason.contains("join timeout"),
        "{reason}"
    );
    assert_eq!(s["fuel_depletions"], 0);
    // Lost at ~42 s sim (the kill, then the token's grace), ended 4 s wall = 20 s sim later.
    let t = s["mission_time"].as_f64().unwrap();
    assert!((55.0..=80.0).contains(&t), "ended at {t} s sim");
    assert!(
        started.elapsed() < Duration::from_secs(40),
        "{:?}",
        started.elapsed()
    );
}

#[test]
fn a_mismatched_start_fails_the_mission_at_once_naming_the_setting() {
    let _serial = serial();
    let mission = format!("mismatch-{}", std::process::id());
    let hosts = [Host::local(), Host::local(), Host::local()];
    let s = |x: &str| x.to_string();
    let started = Instant::now();
    // The world in real time, both agents left in lockstep (the default).
    let m = start_mission(
        bin!(),
        "scenarios/paper.toml",
        &[s("--mode"), s("realtime")],
        &[
            s("--mission"),
            mission.clone(),
            s("--join-timeout"),
            s("20"),
        ],
        [&hosts[0], &hosts[1], &hosts[2]],
    );
    let [world, uav, ugv] = m.finish(Duration::from_secs(40));
    assert!(
        started.elapsed() < Duration::from_secs(15),
        "took {:?}",
        started.elapsed()
    );
    assert_eq!(world.status.code(), Some(1), "{}", stderr(&world));
    let sum = summary(&world);
    assert_eq!(sum["status"], "failed");
    let reason = sum["reason"].as_str().unwrap();
    assert!(
        reason.contains("refused the mission")
            && reason.contains("mode differs")
            && reason.contains("--mode realtime")
            && reason.contains("--mode lockstep"),
        "{reason}"
    );
    // The refusing agent exits 2 and says why; the other ends with the mission's code.
    let codes = [uav.status.code(), ugv.status.code()];
    assert!(codes.contains(&Some(2)), "{codes:?}");
    let said = stderr(&uav) + &stderr(&ugv);
    assert!(said.contains("mode differs"), "{said}");
}

/// Four targets, refuelling at once: the UAV is in the air but for one tick per rendezvous.
fn airborne() -> PathBuf {
    scenario("airborne", |t| {
        three_targets(&t)
            .replace("[40.0, 12.0]]", "[40.0, 12.0], [30.0, 35.0]]")
            .replace("refuel_time = 10.0", "refuel_time = 0.0")
    })
}

/// A real-time mission of `airborne()` at five times real time, with one process (`stopped`:
/// 0 world, 1 uav, 2 ugv) frozen by SIGSTOP from 2.5 s to 5.5 s of wall time.
fn frozen(name: &str, stopped: usize) -> ([std::process::Output; 3], PathBuf) {
    let world = ["--rtf".to_string(), "5".to_string()];
    frozen_in(name, &airborne(), "realtime", &world, stopped, (2500, 3000))
}

/// A mission of `scenario` in `mode` (the world also given `world`), with one process frozen
/// by SIGSTOP from `at.0` ms after the start for `at.1` ms.
fn frozen_in(
    name: &str,
    scenario: &Path,
    mode: &str,
    world: &[String],
    stopped: usize,
    at: (u64, u64),
) -> ([std::process::Output; 3], PathBuf) {
    let log = out_dir!("processes").join(format!("{name}.jsonl"));
    let hosts = [Host::local(), Host::local(), Host::local()];
    let mut wargs = world.to_vec();
    wargs.extend(["--events".to_string(), log.to_str().unwrap().to_string()]);
    let m = start_mission(
        bin!(),
        scenario.to_str().unwrap(),
        &wargs,
        &[
            "--mission".into(),
            format!("{name}-{}", std::process::id()),
            "--mode".into(),
            mode.into(),
        ],
        [&hosts[0], &hosts[1], &hosts[2]],
    );
    let pid = [m.world.id(), m.uav.id(), m.ugv.id()][stopped].to_string();
    let signal = |sig: &str| {
        let ok = Command::new("kill").args([sig, &pid]).status().unwrap();
        assert!(ok.success(), "kill {sig} {pid}");
    };
    std::thread::sleep(Duration::from_millis(at.0));
    signal("-STOP");
    std::thread::sleep(Duration::from_millis(at.1));
    signal("-CONT");
    (m.finish(Duration::from_secs(120)), log)
}

/// Item 4 of the hardening issue: in lockstep a tick whose command never comes (the agent
/// holds its role, but is stuck) ends the mission after the join timeout, naming the process,
/// instead of waiting for ever.
#[test]
fn a_lockstep_world_that_cannot_progress_ends_with_a_reason() {
    let _serial = serial();
    let sc = tests::hundred_target_scenario(&out_dir!("processes"));
    let world = ["--join-timeout".to_string(), "4".to_string()];
    let started = Instant::now();
    let ([wo, _, _], _) = frozen_in("stuck", &sc, "lockstep", &world, 2, (3000, 6000));
    assert!(started.elapsed() < Duration::from_secs(60));
    assert_eq!(wo.status.code(), Some(1), "{}", stderr(&wo));
    let s = summary(&wo);
    let reason = s["reason"].as_str().unwrap();
    assert!(
        reason.starts_with("no progress: tick ")
            && reason.contains("waited 4.0 s for the command of the ugv-agent"),
        "{reason}"
    );
}

/// Item 7 of the hardening issue: a uav-agent frozen in the air is silent; the world lands the
/// UAV where it is, logs `failsafe` and ends the mission failed naming it. Nobody runs dry.
#[test]
fn a_frozen_uav_agent_is_met_by_the_failsafe_not_by_an_empty_tank() {
    let _serial = serial();
    let ([wo, _, _], log) = frozen("frozen-uav", 1);
    assert_eq!(wo.status.code(), Some(1), "{}", stderr(&wo));
    let s = summary(&wo);
    assert_eq!(s["status"], "failed");
    assert_eq!(s["fuel_depletions"], 0);
    let reason = s["reason"].as_str().unwrap();
    assert!(
        reason.starts_with("failsafe: the uav-agent was silent for"),
        "{reason}"
    );
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let n = lines.len();
    assert_eq!(lines[n - 2]["kind"], "failsafe", "{}", lines[n - 2]);
    assert_eq!(lines[n - 2]["role"], "uav");
    assert_eq!(lines[n - 1]["reason"], reason);
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
    // The same log with the failsafe line taken out lands the UAV away from the UGV for no
    // reason: check refuses it.
    let cut: String = text
        .lines()
        .filter(|l| !l.contains(r#""kind":"failsafe""#))
        .map(|l| format!("{l}\n"))
        .collect();
    let bad = out_dir!("processes").join("frozen-uav-cut.jsonl");
    std::fs::write(&bad, cut).unwrap();
    let c = tether!(&["check", "--strict", bad.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(1), "{}", stdout(&c));
    assert!(
        stdout(&c).contains("landed without a refuel_start"),
        "{}",
        stdout(&c)
    );
}

/// A ugv-agent frozen for 300 ms while the UAV flies (under the 1 s floor) is late, not silent:
/// once the tank's late ticks are spent the world holds each tick for its command instead of
/// driving the UGV on its last one, and the mission completes with no fuel run out.
#[test]
fn a_briefly_frozen_ugv_agent_is_waited_for_and_the_mission_completes() {
    let _serial = serial();
    let world = ["--rtf".to_string(), "5".to_string()];
    let (outs, log) = frozen_in("brief-ugv", &airborne(), "realtime", &world, 2, (2500, 300));
    tests::assert_all_completed(&outs);
    let s = summary(&outs[0]);
    assert_eq!(s["fuel_depletions"], 0);
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
}

/// A world frozen for 3 s picks its clock up where it stopped instead of bursting through the
/// missed ticks, and the mission completes.
#[test]
fn a_frozen_world_reanchors_its_clock_and_the_mission_completes() {
    let _serial = serial();
    let (outs, log) = frozen("frozen-world", 0);
    tests::assert_all_completed(&outs);
    let err = stderr(&outs[0]);
    assert!(err.contains("world-sim: stalled for"), "{err}");
    let c = tether!(&["check", "--strict", log.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
}
