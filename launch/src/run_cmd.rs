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
use protocol::Role;
use std::io::{BufRead, Read, Write};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A free port on loopback for a child to listen on (`protocol::loopback`).
fn free_port() -> Result<u16, CliError> {
    protocol::loopback::free_port()
        .map_err(|e| CliError::Input(format!("cannot find a free loopback port: {e}")))
}

fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

struct Proc {
    child: Child,
    status: Option<ExitStatus>,
    /// The child's stdin: closing it tells the child that this process is gone (it closes
    /// however this process dies, SIGKILL included).
    pipe: Option<std::process::ChildStdin>,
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

#[derive(Debug, Clone, Copy, PartialEq)]
enum Act {
    Kill,
    Restart,
}

/// A scripted process fault: at `at` sim seconds, `act` on the process holding `who`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Scripted {
    at: f64,
    act: Act,
    who: Role,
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
            let who = Role::ALL
                .into_iter()
                .find(|r| role == r.as_str() || role == r.process_name())
                .ok_or_else(|| bad("ROLE must be world, uav or ugv"))?;
            let at: f64 = t
                .parse()
                .ok()
                .filter(|x: &f64| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| bad("T must be a number of sim seconds >= 0"))?;
            if act == Act::Restart && who != Role::Ugv {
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

/// How to start each role's process: this binary, on loopback, in one mission.
struct Launcher<'a> {
    args: &'a RunArgs,
    exe: PathBuf,
    mission: String,
    /// The world's and the UAV's ports (the UGV connects to both; nobody connects to it).
    world_port: u16,
    uav_port: u16,
    events: Option<PathBuf>,
}

impl Launcher<'_> {
    /// The mission flags of a process listening on `listen` and connecting to `connect`.
    fn net(&self, listen: u16, connect: &[u16]) -> Vec<String> {
        let mut v = vec![
            "--mission".to_string(),
            self.mission.clone(),
            "--mode".into(),
            self.args.mode.as_str().into(),
            "--join-timeout".into(),
            self.args.join_timeout.to_string(),
            "--listen".into(),
            endpoint(listen),
            "--parent-pipe".into(),
        ];
        for &c in connect {
            v.push("--connect".into());
            v.push(endpoint(c));
        }
        v
    }

    /// Starts the process of `role`. A restarted UGV may listen anywhere: a fresh port avoids
    /// racing the dead one's.
    fn spawn(&self, role: Role) -> Result<Proc, CliError> {
        let a = self.args;
        let mut cmd = Command::new(&self.exe);
        match role {
            Role::World => {
                cmd.arg("world")
                    .arg(&a.scenario)
                    .args(self.net(self.world_port, &[]))
                    .args(["--rtf", &a.rtf.to_string()])
                    .args(a.faults.to_args())
                    .args(a.limits.to_args())
                    .args(a.policy.to_args())
                    .args(a.ros2.to_args());
                if let Some(s) = a.seed {
                    cmd.args(["--seed", &s.to_string()]);
                }
                if let Some(e) = &self.events {
                    cmd.arg("--events").arg(e);
                }
                cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
            }
            Role::Uav => {
                cmd.args(["agent", "uav"])
                    .args(self.net(self.uav_port, &[self.world_port]));
                cmd.stdout(Stdio::null());
            }
            Role::Ugv => {
                cmd.args(["agent", "ugv"])
                    .args(self.net(free_port()?, &[self.world_port, self.uav_port]));
                cmd.stdout(Stdio::null());
            }
        }
        let name = role.process_name();
        let mut child = cmd
            .stdin(Stdio::piped())
            .spawn()
            .map_err(|e| CliError::Input(format!("cannot start the {name} process: {e}")))?;
        Ok(Proc {
            pipe: child.stdin.take(),
            child,
            status: None,
        })
    }
}

/// The mission id: the user's, or one unique to this run.
fn mission_id(args: &RunArgs) -> Result<String, CliError> {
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
    Ok(mission)
}

pub fn run(args: &RunArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    // Validate what the user gave here, so a bad scenario is a usage error, not a dead child.
    let scenario = crate::input::load_with_faults(
        &args.scenario,
        args.seed,
        crate::input::mission_flags!(args),
    )?;
    world_sim::policy_args::refuse_oracle(&scenario).map_err(CliError::Input)?;
    // What `sim` refuses (no plan, a mission the online planner cannot fly safely) is refused
    // here too, before any process starts: the agents' spec in this mode, planned in-process.
    crate::engine::agents_accept(&scenario, args.mode)
        .map_err(|e| CliError::Input(format!("{}: {e}", args.scenario.display())))?;
    // --rtf and --join-timeout are range-checked by their flags' parsers.
    let script = parse_script(args)?;
    if args.ros2.external_ugv() && args.mode != protocol::wire::Mode::Realtime {
        return Err(CliError::Input(
            "--ugv external needs --mode realtime: a robot outside tether moves on the wall clock"
                .into(),
        ));
    }
    if args.ros2.enabled() {
        args.ros2.domain().map_err(CliError::Input)?;
    }
    args.ros2
        .check(args.mode == protocol::wire::Mode::Realtime, args.rtf)
        .map_err(CliError::Input)?;
    let drawn = crate::drawn::Drawn::new(args.events.as_deref(), &args.draw);
    drawn.check(&args.scenario)?;
    let launcher = Launcher {
        args,
        exe: std::env::current_exe()
            .map_err(|e| CliError::Input(format!("cannot find the tether binary: {e}")))?,
        mission: mission_id(args)?,
        world_port: free_port()?,
        uav_port: free_port()?,
        events: drawn.log_path(),
    };
    let mut procs = Procs::start(&launcher)?;
    let watched = procs.watch(&launcher, &script);
    let world_status = match watched {
        Ok(Watched::WorldEnded(s)) => s,
        Ok(Watched::AgentDied(role)) => return Ok(procs.agent_died(role)),
        Ok(Watched::Interrupted(sig)) => {
            let text = procs.interrupt();
            if let Some(line) = text.lines().last() {
                writeln!(out, "{line}")?;
            }
            protocol::say!("tether: interrupted (signal {sig}); the world ended the mission");
            return Ok((128 + sig) as u8);
        }
        Err(e) => {
            procs.kill_all();
            if let Some(log) = &launcher.events {
                drawn.abandon(log);
            }
            return Err(e);
        }
    };
    let took = procs.wait_agents();
    let text = procs.stop();
    match world_status.code() {
        Some(code @ (0 | 1)) => {
            writeln!(out, "{}", text.lines().last().unwrap_or(""))?;
            if let Some(log) = &launcher.events {
                drawn.finish(log)?;
            }
            Ok(code as u8)
        }
        Some(2) => Ok(EXIT_USAGE),
        _ => {
            procs.world_failed(world_status, &took);
            Ok(protocol::exit::INFRA)
        }
    }
}

/// How watching the mission ended.
enum Watched {
    WorldEnded(ExitStatus),
    AgentDied(Role),
    /// SIGINT or SIGTERM (its number) reached `tether run`.
    Interrupted(i32),
}

/// SIGINT and SIGTERM to `tether run`: the first one's number, 0 until one comes. Watched on a
/// thread of its own, so the rest of `run` stays plain blocking code.
fn watch_signals() -> Arc<AtomicI32> {
    let got = Arc::new(AtomicI32::new(0));
    let seen = got.clone();
    std::thread::spawn(move || {
        let Ok(rt) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        else {
            return;
        };
        rt.block_on(async move {
            use tokio::signal::unix::{SignalKind, signal};
            let (Ok(mut int), Ok(mut term)) = (
                signal(SignalKind::interrupt()),
                signal(SignalKind::terminate()),
            ) else {
                return;
            };
            loop {
                let n = tokio::select! {
                    _ = int.recv() => 2,
                    _ = term.recv() => 15,
                };
                let _ = seen.compare_exchange(0, n, Ordering::SeqCst, Ordering::SeqCst);
            }
        });
    });
    got
}

/// The three processes, indexed by role, and what reads the world's output.
struct Procs {
    by_role: [Proc; 3],
    scripted_dead: [bool; 3],
    stdout: Option<std::thread::JoinHandle<String>>,
    stderr: Option<std::thread::JoinHandle<()>>,
    /// When the world's mission clock started (real time), from its stderr.
    started: Arc<Mutex<Option<Instant>>>,
    /// A signal to `tether run` (0: none yet).
    signal: Arc<AtomicI32>,
}

impl Procs {
    fn start(l: &Launcher) -> Result<Self, CliError> {
        let mut world = l.spawn(Role::World)?;
        let uav = l.spawn(Role::Uav)?;
        let ugv = l.spawn(Role::Ugv)?;
        let mut world_out = world.child.stdout.take().expect("piped");
        let stdout = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = world_out.read_to_string(&mut s);
            s
        });
        let started = Arc::new(Mutex::new(None));
        let stderr =
            forward_world_stderr(world.child.stderr.take().expect("piped"), started.clone());
        Ok(Self {
            by_role: [world, uav, ugv],
            scripted_dead: [false; 3],
            stdout: Some(stdout),
            stderr: Some(stderr),
            started,
            signal: watch_signals(),
        })
    }

    fn get(&mut self, r: Role) -> &mut Proc {
        &mut self.by_role[r.index()]
    }

    /// Until the world ends, or an agent dies unscripted; plays the script meanwhile.
    fn watch(&mut self, l: &Launcher, script: &[Scripted]) -> Result<Watched, CliError> {
        let mut next = 0;
        loop {
            if let Some(s) = self.get(Role::World).poll() {
                return Ok(Watched::WorldEnded(s));
            }
            let sig = self.signal.load(Ordering::SeqCst);
            if sig != 0 {
                return Ok(Watched::Interrupted(sig));
            }
            let clock = *self.started.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(t0) = clock {
                let sim = t0.elapsed().as_secs_f64() * l.args.rtf;
                while let Some(&a) = script.get(next).filter(|a| a.at <= sim) {
                    next += 1;
                    self.play(l, a, sim)?;
                }
            }
            // An agent that ends with a mission code (0 or 1) has heard the end and
            // acknowledged it; only another code or a signal is a death.
            for r in [Role::Uav, Role::Ugv] {
                let died = self
                    .get(r)
                    .poll()
                    .is_some_and(|s| !matches!(s.code(), Some(0) | Some(1)));
                if died && !self.scripted_dead[r.index()] {
                    return Ok(Watched::AgentDied(r));
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// One scripted fault, at `sim` seconds.
    fn play(&mut self, l: &Launcher, a: Scripted, sim: f64) -> Result<(), CliError> {
        self.get(a.who).kill();
        self.scripted_dead[a.who.index()] = true;
        let what = match a.act {
            Act::Kill => format!("killed the {} process", a.who.process_name()),
            Act::Restart => {
                *self.get(a.who) = l.spawn(a.who)?;
                self.scripted_dead[a.who.index()] = false;
                format!("started a new {}", a.who.process_name())
            }
        };
        protocol::say!("tether: {what} at t = {sim:.2} s sim (scripted)");
        Ok(())
    }

    /// An agent died before the world ended: stop everything; exit 3 naming it.
    fn agent_died(&mut self, r: Role) -> u8 {
        let status = self.get(r).status.expect("polled");
        self.stop();
        protocol::say!(
            "tether: the {} process died ({}); stopped the others",
            r.process_name(),
            describe(status)
        );
        protocol::exit::INFRA
    }

    /// The agents exit on their own once they have acknowledged the end (or lost the world):
    /// how long each took, waiting at most 5 s.
    fn wait_agents(&mut self) -> [Option<Duration>; 3] {
        let ended = Instant::now();
        let mut took = [None; 3];
        let grace = ended + Duration::from_secs(5);
        loop {
            for r in [Role::Uav, Role::Ugv] {
                if took[r.index()].is_none() && self.get(r).poll().is_some() {
                    took[r.index()] = Some(ended.elapsed());
                }
            }
            let all = [Role::Uav, Role::Ugv]
                .iter()
                .all(|&r| self.get(r).poll().is_some());
            if all || Instant::now() >= grace {
                return took;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// A signal reached `tether run`: the world is told (its pipe closed) and ends the mission,
    /// logging a failed `mission_end`; it has 5 s before it is killed. Returns its stdout.
    fn interrupt(&mut self) -> String {
        drop(self.get(Role::World).pipe.take());
        let deadline = Instant::now() + Duration::from_secs(5);
        while self.get(Role::World).poll().is_none() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
        self.wait_agents();
        self.stop()
    }

    fn kill_all(&mut self) {
        for p in self.by_role.iter_mut() {
            p.kill();
        }
    }

    /// Kills what is left and collects the world's stdout.
    fn stop(&mut self) -> String {
        self.kill_all();
        let text = self.stdout.take().and_then(|h| h.join().ok());
        if let Some(h) = self.stderr.take() {
            let _ = h.join();
        }
        text.unwrap_or_default()
    }

    /// The world ended without a mission code: say how, and how the agents ended.
    fn world_failed(&mut self, world: ExitStatus, took: &[Option<Duration>; 3]) {
        let agents: Vec<String> = [Role::Uav, Role::Ugv]
            .into_iter()
            .filter(|r| !self.scripted_dead[r.index()])
            .map(
                |r| match (took[r.index()], self.by_role[r.index()].status) {
                    (Some(d), Some(s)) if s.code().is_some() => format!(
                        "{} ended with {} {:.2} s later",
                        r.process_name(),
                        describe(s),
                        d.as_secs_f64()
                    ),
                    _ => format!("{} did not end by itself and was killed", r.process_name()),
                },
            )
            .collect();
        let how = if self.scripted_dead[Role::World.index()] {
            "was killed (scripted)".to_string()
        } else {
            format!("ended with {}", describe(world))
        };
        protocol::say!("tether: the world-sim process {how}; {}", agents.join("; "));
    }
}
