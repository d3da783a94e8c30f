//! ROS 2 interop, checked by foreign decoders (docs/ros2.md): `tether export` writes a log as
//! MCAP that the Python `mcap` and `mcap-ros2-support` readers decode message by message from
//! the file's own schemas, and `rosbags` decodes again with its own ROS 2 Jazzy type store,
//! recomputing every type's RIHS01 hash.

use std::process::Command;
use tests::{out_dir, stderr, stdout, tether, workspace_root};

fn have_ros2_python() -> bool {
    tests::python_has(
        "rosbags, mcap, mcap_ros2",
        "TETHER_REQUIRE_ROS2PY",
        "rosbags==0.11.9 mcap==1.6.0 mcap-ros2-support==0.6.0",
    )
}

/// The message count per topic a log makes (docs/ros2.md).
fn expected_counts(log: &str) -> serde_json::Value {
    let kinds: Vec<String> = log
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["kind"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    let n = |k: &[&str]| kinds.iter().filter(|x| k.contains(&x.as_str())).count();
    let uav = n(&["uav"]);
    let targets = 1 + n(&[
        "processing_start",
        "processing_done",
        "processing_abandoned",
        "processing_skipped",
        "target_unserviceable",
    ]);
    let mut m = serde_json::json!({
        "/clock": uav,
        "/tether/uav/pose": uav,
        "/tether/uav/fuel": uav,
        "/tether/ugv/pose": n(&["ugv"]),
        "/tether/plan": n(&["plan"]),
        "/tether/refuel_site": n(&["site_update"]),
        "/tether/targets": targets,
        "/tether/events": kinds.len(),
    });
    m.as_object_mut()
        .unwrap()
        .retain(|_, v| v.as_u64() != Some(0));
    m
}

#[test]
fn an_exported_mcap_reads_back_with_every_message() {
    if !have_ros2_python() {
        return;
    }
    let dir = out_dir!("ros2");
    let log = dir.join("paper.jsonl");
    let paper = workspace_root().join("scenarios/paper.toml");
    let o = tether!(&[
        "sim",
        paper.to_str().unwrap(),
        "--events",
        log.to_str().unwrap()
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mcap = dir.join("paper.mcap");
    let o = tether!(&[
        "export",
        log.to_str().unwrap(),
        "-o",
        mcap.to_str().unwrap()
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).starts_with("wrote "), "{}", stdout(&o));
    let pinned: serde_json::Map<String, serde_json::Value> = protocol::ros2::TYPES
        .iter()
        .map(|t| (t.name.to_string(), t.rihs01.into()))
        .collect();
    let pinned_path = dir.join("pinned.json");
    std::fs::write(&pinned_path, serde_json::Value::Object(pinned).to_string()).unwrap();
    let script = workspace_root().join("tests/py/mcap_check.py");
    let py = Command::new("python3")
        .args([&script, &mcap, &log, &pinned_path])
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&py.stdout).unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(got["counts"], expected_counts(&text), "{got}");
    assert_eq!(
        got["bad_hash"],
        serde_json::json!([]),
        "pinned RIHS01 hashes: {got}"
    );
    assert_eq!(got["mismatch"], serde_json::json!([]), "{got}");
    assert_eq!(
        got["statistics"].as_u64(),
        Some(
            got["counts"]
                .as_object()
                .unwrap()
                .values()
                .map(|v| v.as_u64().unwrap())
                .sum()
        )
    );
    assert_eq!(
        got["types"]["/tether/targets"],
        "visualization_msgs/msg/MarkerArray"
    );
}

#[test]
fn export_refuses_what_is_not_a_mission_log() {
    let dir = out_dir!("ros2");
    let junk = dir.join("junk.jsonl");
    std::fs::write(&junk, "{\"t\":0.0,\"kind\":\"refuel_done\"}\n").unwrap();
    let out = dir.join("junk.mcap");
    for (log, needle) in [
        (junk.to_str().unwrap(), "not a mission's log"),
        ("/nonexistent/x.jsonl", "cannot read event log"),
    ] {
        let o = tether!(&["export", log, "-o", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{}", stderr(&o));
    }
}

/// A real-time mission with `--ros2`, its ROS 2 side connected to a stand-in for rmw_zenohd
/// (a Zenoh router in Python) that decodes every sample with rosbags.
#[test]
fn a_live_mission_is_decoded_sample_for_sample_by_rosbags() {
    if !have_ros2_python() {
        return;
    }
    let _serial = tests::serial();
    let dir = out_dir!("ros2");
    let sc = tests::paper_with_targets(&dir, "live.toml", "[[20.0, 30.0], [30.0, 22.0]]");
    let log = dir.join("live.jsonl");
    let port = tests::free_port();
    let (py, out) = tests::python_ready(
        "ros2_live.py",
        &[port.to_string(), "0".into(), log.display().to_string()],
    );
    let o = tether!(&[
        "run",
        sc.to_str().unwrap(),
        "--mode",
        "realtime",
        "--rtf",
        "5",
        "--events",
        log.to_str().unwrap(),
        "--ros2",
        "--ros-domain-id",
        "0",
        "--ros2-connect",
        &format!("tcp/127.0.0.1:{port}"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let got = tests::python_report(py, out);
    assert_eq!(got["bad_attachment"], 0, "{got}");
    assert_eq!(got["bad_hash"], serde_json::json!([]), "{got}");
    assert_eq!(got["undecodable"], serde_json::json!([]), "{got}");
    assert_eq!(got["mismatch"], serde_json::json!([]), "{got}");
    let want = expected_counts(&std::fs::read_to_string(&log).unwrap());
    eprintln!("received {} of {want}", got["counts"]);
    for (topic, n) in want.as_object().unwrap() {
        let n = n.as_u64().unwrap();
        let k = got["counts"][topic].as_u64().unwrap_or(0);
        assert!(
            k * 100 >= n * 99 && k <= n,
            "{topic}: {k} of {n} samples arrived: {got}"
        );
    }
    let tokens: Vec<&str> = got["tokens"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    assert!(
        tokens.iter().any(|t| t.ends_with("/NN/%/%/tether")),
        "the node's token: {tokens:?}"
    );
    for topic in protocol::ros2::Topic::ALL {
        let name = protocol::ros2::graph::mangle(topic.name());
        assert!(
            tokens
                .iter()
                .any(|t| t.contains("/MP/%/%/tether/") && t.contains(&format!("/{name}/"))),
            "a publisher token for {}: {tokens:?}",
            topic.name()
        );
    }
}
