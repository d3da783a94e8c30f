//! `tether run SCENARIO`: the mission as three OS processes over Zenoh on this machine.
//!
//! It spawns itself three times (`tether world`, `tether agent uav`, `tether agent ugv`) on
//! loopback with explicit endpoints on free ports and a mission id unique to the run, so runs in
//! parallel never cross; multicast scouting is off in every process. The world's summary is the
//! last stdout line. If a child dies before the world has finished, the others are killed and
//! the run exits 3 naming the one that died — unless its death was scripted (`--kill`,
//! `--restart`, real-time mode only), which is timed in sim seconds from the world's "mission
//! clock started" line on its stderr (forwarded to ours).

use crate::cli::RunArgs;
use crate::exit::{CliError, EXIT_USAGE};
use std::io::{BufRead, Read, Write};
use std::net::TcpListener;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A free TCP port on loopback (bound, then released for the child to take).
fn free_port() -> Result<u16, CliError> {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .map_err(|e| CliError::Input(format!("cannot find a free loopback port: {e}")))
}

fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

struct Proc {
    name: &'static str,
    child: Child,
    status: Option<ExitStatus>,
}

impl Proc {
    fn poll(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.try_wait().ok().flatten();
        }
        self.status
    }

    fn kill(&mut self) {
        if self.poll().is_none() {
            let _ = self.child.kill();
            self.status = self.child.wait().ok();
        }
    }
}

fn describe(s: ExitStatus) -> String {
    match s.code() {
        Some(c) => format!("exit code {c}"),
        None => {
            #[cfg(unix)]
            {
                use std::os::unix::process::ExitStatusExt;
                if let Some(sig) = s.signal() {
                    return format!("signal {sig}");
                }
            }
            "an unknown status".into()
        }
    }
}

/// The three processes, in `procs` order.
const NAMES: [&str; 3] = ["world-sim", "uav-agent", "ugv-agent"];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Act {
    Kill,
    Restart,
}

/// A scripted process fault: at `at` sim seconds, `act` on process `who` (index in `NAMES`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Scripted {
    at: f64,
    act: Act,
    who: usize,
}

fn parse_script(args: &RunArgs) -> Result<Vec<Scripted>, CliError> {
    let mut v = Vec::new();
    for (flag, act, list) in [
        ("--kill", Act::Kill, &args.kill),
        ("--restart", Act::Restart, &args.restart),
    ] {
        for item in list {
            let bad = |why: &str| CliError::Input(format!("{flag} {item}: {why}"));
            let (role, t) = item.split_once('@').ok_or_else(|| bad("expected ROLE@T"))?;
            let who = match role {
                "world" | "world-sim" => 0,
                "uav" | "uav-agent" => 1,
                "ugv" | "ugv-agent" => 2,
                _ => return Err(bad("ROLE must be world, uav or ugv")),
            };
            let at: f64 = t
                .parse()
                .ok()
                .filter(|x: &f64| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| bad("T must be a number of sim seconds >= 0"))?;
            if act == Act::Restart && who != 2 {
                return Err(bad(
                    "only the ugv-agent can be restarted (the world holds the mission's truth and the UAV its plan)",
                ));
            }
            v.push(Scripted { at, act, who });
        }
    }
    if !v.is_empty() && args.mode != protocol::wire::Mode::Realtime {
        return Err(CliError::Input(
            "--kill and --restart need --mode realtime (in lockstep every tick waits for every process)"
                .into(),
        ));
    }
    v.sort_by(|a, b| a.at.total_cmp(&b.at));
    Ok(v)
}

/// Forwards the world's stderr to ours, line by line, and notes when its mission clock starts.
fn forward_world_stderr(
    err: std::process::ChildStderr,
    started: Arc<Mutex<Option<Instant>>>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(err).lines() {
            let Ok(line) = line else { break };
            if line.starts_with(world_sim::shell::MISSION_STARTED) {
                *started.lock().unwrap_or_else(|e| e.into_inner()) = Some(Instant::now());
            }
            // One write per line, so lines of processes sharing the stream cannot splice.
            let _ = std::io::stderr().write_all(format!("{line}\n").as_bytes());
        }
    })
}

pub fn run(args: &RunArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    // Validate what the user gave here, so a bad scenario is a usage error, not a dead child.
    let scenario =
        crate::plan_cmd::load_with_faults(&args.scenario, args.seed, &args.faults, &args.policy)?;
    world_sim::policy_args::refuse_oracle(&scenario).map_err(CliError::Input)?;
    if !(args.rtf.is_finite() && args.rtf > 0.0) {
        return Err(CliError::Input(format!(
            "--rtf must be a positive number, got {}",
            args.rtf
        )));
    }
    let script = parse_script(args)?;
    let mission = match &args.mission {
        Some(m) => m.clone(),
        None => format!(
            "run-{}-{}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.subsec_nanos())
                .unwrap_or(0)
        ),
    };
    protocol::keys::Keys::new(&mission).map_err(|e| CliError::Input(e.to_string()))?;
    let exe = std::env::current_exe()
        .map_err(|e| CliError::Input(format!("cannot find the tether binary: {e}")))?;
    let (pw, pa, pg) = (free_port()?, free_port()?, free_port()?);
    let mode = args.mode.as_str();
    let net = |listen: u16, connect: &[u16]| {
        let mut v = vec![
            "--mission".to_string(),
            mission.clone(),
            "--mode".into(),
            mode.into(),
            "--listen".into(),
            endpoint(listen),
        ];
        for &c in connect {
            v.push("--connect".into());
            v.push(endpoint(c));
        }
        v
    };
    let mut world_cmd = Command::new(&exe);
    world_cmd
        .arg("world")
        .arg(&args.scenario)
        .args(net(pw, &[]))
        .args(["--rtf", &args.rtf.to_string()])
        .args(args.faults.to_args())
        .args(args.policy.to_args());
    if let Some(s) = args.seed {
        world_cmd.args(["--seed", &s.to_string()]);
    }
    let drawn = crate::drawn::Drawn::new(args.events.as_deref(), &args.draw);
    let events = drawn.log_path();
    if let Some(e) = &events {
        world_cmd.arg("--events").arg(e);
    }
    let spawn = |name: &'static str, cmd: &mut Command, world: bool| -> Result<Proc, CliError> {
        cmd.stdin(Stdio::null())
            .stdout(if world { Stdio::piped() } else { Stdio::null() });
        if world {
            cmd.stderr(Stdio::piped());
        }
        let child = cmd
            .spawn()
            .map_err(|e| CliError::Input(format!("cannot start the {name} process: {e}")))?;
        Ok(Proc {
            name,
            child,
            status: None,
        })
    };
    // The UGV connects to both others and nobody connects to it, so a restarted one may listen
    // anywhere: a fresh port avoids racing the dead one's.
    let ugv_cmd = |listen: u16| {
        let mut c = Command::new(&exe);
        c.args(["agent", "ugv"]).args(net(listen, &[pw, pa]));
        c
    };
    let mut procs = vec![spawn(NAMES[0], &mut world_cmd, true)?];
    let mut uav_cmd = Command::new(&exe);
    uav_cmd.args(["agent", "uav"]).args(net(pa, &[pw]));
    procs.push(spawn(NAMES[1], &mut uav_cmd, false)?);
    procs.push(spawn(NAMES[2], &mut ugv_cmd(pg), false)?);

    let mut world_out = procs[0].child.stdout.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = world_out.read_to_string(&mut s);
        s
    });
    let started = Arc::new(Mutex::new(None));
    let err_reader = forward_world_stderr(
        procs[0].child.stderr.take().expect("piped"),
        started.clone(),
    );

    // Watch: the world's end ends the run; any other death first fails it, unless scripted.
    let mut next = 0;
    let mut scripted_dead = [false; 3];
    let world_status = loop {
        if let Some(s) = procs[0].poll() {
            break s;
        }
        let clock = *started.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(t0) = clock {
            let sim = t0.elapsed().as_secs_f64() * args.rtf;
            while let Some(&a) = script.get(next).filter(|a| a.at <= sim) {
                next += 1;
                procs[a.who].kill();
                scripted_dead[a.who] = true;
                let what = match a.act {
                    Act::Kill => format!("killed the {} process", NAMES[a.who]),
                    Act::Restart => {
                        match free_port().and_then(|p| spawn(NAMES[2], &mut ugv_cmd(p), false)) {
                            Ok(p) => procs[2] = p,
                            Err(e) => {
                                for p in procs.iter_mut() {
                                    p.kill();
                                }
                                return Err(e);
                            }
                        }
                        scripted_dead[2] = false;
                        "started a new ugv-agent".into()
                    }
                };
                protocol::say!("tether: {what} at t = {sim:.2} s sim (scripted)");
            }
        }
        // An agent that ends with a mission code (0 or 1) has heard the end and acknowledged
        // it; only another code or a signal is a death.
        let died = |p: &mut Proc| {
            p.poll()
                .is_some_and(|s| !matches!(s.code(), Some(0) | Some(1)))
        };
        if let Some(i) = (1..procs.len()).find(|&i| !scripted_dead[i] && died(&mut procs[i])) {
            let status = procs[i].status.expect("polled");
            let name = procs[i].name;
            for p in procs.iter_mut() {
                p.kill();
            }
            let _ = reader.join();
            let _ = err_reader.join();
            protocol::say!(
                "tether: the {name} process died ({}); stopped the others",
                describe(status)
            );
            return Ok(protocol::exit::INFRA);
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    // The agents exit on their own once they have acknowledged the end (or lost the world).
    let ended = Instant::now();
    let mut took = [None; 3];
    let grace = ended + Duration::from_secs(5);
    loop {
        for (i, p) in procs.iter_mut().enumerate().skip(1) {
            if took[i].is_none() && p.poll().is_some() {
                took[i] = Some(ended.elapsed());
            }
        }
        if procs[1..].iter_mut().all(|p| p.poll().is_some()) || Instant::now() >= grace {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    for p in procs.iter_mut() {
        p.kill();
    }
    let text = reader.join().unwrap_or_default();
    let _ = err_reader.join();
    let code = world_status.code();
    match code {
        Some(0) | Some(1) => {
            let last = text.lines().last().unwrap_or("").to_string();
            writeln!(out, "{last}")?;
            if let Some(log) = &events {
                drawn.finish(log)?;
            }
            Ok(code.unwrap_or(1) as u8)
        }
        Some(2) => Ok(EXIT_USAGE),
        _ => {
            let agents: Vec<String> = (1..3)
                .filter(|&i| !scripted_dead[i])
                .map(|i| match (took[i], procs[i].status) {
                    (Some(d), Some(s)) if s.code().is_some() => format!(
                        "{} ended with {} {:.2} s later",
                        NAMES[i],
                        describe(s),
                        d.as_secs_f64()
                    ),
                    _ => format!("{} did not end by itself and was killed", NAMES[i]),
                })
                .collect();
            let how = if scripted_dead[0] {
                "was killed (scripted)".to_string()
            } else {
                format!("ended with {}", describe(world_status))
            };
            protocol::say!("tether: the world-sim process {how}; {}", agents.join("; "));
            Ok(protocol::exit::INFRA)
        }
    }
}
