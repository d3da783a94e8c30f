//! An external UGV (`--ugv external`, docs/ros2.md): a kinematic robot outside tether, in
//! Python with `rosbags` and `eclipse-zenoh` (tests/py/ugv_robot.py), integrates cmd_vel one
//! step per /clock tick and answers with odometry over the rmw_zenoh format. A real-time
//! mission completes through it, its log is the robot's motion and passes `tether check`; a
//! robot that falls silent or teleports ends the mission failed with the reason, one that drives
//! too fast is reported.

use std::path::{Path, PathBuf};
use tests::robots::{Flown, have_robot_python, kind};
use tests::{out_dir, stderr, tether};

/// The paper's vehicles with two targets the UAV cannot reach on one tank: the UGV drives to
/// two refuel sites and back (65.55 s of mission time in-process, one backtrack).
fn scenario(dir: &Path) -> PathBuf {
    tests::paper_with_targets(dir, "external.toml", "[[15.0, 35.0], [35.0, 35.0]]")
}

/// Starts the kinematic robot (the router of the ROS 2 side, at the scenario's depot, facing
/// 0) with `fault`, flies the mission in real time at rtf 5 through it, and collects both sides.
fn fly(name: &str, fault: &str) -> Flown {
    let dir = out_dir!(name);
    let sc = scenario(&dir);
    let mut robot = vec!["25", "25", "0", "1.0", "0.4"];
    if !fault.is_empty() {
        robot.push(fault);
    }
    tests::robots::fly(
        tests::bin!(),
        &dir,
        &sc,
        ("ugv_robot.py", &robot),
        &["--rtf", "5"],
    )
}

fn check(log: &Path) -> std::process::Output {
    tether!(&["check", log.to_str().unwrap()])
}

#[test]
fn an_external_kinematic_ugv_completes_a_realtime_mission() {
    if !have_robot_python() {
        return;
    }
    let _serial = tests::serial();
    let f = fly("external_ok", "");
    assert_eq!(f.code, Some(0), "{}", f.stderr);
    let r = &f.robot;
    assert_eq!(r["bad_hash"], serde_json::json!([]), "{r}");
    assert_eq!(r["bad_attachment"], 0, "{r}");
    assert_eq!(r["undecodable"], serde_json::json!([]), "{r}");
    assert_eq!(
        r["over_limit"], 0,
        "tether's twists stay within the limits: {r}"
    );
    assert_eq!(f.log[0]["external_ugv"], true);
    let ugv = kind(&f.log, "ugv");
    let ticks = f.summary["ticks"].as_u64().unwrap();
    // One per tick flown, and the one awaited for the tick after the last.
    let received = f.summary["odometry"]["received"].as_u64().unwrap();
    assert!((ticks + 1..=ticks + 2).contains(&received), "{}", f.summary);
    assert!(r["twists"].as_u64().unwrap() >= ticks, "{r}");
    // The world's UGV is the robot: every state line is the robot's pose at that tick.
    for l in &ugv {
        let ns = (l["t"].as_f64().unwrap() * 1e9).round() as u64;
        let p = &r["poses"][ns.to_string()];
        assert!(p.is_array(), "no robot pose at t = {}", l["t"]);
        for (i, k) in ["x", "y", "heading"].into_iter().enumerate() {
            let d = l[k].as_f64().unwrap() - p[i].as_f64().unwrap();
            assert!(
                d.abs() < 1e-9,
                "t = {}: {k} {} vs the robot's {}",
                l["t"],
                l[k],
                p[i]
            );
        }
    }
    let driven = f.summary["ugv_distance"].as_f64().unwrap();
    assert!(driven > 20.0, "the UGV drove to its sites: {driven} m");
    assert_checks(&f.log_path);
}

/// A mission the robot ended: exit 1, one `ugv_fault` of `fault` then `failsafe`, failed with
/// the reason (on stderr too), and a log `tether check` passes. Returns the fault's line.
pub(crate) fn assert_ended_by(f: &Flown, fault: &str) -> serde_json::Value {
    assert_eq!(f.code, Some(1), "{}", f.stderr);
    let faults = kind(&f.log, "ugv_fault");
    assert_eq!(faults.len(), 1, "{faults:?}");
    assert_eq!(faults[0]["fault"], fault);
    assert_eq!(kind(&f.log, "failsafe").len(), 1);
    let end = f.log.last().unwrap();
    assert_eq!(end["status"], "failed");
    let reason = end["reason"].as_str().unwrap();
    let said = format!("external UGV {fault}");
    assert!(reason.contains(&said), "{reason}");
    assert!(f.stderr.contains(&said), "{}", f.stderr);
    assert_checks(&f.log_path);
    faults[0].clone()
}

fn assert_checks(log: &Path) {
    let c = check(log);
    assert_eq!(
        c.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&c.stdout)
    );
}

#[test]
fn a_robot_that_falls_silent_ends_the_mission_failed_with_the_reason() {
    if !have_robot_python() {
        return;
    }
    let _serial = tests::serial();
    let f = fly("external_silent", "silent@20");
    let line = assert_ended_by(&f, "silent");
    let detail = line["detail"].as_str().unwrap();
    // Its last answer was for t = 19.95 s: the ticks within --odom-max-age (0.1 s) of it are
    // extrapolated, the first past it is silent.
    assert!(detail.contains("for t = 20.100 s"), "{detail}");
}

#[test]
fn a_robot_that_teleports_ends_the_mission_and_one_too_fast_is_reported() {
    if !have_robot_python() {
        return;
    }
    let _serial = tests::serial();
    let f = fly("external_teleport", "teleport@15");
    let line = assert_ended_by(&f, "teleport");
    let detail = line["detail"].as_str().unwrap();
    assert!(detail.contains("to 15.000 s"), "{detail}");

    let f = fly("external_fast", "fast@1.5");
    let fast = kind(&f.log, "ugv_fault");
    assert!(!fast.is_empty(), "driving 1.5x the command is reported");
    assert!(fast.iter().all(|l| l["fault"] == "too_fast"), "{fast:?}");
    let ticks_fast = fast.len();
    let ugv_ticks = kind(&f.log, "ugv").len();
    assert!(
        ticks_fast * 10 < ugv_ticks,
        "once per episode, not per tick: {ticks_fast}"
    );
    // The log says what happened: the checker sees the speed the robot drove.
    let c = check(&f.log_path);
    assert_ne!(c.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&c.stdout).contains("ugv_speed"));
}

#[test]
fn external_needs_real_time() {
    let dir = out_dir!("external_lockstep");
    let sc = scenario(&dir);
    let o = tether!(&["run", sc.to_str().unwrap(), "--ugv", "external"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--ugv external needs --mode realtime"),
        "{}",
        stderr(&o)
    );
    let o = tether!(&["run", sc.to_str().unwrap(), "--ugv", "robot"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
