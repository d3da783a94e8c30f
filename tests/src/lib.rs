//! Helpers shared by the end-to-end tests: where the CLI and the reference material are, and
//! how to run the CLI as a user would.

pub mod robots;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root (scenarios/ lives here).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// `../shared/` beside the checkout, if present.
///
/// Without it the tests that need it say so loudly and pass, unless `TETHER_REQUIRE_SHARED=1`
/// (set by .ci/run), which turns the skip into a failure so CI can never skip silently.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = workspace_root().join("../shared");
    if dir.join("tsplib/optimal.txt").exists() {
        return Some(dir);
    }
    if std::env::var("TETHER_REQUIRE_SHARED").as_deref() == Ok("1") {
        panic!(
            "../shared/ is required (TETHER_REQUIRE_SHARED=1) but missing at {}",
            dir.display()
        );
    }
    eprintln!("SKIPPED: ../shared/ not found beside the checkout; this test needs it");
    None
}

/// The `tether` binary under test. A macro, because Cargo sets `CARGO_BIN_EXE_*` only while it
/// compiles an integration test: it must expand there, not here.
#[macro_export]
macro_rules! bin {
    () => {
        env!("CARGO_BIN_EXE_tether-under-test")
    };
}

/// Runs the `tether` under test with `args` (a `&[&str]`) from the workspace root.
#[macro_export]
macro_rules! tether {
    ($args:expr) => {
        $crate::run_cli($crate::bin!(), $args)
    };
}

/// The test's own output folder `NAME` under Cargo's target tmp dir, created.
#[macro_export]
macro_rules! out_dir {
    ($name:expr) => {
        $crate::make_dir(std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join($name))
    };
}

/// Creates `dir` (and its parents) and returns it.
pub fn make_dir(dir: PathBuf) -> PathBuf {
    std::fs::create_dir_all(&dir).expect("a writable test folder");
    dir
}

/// The last stdout line (a summary) as JSON.
pub fn summary(o: &Output) -> serde_json::Value {
    let text = stdout(o);
    let last = text.lines().last().expect("a summary line");
    serde_json::from_str(last).expect("a JSON summary")
}

/// One multi-process mission at a time within a test binary: on a 2-core machine parallel
/// missions would steal the real-time ones' ticks and measure the machine, not the code.
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs the CLI binary `bin` with `args` from the workspace root. Test files pass
/// `env!("CARGO_BIN_EXE_tether-under-test")`, which Cargo sets only for integration tests.
pub fn run_cli(bin: &str, args: &[&str]) -> Output {
    Command::new(bin)
        .args(args)
        .current_dir(workspace_root())
        .output()
        .expect("the CLI binary runs")
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A free port on loopback for a process of a test to listen on: `tether run`'s own choice
/// (below the ephemeral range, so no outgoing connection of a running mission takes it first).
pub fn free_port() -> u16 {
    protocol::loopback::free_port().expect("a free loopback port")
}

/// Where one process of a hand-started mission runs: a command prefix (e.g. `ip netns exec
/// NS`, or nothing) and the endpoint it listens on.
#[derive(Debug, Clone)]
pub struct Host {
    pub wrap: Vec<String>,
    /// e.g. `tcp/10.0.0.1:7447`
    pub endpoint: String,
}

impl Host {
    /// A process on this machine, listening on a free loopback port.
    pub fn local() -> Self {
        Host {
            wrap: Vec::new(),
            endpoint: format!("tcp/127.0.0.1:{}", free_port()),
        }
    }
}

/// The three processes of a mission started by hand, as a user would on three machines: each
/// listens on its own host's endpoint, the UAV connects to the world, the UGV to both.
pub struct Mission {
    pub world: std::process::Child,
    pub uav: std::process::Child,
    pub ugv: std::process::Child,
}

/// Starts `tether world SCENARIO` with `world_args`, then both agents, all with `common`
/// flags (e.g. `--mission`, `--mode`, `--zenoh-config`). The world's stdout is piped.
pub fn start_mission(
    bin: &str,
    scenario: &str,
    world_args: &[String],
    common: &[String],
    hosts: [&Host; 3],
) -> Mission {
    let spawn = |host: &Host, args: Vec<String>, piped: bool| {
        let mut argv: Vec<String> = host.wrap.clone();
        argv.push(bin.to_string());
        argv.extend(args);
        argv.extend(common.iter().cloned());
        let mut c = Command::new(&argv[0]);
        c.args(&argv[1..])
            .current_dir(workspace_root())
            .stdin(std::process::Stdio::null())
            .stdout(if piped {
                std::process::Stdio::piped()
            } else {
                std::process::Stdio::null()
            })
            .stderr(std::process::Stdio::piped());
        c.spawn().expect("a process starts")
    };
    let [w, a, g] = hosts;
    let s = |x: &str| x.to_string();
    let mut wa = vec![s("world"), s(scenario), s("--listen"), w.endpoint.clone()];
    wa.extend(world_args.iter().cloned());
    let world = spawn(w, wa, true);
    let uav = spawn(
        a,
        vec![
            s("agent"),
            s("uav"),
            s("--listen"),
            a.endpoint.clone(),
            s("--connect"),
            w.endpoint.clone(),
        ],
        false,
    );
    let ugv = spawn(
        g,
        vec![
            s("agent"),
            s("ugv"),
            s("--listen"),
            g.endpoint.clone(),
            s("--connect"),
            w.endpoint.clone(),
            s("--connect"),
            a.endpoint.clone(),
        ],
        false,
    );
    Mission { world, uav, ugv }
}

impl Mission {
    /// Waits for all three (at most `timeout`, then kills them): outputs of world, UAV, UGV.
    pub fn finish(mut self, timeout: std::time::Duration) -> [Output; 3] {
        let deadline = std::time::Instant::now() + timeout;
        loop {
            let done = [&mut self.world, &mut self.uav, &mut self.ugv]
                .into_iter()
                .all(|c| c.try_wait().ok().flatten().is_some());
            if done || std::time::Instant::now() >= deadline {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let take = |c: &mut std::process::Child| {
            let _ = c.kill();
            let _ = c.wait();
            let mut out = Vec::new();
            let mut err = Vec::new();
            use std::io::Read;
            if let Some(mut s) = c.stdout.take() {
                let _ = s.read_to_end(&mut out);
            }
            if let Some(mut s) = c.stderr.take() {
                let _ = s.read_to_end(&mut err);
            }
            Output {
                status: c.wait().expect("reaped"),
                stdout: out,
                stderr: err,
            }
        };
        [
            take(&mut self.world),
            take(&mut self.uav),
            take(&mut self.ugv),
        ]
    }
}

/// Asserts that a mission's three processes (world, UAV, UGV) all exited 0, showing their
/// stderr otherwise.
pub fn assert_all_completed(outs: &[Output; 3]) {
    let codes: Vec<Option<i32>> = outs.iter().map(|o| o.status.code()).collect();
    assert_eq!(
        codes,
        vec![Some(0), Some(0), Some(0)],
        "world: {}{}\nuav: {}\nugv: {}",
        stdout(&outs[0]),
        stderr(&outs[0]),
        stderr(&outs[1]),
        stderr(&outs[2])
    );
}

/// The paper's scenario with 100 random targets instead of its ten, written into `dir`: a
/// large mission (tens of thousands of ticks under `paper`) for tests of size and speed.
pub fn hundred_target_scenario(dir: &Path) -> PathBuf {
    let base = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml"))
        .expect("scenarios/paper.toml");
    let start = base.find("[targets]").expect("a [targets] table");
    let end = base[start..]
        .find("[processing]")
        .expect("a [processing] table")
        + start;
    let path = dir.join("hundred.toml");
    std::fs::write(
        &path,
        format!(
            "{}[targets]\nrandom = 100\n\n{}",
            &base[..start],
            &base[end..]
        ),
    )
    .expect("a writable test folder");
    path
}

/// A CSV file with a header row (runs.csv, summary.csv, ...) as rows of column -> value.
pub fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            let f = split_csv(l);
            assert_eq!(f.len(), header.len(), "{l}");
            header.iter().cloned().zip(f).collect()
        })
        .collect()
}

/// Splits a CSV line with RFC 4180 quoting (as any CSV reader would).
pub fn split_csv(line: &str) -> Vec<String> {
    let (mut out, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut field)),
            (c, _) => field.push(c),
        }
    }
    out.push(field);
    out
}

/// Whether python3 imports `modules` (comma-separated, as `import` takes them). When not, the
/// caller skips (printing `pip`, the packages to install), unless `require` is set to 1 in the
/// environment: then the test fails, as CI wants.
pub fn python_has(modules: &str, require: &str, pip: &str) -> bool {
    let ok = std::process::Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        if std::env::var(require).as_deref() == Ok("1") {
            panic!("python3 with {modules} is required ({require}=1): pip install {pip}");
        }
        eprintln!("SKIPPED: python3 cannot import {modules} (pip install {pip})");
    }
    ok
}

/// The header of a frame a test forges or throws at a mission: this protocol version, `sender`,
/// process 1, the first sequence number, tick 0 (change what the test is about).
pub fn forged_header(mission: &str, sender: protocol::Role) -> protocol::codec::Header {
    protocol::codec::Header {
        version: protocol::codec::PROTOCOL_VERSION,
        mission: mission.to_string(),
        sender,
        instance: 1,
        seq: 1,
        tick: 0,
        sim_time: 0.0,
        part: None,
    }
}

/// The paper scenario with only `points` (a TOML array of [x, y] m) as its targets and the
/// radio's bound at 0.5 s, written to `dir/name`: the short real-time missions of the ROS 2
/// tests.
pub fn paper_with_targets(dir: &std::path::Path, name: &str, points: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/paper.toml")).unwrap();
    let (a, b) = (
        text.find("points = [").unwrap(),
        text.find("]\n\n[processing]").unwrap() + 2,
    );
    let sc = dir.join(name);
    let body = format!(
        "{}points = {points}{}\n[comms]\nmax_delay = 0.5\n",
        &text[..a],
        &text[b..]
    );
    std::fs::write(&sc, body).unwrap();
    sc
}

/// A Python helper of `tests/py` started with `args`, once it has printed "ready": the process,
/// and its stdout for the report it prints at the end.
pub fn python_ready(
    script: &str,
    args: &[String],
) -> (
    std::process::Child,
    std::io::BufReader<std::process::ChildStdout>,
) {
    let mut py = std::process::Command::new("python3")
        .arg(workspace_root().join("tests/py").join(script))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = std::io::BufReader::new(py.stdout.take().unwrap());
    let mut ready = String::new();
    std::io::BufRead::read_line(&mut out, &mut ready).unwrap();
    assert_eq!(ready.trim(), "ready", "{script} did not start");
    (py, out)
}

/// The report a [`python_ready`] helper printed, once it has exited successfully.
pub fn python_report(
    mut py: std::process::Child,
    mut out: std::io::BufReader<std::process::ChildStdout>,
) -> serde_json::Value {
    let mut report = String::new();
    std::io::Read::read_to_string(&mut out, &mut report).unwrap();
    let status = py.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut py.stderr.take().unwrap(), &mut err).unwrap();
    assert!(status.success(), "{err}");
    serde_json::from_str(report.trim()).unwrap_or_else(|e| panic!("{e}: {report}"))
}
