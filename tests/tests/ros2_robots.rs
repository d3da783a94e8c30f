//! Robots that behave like real ones drive the UGV (`--ugv external`, docs/ros2.md): a robot
//! whose speed follows its command through a 0.3 s lag and a 0.5 m/s² limit with 2 cm of pose
//! noise; a base driver on the wall clock publishing at 50 Hz in frame `odom`; a Gazebo-like time
//! master publishing /clock at 1 kHz; a robot that stalls mid-mission; one stamping with another
//! clock. Each is tests/py/real_robot.py. Whatever the robot does, no mission ends in a fuel
//! depletion, every log checks, and a failed mission leaves its record.

use std::path::{Path, PathBuf};
use tests::robots::{Flown, have_robot_python, kind};
use tests::{out_dir, stderr, tether};

/// The robot's dynamics, as the scenario declares them (`ugv.lag`, `ugv.accel`,
/// `ugv.pose_noise`).
const REAL: [&str; 6] = ["--lag", "0.3", "--accel", "0.5", "--noise", "0.02"];

/// Flies `scenario` through real_robot.py of `kind` with `robot` options, `lagging` adding the
/// dynamics of [`REAL`], and `run` added to `tether run`'s flags.
macro_rules! fly_real {
    ($dir:expr, $sc:expr, $kind:expr, $lagging:expr, $robot:expr, $run:expr) => {{
        let mut robot: Vec<&str> = vec![$kind];
        robot.extend_from_slice($robot);
        if $lagging {
            robot.extend_from_slice(&REAL);
        }
        tests::robots::fly(tests::bin!(), $dir, $sc, ("real_robot.py", &robot), $run)
    }};
}

/// `scenario` with the robot's acceleration and noise declared.
fn declared(dir: &Path, base: &Path, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(base).unwrap();
    let text = text.replacen(
        "[ugv]\n",
        "[ugv]\naccel = 0.5\npose_noise = 0.02\nlag = 0.3\n",
        1,
    );
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The two-target mission of ros2_external.rs, with the robot's dynamics declared.
fn two_targets(dir: &Path) -> PathBuf {
    let sc = tests::paper_with_targets(dir, "two.toml", "[[15.0, 35.0], [35.0, 35.0]]");
    declared(dir, &sc, "two_real.toml")
}

/// s: the mission time `tether sim` flies `scenario` in, in-process with the ideal UGV.
fn in_process(scenario: &Path) -> f64 {
    let o = tether!(&["sim", scenario.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    tests::summary(&o)["mission_time"].as_f64().unwrap()
}

fn assert_checks(log: &Path) {
    let c = tether!(&["check", log.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&c.stdout).to_string();
    assert_eq!(c.status.code(), Some(0), "{out}");
}

/// A completed mission: exit 0, no depletion, no `too_fast` beyond the declared noise, a log
/// that checks, and a mission time within `most` times the in-process one.
fn assert_completed(f: &Flown, reference: f64, most: f64) {
    assert_eq!(f.code, Some(0), "{}\n{}", f.stderr, f.summary);
    assert_eq!(f.summary["status"], "completed", "{}", f.summary);
    assert_eq!(f.summary["fuel_depletions"], 0);
    let fast = kind(&f.log, "ugv_fault");
    assert!(fast.is_empty(), "{fast:?}");
    assert_checks(&f.log_path);
    let t = f.summary["mission_time"].as_f64().unwrap();
    eprintln!(
        "mission time {t} s, in-process {reference} s ({:.3}x)",
        t / reference
    );
    assert!(
        t <= most * reference,
        "{t} s against {reference} s in-process"
    );
}

/// Measured on the 2-core machine: 1.01x on the paper mission, 1.05-1.18x on the two-target one
/// (a lagging robot may cost one refuel more); 1.5x leaves room for a loaded machine.
const MOST: f64 = 1.5;

#[test]
fn a_robot_with_lag_acceleration_and_noise_completes_with_no_depletion() {
    if !have_robot_python() {
        return;
    }
    let _serial = tests::serial();
    let dir = out_dir!("robot_real");
    for sc in [
        two_targets(&dir),
        declared(
            &dir,
            &tests::workspace_root().join("scenarios/paper.toml"),
            "paper_real.toml",
        ),
    ] {
        let reference = in_process(&sc);
        let f = fly_real!(&dir, &sc, "cooperative", true, &[], &["--rtf", "5"]);
        assert_completed(&f, reference, MOST);
        assert_eq!(f.summary["clock"], "tether");
        // The robot's speed never exceeded its limit: the controller's commands respect it.
        assert!(
            f.robot["max_speed"].as_f64().unwrap() <= 1.0 + 1e-9,
            "{}",
            f.robot["max_speed"]
        );
    }
}

#[test]
fn a_gazebo_like_time_master_runs_the_mission_on_its_clock() {
    if !have_robot_python() {
        return;
    }
    let _serial = tests::serial();
    let dir = out_dir!("robot_gazebo");
    let sc = two_targets(&dir);
    let reference = in_process(&sc);
    // Sim time from 1000 s, five times the wall clock's pace, /clock every millisecond.
    let master = ["--rtf", "5", "--t0", "1000"];
    let f = fly_real!(&dir, &sc, "gazebo", true, &master, &["--clock", "external"]);
    assert_completed(&f, reference, MOST);
    assert_eq!(f.summary["clock"], "external");
    // The rate the external clock implied, measured over the mission (5 by the master).
    let rtf = f.summary["rtf"].as_f64().unwrap();
    assert!((4.0..=5.5).contains(&rtf), "rtf {rtf}");
    assert!(f.stderr.contains("waiting for /clock"), "{}", f.stderr);
    // tether publishes no /clock of its own: the master heard only its own.
    assert!(f.robot["clocks_sent"].as_u64().unwrap() > 0);
    let mission_start = &f.log[0];
    assert_eq!(mission_start["ugv"]["accel"], 0.5);
}

#[test]
fn a_wall_clock_driver_in_the_odom_frame_completes() {
    if !have_robot_python() {
        return;
    }
    let _serial = tests::serial();
    let dir = out_dir!("robot_driver");
    let sc = tests::paper_with_targets(&dir, "two.toml", "[[15.0, 35.0], [35.0, 35.0]]");
    let reference = in_process(&sc);
    // 50 Hz, stamped with UNIX time, in an odom frame that starts at (3, -7) facing 1 rad.
    let f = fly_real!(
        &dir,
        &sc,
        "driver",
        false,
        &["--rate", "50"],
        &["--clock", "system"]
    );
    assert_completed(&f, reference, MOST);
    assert_eq!(f.summary["clock"], "system");
    let odom = &f.summary["odometry"];
    assert_eq!(odom["rejected"], 0, "{odom}");
    assert_eq!(odom["offset"], 0, "{odom}");
    // About 50 samples a second of the mission, every one taken.
    let per_s = odom["received"].as_f64().unwrap() / f.summary["mission_time"].as_f64().unwrap();
    assert!((40.0..=60.0).contains(&per_s), "{odom}");
}

#[test]
fn a_robot_that_stalls_lands_the_uav_naming_the_lag() {
    if !have_robot_python() {
        return;
    }
    let _serial = tests::serial();
    let dir = out_dir!("robot_stall");
    let sc = two_targets(&dir);
    // It stops moving 8 s after it first drives, and goes on publishing where it stands.
    let f = fly_real!(
        &dir,
        &sc,
        "cooperative",
        true,
        &["--stall", "8"],
        &["--rtf", "5"]
    );
    assert_eq!(f.code, Some(1), "{}", f.stderr);
    assert_eq!(f.summary["fuel_depletions"], 0, "{}", f.summary);
    assert!(f.summary["min_fuel"].as_f64().unwrap() > 0.0);
    let faults = kind(&f.log, "ugv_fault");
    assert_eq!(faults.len(), 1, "{faults:?}");
    assert_eq!(faults[0]["fault"], "lag");
    let failsafe = kind(&f.log, "failsafe");
    assert_eq!(failsafe.len(), 1);
    assert_eq!(failsafe[0]["role"], "ugv");
    let end = f.log.last().unwrap();
    assert_eq!(end["kind"], "mission_end");
    assert!(
        end["reason"]
            .as_str()
            .unwrap()
            .contains("behind what its commands asked"),
        "{end}"
    );
    assert_checks(&f.log_path);
    // The agents ended with the mission, not on their own (exit 3).
    assert!(!f.stderr.contains("exit code 3"), "{}", f.stderr);
}

#[test]
fn a_robot_on_another_clock_ends_the_mission_naming_the_offset() {
    if !have_robot_python() {
        return;
    }
    let _serial = tests::serial();
    let dir = out_dir!("robot_offset");
    let sc = tests::paper_with_targets(&dir, "two.toml", "[[15.0, 35.0], [35.0, 35.0]]");
    // A base driver stamping with UNIX time, on tether's clock: ~1.8e9 s off.
    let f = fly_real!(
        &dir,
        &sc,
        "driver",
        false,
        &["--timeout", "20"],
        &["--join-timeout", "3"]
    );
    assert_eq!(f.code, Some(1), "{}", f.stderr);
    assert_eq!(f.log[0]["kind"], "mission_start");
    let faults = kind(&f.log, "ugv_fault");
    assert_eq!(faults.len(), 1, "{faults:?}");
    assert_eq!(faults[0]["fault"], "offset");
    let reason = f.summary["reason"].as_str().unwrap();
    assert!(
        reason.contains("s from the mission clock") && reason.contains("--clock system"),
        "{reason}"
    );
    assert!(
        f.summary["odometry"]["offset"].as_u64().unwrap() > 0,
        "{}",
        f.summary
    );
    assert_eq!(f.log.last().unwrap()["kind"], "mission_end");
    assert!(!f.stderr.contains("exit code 3"), "{}", f.stderr);
    assert_checks(&f.log_path);
}

#[test]
fn clocks_other_than_tethers_are_refused_where_they_cannot_run() {
    let dir = out_dir!("robot_clock_flags");
    let sc = tests::paper_with_targets(&dir, "two.toml", "[[15.0, 35.0], [35.0, 35.0]]");
    let sc = sc.to_str().unwrap();
    for (args, said) in [
        (
            vec!["--mode", "realtime", "--clock", "external"],
            "--clock external needs --ros2 or --ugv external",
        ),
        (
            vec!["--ros2", "--clock", "system"],
            "--clock system needs --mode realtime",
        ),
        (
            vec![
                "--mode", "realtime", "--ros2", "--clock", "system", "--rtf", "5",
            ],
            "--rtf must be 1",
        ),
        (
            vec!["--mode", "realtime", "--ros2", "--odom-max-age", "nan"],
            "--odom-max-age",
        ),
    ] {
        let mut argv = vec!["run", sc];
        argv.extend(args);
        let o = tether!(&argv);
        assert_eq!(o.status.code(), Some(2), "{argv:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(said), "{argv:?}: {}", stderr(&o));
    }
}
