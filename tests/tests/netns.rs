//! Three hosts on one machine: world-sim, uav-agent and ugv-agent each in its own network
//! namespace with its own address, joined by veth pairs to a bridge (in a fourth namespace, so
//! the machine's own network is never touched). A mission completes in lockstep (its log equal
//! to `tether sim`'s) and in real time.
//!
//! Needs root (CI is root). Without it the test says so loudly and passes, unless
//! `TETHER_REQUIRE_NETNS=1` (set by .ci/run), which turns the skip into a failure.

use std::path::Path;
use std::process::Command;
use std::time::Duration;
use tests::{Host, bin, run_cli, start_mission, stdout, workspace_root};

fn can_make_namespaces() -> bool {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    let ip = Command::new("ip").arg("-V").output().is_ok();
    if root && ip {
        return true;
    }
    let why = if root {
        "iproute2 (ip) is missing"
    } else {
        "not root"
    };
    if std::env::var("TETHER_REQUIRE_NETNS").as_deref() == Ok("1") {
        panic!("network namespaces are required (TETHER_REQUIRE_NETNS=1) but {why}");
    }
    eprintln!(
        "SKIPPED: the three-host test needs root and iproute2 to make network namespaces ({why})"
    );
    false
}

fn ip(args: &[&str]) {
    let o = Command::new("ip").args(args).output().expect("ip runs");
    assert!(
        o.status.success(),
        "ip {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Three namespaced hosts on a bridge; deleted on drop, also when a test fails.
struct Lab {
    names: Vec<String>,
}

const HOSTS: [(&str, &str); 3] = [("w", "10.77.0.1"), ("a", "10.77.0.2"), ("g", "10.77.0.3")];

impl Lab {
    fn new() -> Self {
        let tag = format!("tether{}", std::process::id());
        let bridge = format!("{tag}-br");
        let mut lab = Lab {
            names: vec![bridge.clone()],
        };
        ip(&["netns", "add", &bridge]);
        ip(&["-n", &bridge, "link", "add", "br0", "type", "bridge"]);
        ip(&["-n", &bridge, "link", "set", "br0", "up"]);
        for (h, addr) in HOSTS {
            let ns = format!("{tag}-{h}");
            ip(&["netns", "add", &ns]);
            lab.names.push(ns.clone());
            // Interface names live in their namespace: no clash with parallel runs.
            let port = format!("v{h}");
            ip(&[
                "-n", &bridge, "link", "add", &port, "type", "veth", "peer", "name", "eth0",
                "netns", &ns,
            ]);
            ip(&["-n", &bridge, "link", "set", &port, "master", "br0"]);
            ip(&["-n", &bridge, "link", "set", &port, "up"]);
            ip(&[
                "-n",
                &ns,
                "addr",
                "add",
                &format!("{addr}/24"),
                "dev",
                "eth0",
            ]);
            ip(&["-n", &ns, "link", "set", "eth0", "up"]);
            ip(&["-n", &ns, "link", "set", "lo", "up"]);
        }
        lab
    }

    /// Host `i` (world, uav, ugv): its namespace and endpoint.
    fn host(&self, i: usize) -> Host {
        Host {
            wrap: vec![
                "ip".into(),
                "netns".into(),
                "exec".into(),
                self.names[i + 1].clone(),
            ],
            endpoint: format!("tcp/{}:7447", HOSTS[i].1),
        }
    }
}

impl Drop for Lab {
    fn drop(&mut self) {
        for n in &self.names {
            let _ = Command::new("ip").args(["netns", "del", n]).status();
        }
    }
}

fn s(x: &str) -> String {
    x.to_string()
}

#[test]
fn a_mission_completes_across_three_namespaced_hosts() {
    if !can_make_namespaces() {
        return;
    }
    let lab = Lab::new();
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("netns");
    std::fs::create_dir_all(&out).unwrap();
    let hosts = [lab.host(0), lab.host(1), lab.host(2)];
    let pid = std::process::id();

    // Lockstep: the paper's mission, equal to the in-process engine's.
    let log = out.join("lockstep.jsonl");
    let m = start_mission(
        bin!(),
        "scenarios/paper.toml",
        &[s("--events"), s(log.to_str().unwrap())],
        &[
            s("--mission"),
            format!("ns-lock-{pid}"),
            s("--mode"),
            s("lockstep"),
        ],
        [&hosts[0], &hosts[1], &hosts[2]],
    );
    tests::assert_all_completed(&m.finish(Duration::from_secs(120)));
    let sim = out.join("sim.jsonl");
    let o = run_cli(
        bin!(),
        &[
            "sim",
            "scenarios/paper.toml",
            "--events",
            sim.to_str().unwrap(),
        ],
    );
    assert!(o.status.success());
    assert!(
        std::fs::read(&log).unwrap() == std::fs::read(&sim).unwrap(),
        "the three-host log equals tether sim's"
    );

    // Real time: a short mission at five times real time (at ten, a scheduling hiccup of the
    // shared 2-core CI machine once cost a mission).
    let short = out.join("short.toml");
    let t = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap();
    let (a, b) = (
        t.find("points = [").unwrap(),
        t.find("]\n\n[processing]").unwrap() + 2,
    );
    std::fs::write(
        &short,
        format!(
            "{}points = [[5.0, 40.0], [12.0, 8.0], [40.0, 12.0]]{}",
            &t[..a],
            &t[b..]
        ),
    )
    .unwrap();
    let rlog = out.join("realtime.jsonl");
    let m = start_mission(
        bin!(),
        short.to_str().unwrap(),
        // Real latency across the bridge counts against the radio's bound at five times real
        // time (docs/faults.md): declare one, as a user of a real network would.
        &[
            s("--rtf"),
            s("5"),
            s("--max-delay"),
            s("0.5"),
            s("--events"),
            s(rlog.to_str().unwrap()),
        ],
        &[
            s("--mission"),
            format!("ns-rt-{pid}"),
            s("--mode"),
            s("realtime"),
        ],
        [&hosts[0], &hosts[1], &hosts[2]],
    );
    let outs = m.finish(Duration::from_secs(120));
    tests::assert_all_completed(&outs);
    assert!(stdout(&outs[0]).contains(r#""mode":"realtime""#));
    let c = run_cli(bin!(), &["check", "--strict", rlog.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(0), "{}", stdout(&c));
}
