//! One Zenoh network, shared: observers watching a mission's telemetry (a plain Zenoh session,
//! and the README's Python snippet), garbage thrown at a mission's keys, two missions side by
//! side, and a second process claiming a role that is taken.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tests::{
    Host, Mission, bin, out_dir, run_cli, serial, start_mission, stderr, summary, workspace_root,
};

fn s(x: &str) -> String {
    x.to_string()
}

fn common(mission: &str, mode: &str) -> Vec<String> {
    vec![s("--mission"), s(mission), s("--mode"), s(mode)]
}

/// The paper's scenario with its points replaced by `targets`.
fn scenario(name: &str, targets: &str) -> PathBuf {
    let t = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap();
    let start = t.find("points = [").unwrap();
    let end = t.find("]\n\n[processing]").unwrap() + 2;
    let p = out_dir!("network").join(format!("{name}.toml"));
    std::fs::write(&p, format!("{}{targets}{}", &t[..start], &t[end..])).unwrap();
    p
}

/// A short mission over a radio whose declared bound covers real latency at ten times real time.
fn short() -> PathBuf {
    scenario(
        "short",
        "points = [[5.0, 40.0], [12.0, 8.0], [40.0, 12.0]]\n\n[comms]\nmax_delay = 0.5\n",
    )
}

/// `tether sim`'s log for a scenario and seed.
fn sim_log(scenario: &Path, seed: &str) -> Vec<u8> {
    let log = out_dir!("network").join(format!(
        "sim-{}-{seed}.jsonl",
        scenario.file_stem().unwrap().to_string_lossy()
    ));
    let o = run_cli(
        bin!(),
        &[
            "sim",
            scenario.to_str().unwrap(),
            "--seed",
            seed,
            "--events",
            log.to_str().unwrap(),
        ],
    );
    assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
    std::fs::read(&log).unwrap()
}

/// A plain Zenoh peer (what any client would open), listening on `listen`.
async fn plain_session(listen: &str, connect: &[&str]) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"peer\"").unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    c.insert_json5("listen/endpoints", &format!("[{listen:?}]"))
        .unwrap();
    let list: Vec<String> = connect.iter().map(|e| format!("{e:?}")).collect();
    c.insert_json5("connect/endpoints", &format!("[{}]", list.join(",")))
        .unwrap();
    zenoh::open(c).await.expect("a plain session opens")
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap()
}

/// `got` appears in `all` in order (telemetry may drop lines, never invent or reorder them).
fn is_subsequence(got: &[String], all: &[&str]) -> bool {
    let mut it = all.iter();
    got.iter().all(|g| it.any(|a| a == g))
}

#[test]
fn telemetry_reaches_a_plain_zenoh_subscriber_as_the_log_lines() {
    let _serial = serial();
    let mission = format!("tele-{}", std::process::id());
    let log = out_dir!("network").join("tele.jsonl");
    let observer = Host::local();
    let rt = runtime();
    let (session, rx) = rt.block_on(async {
        let session = plain_session(&observer.endpoint, &[]).await;
        let (tx, rx) = std::sync::mpsc::channel();
        let sub = session
            .declare_subscriber(format!("tether/{mission}/telemetry/events"))
            .callback(move |sample| {
                let json = sample.encoding() == &zenoh::bytes::Encoding::APPLICATION_JSON;
                let text = sample.payload().try_to_string().map(|s| s.into_owned());
                let _ = tx.send((json, text.unwrap_or_default()));
            })
            .await
            .unwrap();
        (session, (rx, sub))
    });
    let (w, a, g) = (Host::local(), Host::local(), Host::local());
    let m = start_mission(
        bin!(),
        short().to_str().unwrap(),
        &[
            s("--rtf"),
            s("10"),
            s("--events"),
            s(log.to_str().unwrap()),
            s("--connect"),
            observer.endpoint.clone(),
        ],
        &common(&mission, "realtime"),
        [&w, &a, &g],
    );
    let [wo, ao, go] = m.finish(Duration::from_secs(120));
    assert_eq!(wo.status.code(), Some(0), "{}", stderr(&wo));
    assert_eq!((ao.status.code(), go.status.code()), (Some(0), Some(0)));
    std::thread::sleep(Duration::from_millis(300));
    let (rx, sub) = rx;
    let got: Vec<(bool, String)> = rx.try_iter().collect();
    drop(sub);
    rt.block_on(async { session.close().await }).unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    let all: Vec<&str> = text.lines().collect();
    assert!(
        got.iter().all(|(json, _)| *json),
        "encoding application/json"
    );
    let lines: Vec<String> = got.into_iter().map(|(_, l)| l).collect();
    for l in &lines {
        let _: protocol::LogLine = serde_json::from_str(l).expect("a log line");
    }
    assert!(
        is_subsequence(&lines, &all),
        "telemetry lines are the log's, in order"
    );
    assert!(
        lines.len() * 10 >= all.len() * 9,
        "{} of {} lines arrived",
        lines.len(),
        all.len()
    );
    assert!(lines.last().unwrap().contains(r#""kind":"mission_end""#));
}

fn have_python_zenoh() -> bool {
    tests::python_has("zenoh", "TETHER_REQUIRE_PYZENOH", "eclipse-zenoh==1.10.2")
}

#[test]
fn the_readme_python_snippet_watches_a_live_mission() {
    if !have_python_zenoh() {
        return;
    }
    let _serial = serial();
    let mission = format!("py-{}", std::process::id());
    let log = out_dir!("network").join("py.jsonl");
    let (w, a, g) = (Host::local(), Host::local(), Host::local());
    let mut py = Command::new("python3")
        .args(["examples/watch.py", &mission, &w.endpoint])
        .current_dir(workspace_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read as it prints: the pipe would fill and stall it otherwise.
    let mut py_out = py.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        use std::io::Read;
        let _ = py_out.read_to_string(&mut s);
        s
    });
    let m = start_mission(
        bin!(),
        short().to_str().unwrap(),
        &[s("--rtf"), s("10"), s("--events"), s(log.to_str().unwrap())],
        &common(&mission, "realtime"),
        [&w, &a, &g],
    );
    let [wo, _, _] = m.finish(Duration::from_secs(120));
    assert_eq!(wo.status.code(), Some(0), "{}", stderr(&wo));
    let deadline = Instant::now() + Duration::from_secs(10);
    while py.try_wait().unwrap().is_none() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = py.kill();
    let out = py.wait_with_output().unwrap();
    let text_out = reader.join().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: Vec<String> = text_out.lines().map(str::to_string).collect();
    let text = std::fs::read_to_string(&log).unwrap();
    let all: Vec<&str> = text.lines().collect();
    assert!(
        is_subsequence(&printed, &all),
        "the snippet prints the log's lines"
    );
    assert!(
        printed.len() * 10 >= all.len() * 9,
        "{} of {}",
        printed.len(),
        all.len()
    );
    assert!(printed.last().unwrap().contains("mission_end"));
}

/// Frames that must all be rejected: (what, key suffix, bytes).
fn bad_frames(mission: &str) -> Vec<(&'static str, String, Vec<u8>)> {
    use protocol::Role;
    use protocol::codec::{Header, PROTOCOL_VERSION, encode};
    let header = |version, mission: &str, sender| Header {
        version,
        ..tests::forged_header(mission, sender)
    };
    let ack = protocol::wire::Ack {
        rejected: Default::default(),
    };
    let k = |suffix: &str| format!("tether/{mission}/{suffix}");
    let mut v = Vec::new();
    for key in [
        "uav/cmd",
        "ugv/cmd",
        "uav/site",
        "ugv/status",
        "world/obs/uav",
    ] {
        v.push(("garbage", k(key), b"\xff\x00 not a frame \x13\x37".to_vec()));
        v.push((
            "version",
            k(key),
            encode(&header(PROTOCOL_VERSION + 1, mission, Role::Uav), &ack),
        ));
        v.push((
            "mission",
            k(key),
            encode(
                &header(PROTOCOL_VERSION, "another-mission", Role::Uav),
                &ack,
            ),
        ));
        v.push((
            "oversized",
            k(key),
            vec![0u8; protocol::codec::MAX_FRAME + 1],
        ));
    }
    // A sender that does not publish on that key.
    v.push((
        "role",
        k("uav/cmd"),
        encode(&header(PROTOCOL_VERSION, mission, Role::Ugv), &ack),
    ));
    v.push((
        "role",
        k("uav/site"),
        encode(&header(PROTOCOL_VERSION, mission, Role::World), &ack),
    ));
    v
}

/// A lockstep mission of `sc` (seed 3, its log to `log`) whose world also connects to the
/// test's own session at `injector`.
fn injected(sc: &Path, log: &Path, mission: &str, injector: &Host) -> Mission {
    let (w, a, g) = (Host::local(), Host::local(), Host::local());
    start_mission(
        bin!(),
        sc.to_str().unwrap(),
        &[
            s("--seed"),
            s("3"),
            s("--events"),
            s(log.to_str().unwrap()),
            s("--connect"),
            injector.endpoint.clone(),
        ],
        &common(mission, "lockstep"),
        [&w, &a, &g],
    )
}

#[test]
fn garbage_on_the_mission_keys_is_counted_and_changes_nothing() {
    let _serial = serial();
    let mission = format!("bad-{}", std::process::id());
    let sc = scenario("bad", "random = 60");
    let log = out_dir!("network").join("bad.jsonl");
    let injector = Host::local();
    let rt = runtime();
    let session = rt.block_on(plain_session(&injector.endpoint, &[]));
    let m = injected(&sc, &log, &mission, &injector);
    // Throw every bad frame at the keys while the mission runs.
    let frames = bad_frames(&mission);
    let Mission {
        mut world,
        uav,
        ugv,
    } = m;
    let thrown = rt.block_on(async {
        let mut n = 0u64;
        let start = Instant::now();
        while world.try_wait().unwrap().is_none() && start.elapsed() < Duration::from_secs(120) {
            for (_, key, bytes) in &frames {
                session.put(key, bytes.clone()).await.unwrap();
                n += 1;
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        n
    });
    let [wo, ao, go] = Mission { world, uav, ugv }.finish(Duration::from_secs(30));
    rt.block_on(async { session.close().await }).unwrap();
    assert!(thrown > 0);
    assert!(wo.status.code().is_some_and(|c| c <= 1), "{}", stderr(&wo));
    assert!(ao.status.code().is_some_and(|c| c <= 1) && go.status.code().is_some_and(|c| c <= 1));
    let sum = summary(&wo);
    for what in ["garbage", "version", "mission", "oversized", "role"] {
        let n = sum["rejected"][what].as_u64().unwrap();
        assert!(n > 0, "{what} frames counted: {}", sum["rejected"]);
    }
    for role in ["world", "uav", "ugv"] {
        assert!(
            sum["rejected_by"][role].is_object(),
            "{}",
            sum["rejected_by"]
        );
    }
    assert!(
        std::fs::read(&log).unwrap() == sim_log(&sc, "3"),
        "the mission's log is unchanged by the garbage"
    );
}

#[test]
fn two_missions_on_one_network_run_as_if_alone() {
    let _serial = serial();
    let pid = std::process::id();
    let paper = workspace_root().join("scenarios/paper.toml");
    let hosts: Vec<Host> = (0..6).map(|_| Host::local()).collect();
    let logs = [
        out_dir!("network").join("iso-a.jsonl"),
        out_dir!("network").join("iso-b.jsonl"),
    ];
    let seeds = ["1", "8"];
    let mut runs = Vec::new();
    for i in 0..2 {
        let mut wargs = vec![
            s("--seed"),
            s(seeds[i]),
            s("--events"),
            s(logs[i].to_str().unwrap()),
        ];
        if i == 1 {
            // One network: mission B's world joins mission A's.
            wargs.extend([s("--connect"), hosts[0].endpoint.clone()]);
        }
        runs.push(start_mission(
            bin!(),
            paper.to_str().unwrap(),
            &wargs,
            &common(&format!("iso{i}-{pid}"), "lockstep"),
            [&hosts[3 * i], &hosts[3 * i + 1], &hosts[3 * i + 2]],
        ));
    }
    for (i, m) in runs.into_iter().enumerate() {
        let [wo, ao, go] = m.finish(Duration::from_secs(120));
        assert_eq!(wo.status.code(), Some(0), "mission {i}: {}", stderr(&wo));
        assert_eq!((ao.status.code(), go.status.code()), (Some(0), Some(0)));
        let sum = summary(&wo);
        assert_eq!(
            sum["rejected"],
            serde_json::json!({"oversized":0,"garbage":0,"version":0,"mission":0,"role":0,"replay":0,"instance":0}),
            "nothing of the other mission reached mission {i}"
        );
        assert!(
            std::fs::read(&logs[i]).unwrap() == sim_log(&paper, seeds[i]),
            "mission {i}'s log equals its run alone"
        );
    }
}

#[test]
fn a_second_process_in_a_taken_role_refuses_to_start() {
    let _serial = serial();
    let mission = format!("dup-{}", std::process::id());
    let (w, a, g) = (Host::local(), Host::local(), Host::local());
    let m = start_mission(
        bin!(),
        short().to_str().unwrap(),
        &[s("--rtf"), s("10")],
        &common(&mission, "realtime"),
        [&w, &a, &g],
    );
    std::thread::sleep(Duration::from_secs(3));
    let second = Host::local();
    let o = run_cli(
        bin!(),
        &[
            "agent",
            "uav",
            "--mission",
            &mission,
            "--mode",
            "realtime",
            "--listen",
            &second.endpoint,
            "--connect",
            &w.endpoint,
            "--join-timeout",
            "10",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "another uav process is already in mission \"{mission}\""
        )),
        "{}",
        stderr(&o)
    );
    let [wo, ao, go] = m.finish(Duration::from_secs(120));
    assert_eq!(
        wo.status.code(),
        Some(0),
        "the first mission goes on: {}",
        stderr(&wo)
    );
    assert_eq!((ao.status.code(), go.status.code()), (Some(0), Some(0)));
}

/// Zenoh refuses frames over the protocol's limit before buffering them: two 100 MB frames sent
/// to a waiting world leave its peak memory far below their size.
#[test]
fn oversized_frames_are_refused_before_they_are_buffered() {
    if !have_python_zenoh() {
        return;
    }
    let _serial = serial();
    let port = tests::free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mission = format!("rss-{}", std::process::id());
    let mut world = Command::new(bin!())
        .args([
            "world",
            "scenarios/field.toml",
            "--mission",
            &mission,
            "--listen",
            &endpoint,
        ])
        .args(["--join-timeout", "20"])
        .current_dir(workspace_root())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    let script = r#"
import json, sys, time, zenoh
mission, endpoint = sys.argv[1], sys.argv[2]
conf = zenoh.Config()
conf.insert_json5("mode", '"peer"')
conf.insert_json5("scouting/multicast/enabled", "false")
conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
s = zenoh.open(conf)
time.sleep(1.0)
big = bytes(100 * 1024 * 1024)
for key in ["uav/cmd", "ugv/cmd"]:
    s.put(f"tether/{mission}/{key}", big)
time.sleep(2.0)
s.close()
print("sent")
"#;
    let py = Command::new("python3")
        .args(["-c", script, &mission, &endpoint])
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    let status = std::fs::read_to_string(format!("/proc/{}/status", world.id())).unwrap();
    let peak_kb: u64 = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap();
    let _ = world.kill();
    let _ = world.wait();
    eprintln!("world peak after two 100 MB frames: {peak_kb} kB");
    assert!(
        peak_kb < 50_000,
        "the world peaked at {peak_kb} kB after two 100 MB frames"
    );
}

/// Frames heard on a mission's keys (telemetry aside), the first `most` of them.
type Capture = std::sync::Arc<std::sync::Mutex<Vec<(String, Vec<u8>)>>>;

async fn capture(
    session: &zenoh::Session,
    mission: &str,
    most: usize,
) -> (Capture, zenoh::pubsub::Subscriber<()>) {
    let got: Capture = Default::default();
    let g = got.clone();
    let sub = session
        .declare_subscriber(format!("tether/{mission}/**"))
        .callback(move |sample| {
            let key = sample.key_expr().as_str().to_string();
            let mut g = g.lock().unwrap();
            if !key.contains("/telemetry/") && g.len() < most {
                g.push((key, sample.payload().to_bytes().into_owned()));
            }
        })
        .await
        .unwrap();
    (got, sub)
}

/// Item 9 of the hardening issue: frames of an earlier run of the same mission id, frames of
/// this run played back, forged `End` frames and liveliness tokens of processes that never
/// speak are all counted or ignored, and the mission's log is what it would be alone.
#[test]
fn replayed_forged_and_mute_frames_change_nothing() {
    let _serial = serial();
    let mission = format!("replay-{}", std::process::id());
    let sc = scenario("replay", "random = 12");
    let injector = Host::local();
    let rt = runtime();
    let session = rt.block_on(plain_session(&injector.endpoint, &[]));
    let run = |log: &Path| injected(&sc, log, &mission, &injector);
    // A first run of this mission id, every frame captured.
    let (old, sub) = rt.block_on(capture(&session, &mission, 100_000));
    let outs =
        run(&out_dir!("network").join("replay-first.jsonl")).finish(Duration::from_secs(120));
    tests::assert_all_completed(&outs);
    drop(sub);
    let old = std::mem::take(&mut *old.lock().unwrap());
    assert!(old.len() > 100, "{} frames captured", old.len());
    // Tokens for every role from a process that never speaks the protocol.
    let tokens: Vec<_> = rt.block_on(async {
        let mut v = Vec::new();
        for role in ["world", "uav", "ugv"] {
            let key = format!("tether/{mission}/alive/{role}/deadbeef");
            v.push(session.liveliness().declare_token(key).await.unwrap());
        }
        v
    });
    let log = out_dir!("network").join("replay-second.jsonl");
    let (live, sub) = rt.block_on(capture(&session, &mission, 300));
    // Once its 300 frames are in, the capture stops subscribing: a subscriber that reads slowly
    // under a loaded machine holds reliable publishers up (docs/security.md).
    let mut sub = Some(sub);
    let Mission {
        mut world,
        uav,
        ugv,
    } = run(&log);
    let forged_end = |seq| {
        let header = protocol::codec::Header {
            instance: 0x5eed,
            seq,
            tick: 1,
            sim_time: 0.1,
            ..tests::forged_header(&mission, protocol::Role::World)
        };
        let end = protocol::wire::End {
            status: "completed".into(),
            exit_code: 0,
        };
        protocol::codec::encode(&header, &end)
    };
    let (mut played, mut old_at) = (0usize, 0usize);
    rt.block_on(async {
        let start = Instant::now();
        while world.try_wait().unwrap().is_none() && start.elapsed() < Duration::from_secs(120) {
            // The earlier run's frames, 200 at a time, round and round.
            for _ in 0..200 {
                let (key, bytes) = &old[old_at % old.len()];
                session.put(key, bytes.clone()).await.unwrap();
                old_at += 1;
            }
            // This run's own first frames, played back once they are all in.
            let now: Vec<_> = live.lock().unwrap().clone();
            if now.len() == 300 {
                sub.take();
                for (key, bytes) in &now {
                    session.put(key, bytes.clone()).await.unwrap();
                    played += 1;
                }
            }
            for seq in 1..=3 {
                let key = format!("tether/{mission}/world/end");
                session.put(key, forged_end(seq)).await.unwrap();
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    });
    let outs = Mission { world, uav, ugv }.finish(Duration::from_secs(30));
    drop((sub, tokens));
    rt.block_on(async { session.close().await }).unwrap();
    assert!(played > 0, "this run's frames were played back");
    tests::assert_all_completed(&outs);
    let sum = summary(&outs[0]);
    eprintln!("rejected: {}", sum["rejected"]);
    for what in ["replay", "instance"] {
        let n = sum["rejected"][what].as_u64().unwrap();
        assert!(n > 0, "{what} frames counted: {}", sum["rejected"]);
    }
    assert!(
        std::fs::read(&log).unwrap() == sim_log(&sc, "3"),
        "the mission's log is unchanged by the replays, the forged ends and the mute tokens"
    );
}
