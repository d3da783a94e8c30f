//! Missions flown through a robot outside tether (`--ugv external`, a script of tests/py): the
//! robot is started on a free port as the ROS 2 graph's router and node, the mission runs in
//! real time through it, and both sides are collected.

use std::path::{Path, PathBuf};

/// What a mission through a robot left: tether's exit code, stderr, log and summary line, and
/// the robot's own report.
pub struct Flown {
    pub code: Option<i32>,
    pub stderr: String,
    pub log: Vec<serde_json::Value>,
    pub log_path: PathBuf,
    pub robot: serde_json::Value,
    pub summary: serde_json::Value,
}

/// Whether the robots' Python (rosbags, eclipse-zenoh, numpy) is there (required in CI).
pub fn have_robot_python() -> bool {
    crate::python_has(
        "rosbags, zenoh, numpy",
        "TETHER_REQUIRE_ROS2PY",
        "rosbags==0.11.9 eclipse-zenoh==1.10.2",
    )
}

/// Starts `script` with `[port, domain 0, robot_args...]`, then `tether run SCENARIO --mode
/// realtime --ugv external` through it with `run_args`, the log in `dir`.
pub fn fly(
    bin: &str,
    dir: &Path,
    scenario: &Path,
    (script, robot_args): (&str, &[&str]),
    run_args: &[&str],
) -> Flown {
    let log_path = dir.join("external.jsonl");
    let port = crate::free_port();
    let mut args: Vec<String> = vec![port.to_string(), "0".into()];
    args.extend(robot_args.iter().map(|s| s.to_string()));
    let (py, out) = crate::python_ready(script, &args);
    let connect = format!("tcp/127.0.0.1:{port}");
    let mut argv = vec![
        "run",
        scenario.to_str().unwrap(),
        "--mode",
        "realtime",
        "--ugv",
        "external",
        "--ros-domain-id",
        "0",
        "--ros2-connect",
        &connect,
        "--events",
        log_path.to_str().unwrap(),
    ];
    argv.extend_from_slice(run_args);
    let o = crate::run_cli(bin, &argv);
    let robot = crate::python_report(py, out);
    let text = std::fs::read_to_string(&log_path).unwrap_or_default();
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    Flown {
        code: o.status.code(),
        stderr: crate::stderr(&o),
        log: text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect(),
        log_path,
        robot,
        summary: serde_json::from_str(stdout.lines().last().unwrap_or("{}")).unwrap(),
    }
}

/// The log's lines of `kind`.
pub fn kind<'a>(log: &'a [serde_json::Value], k: &str) -> Vec<&'a serde_json::Value> {
    log.iter().filter(|l| l["kind"] == k).collect()
}
