//! `tether run SCENARIO`: the mission as three OS processes over Zenoh on this machine.
//!
//! It spawns itself three times (`tether world`, `tether agent uav`, `tether agent ugv`) on
//! loopback with explicit endpoints on free ports and a mission id unique to the run, so runs in
//! parallel never cross; multicast scouting is off in every process. The world's summary is the
//! last stdout line. If a child dies before the world has finished, the others are killed and
//! the run exits 3 naming the one that died.

use crate::cli::RunArgs;
use crate::exit::{CliError, EXIT_USAGE};
use std::io::Read;
use std::net::TcpListener;
use std::process::{Child, Command, ExitStatus, Stdio};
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

pub fn run(args: &RunArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    // Validate what the user gave here, so a bad scenario is a usage error, not a dead child.
    crate::plan_cmd::load_with_faults(&args.scenario, args.seed, &args.faults)?;
    if !(args.rtf.is_finite() && args.rtf > 0.0) {
        return Err(CliError::Input(format!(
            "--rtf must be a positive number, got {}",
            args.rtf
        )));
    }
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
        .args(args.faults.to_args());
    if let Some(s) = args.seed {
        world_cmd.args(["--seed", &s.to_string()]);
    }
    if let Some(e) = &args.events {
        world_cmd.arg("--events").arg(e);
    }
    let spawn = |name: &'static str, cmd: &mut Command, piped: bool| -> Result<Proc, CliError> {
        cmd.stdin(Stdio::null())
            .stdout(if piped { Stdio::piped() } else { Stdio::null() });
        let child = cmd
            .spawn()
            .map_err(|e| CliError::Input(format!("cannot start the {name} process: {e}")))?;
        Ok(Proc {
            name,
            child,
            status: None,
        })
    };
    let mut procs = vec![spawn("world-sim", &mut world_cmd, true)?];
    let mut uav_cmd = Command::new(&exe);
    uav_cmd.args(["agent", "uav"]).args(net(pa, &[pw]));
    procs.push(spawn("uav-agent", &mut uav_cmd, false)?);
    let mut ugv_cmd = Command::new(&exe);
    ugv_cmd.args(["agent", "ugv"]).args(net(pg, &[pw, pa]));
    procs.push(spawn("ugv-agent", &mut ugv_cmd, false)?);

    let mut world_out = procs[0].child.stdout.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = world_out.read_to_string(&mut s);
        s
    });

    // Watch: the world's end ends the run; any other death first fails it.
    let world_status = loop {
        if let Some(s) = procs[0].poll() {
            break s;
        }
        // An agent that ends with a mission code (0 or 1) has heard the end and acknowledged
        // it; only another code or a signal is a death.
        let died = |p: &mut Proc| {
            p.poll()
                .is_some_and(|s| !matches!(s.code(), Some(0) | Some(1)))
        };
        if let Some(i) = (1..procs.len()).find(|&i| died(&mut procs[i])) {
            let status = procs[i].status.expect("polled");
            let name = procs[i].name;
            for p in procs.iter_mut() {
                p.kill();
            }
            let _ = reader.join();
            eprintln!(
                "tether: the {name} process died ({}); stopped the others",
                describe(status)
            );
            return Ok(protocol::exit::INFRA);
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    // The agents exit on their own once they have acknowledged the end.
    let grace = Instant::now() + Duration::from_secs(5);
    while procs[1..].iter_mut().any(|p| p.poll().is_none()) && Instant::now() < grace {
        std::thread::sleep(Duration::from_millis(10));
    }
    for p in procs.iter_mut() {
        p.kill();
    }
    let text = reader.join().unwrap_or_default();
    let code = world_status.code();
    match code {
        Some(0) | Some(1) => {
            let last = text.lines().last().unwrap_or("").to_string();
            writeln!(out, "{last}")?;
            Ok(code.unwrap_or(1) as u8)
        }
        Some(2) => Ok(EXIT_USAGE),
        _ => {
            eprintln!(
                "tether: the world-sim process ended with {}",
                describe(world_status)
            );
            Ok(protocol::exit::INFRA)
        }
    }
}
