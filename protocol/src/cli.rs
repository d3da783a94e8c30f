//! The flags every role process takes (docs/cli.md, "Processes"), shared by the per-crate
//! binaries and `tether world` / `tether agent`.

use crate::bus::NetOptions;
use crate::wire::Mode;
use clap::Args;
use std::path::PathBuf;

/// How a process joins the mission's network.
#[derive(Debug, Clone, Args)]
pub struct NetArgs {
    /// Mission id: processes of one mission share it; other missions' traffic is ignored.
    #[arg(long)]
    pub mission: String,
    /// Endpoint to listen on (repeatable), e.g. tcp/127.0.0.1:7447.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Endpoint of another process to connect to (repeatable).
    #[arg(long)]
    pub connect: Vec<String>,
    /// Zenoh configuration file (json5), read first; the flags above override it.
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// lockstep: every tick waits for all; realtime: the world follows the wall clock.
    #[arg(long, value_enum, default_value = "lockstep")]
    pub mode: Mode,
    /// Started by `tether run`: the world takes stdin's closing (the parent gone, however it
    /// died) as a stop and ends the mission; agents leave Ctrl-C to the world, which tells them.
    #[arg(long, hide = true)]
    pub parent_pipe: bool,
}

impl NetArgs {
    pub fn options(&self) -> NetOptions {
        NetOptions {
            mission: self.mission.clone(),
            listen: self.listen.clone(),
            connect: self.connect.clone(),
            zenoh_config: self.zenoh_config.clone(),
        }
    }
}

/// The UAV's and the UGV's flags: they need no scenario, the world sends the public spec.
#[derive(Debug, Clone, Args)]
pub struct AgentArgs {
    #[command(flatten)]
    pub net: NetArgs,
    /// Seconds to wait for the other processes to appear.
    #[arg(long, default_value_t = 30.0, value_parser = timeout_seconds)]
    pub join_timeout: f64,
}

/// The longest timeout a flag takes, s (11.6 days): longer is a typo, and would overflow a
/// wall-clock instant.
pub const MAX_TIMEOUT_S: f64 = 1e6;

/// A timeout flag's value: seconds, positive, at most [`MAX_TIMEOUT_S`].
pub fn timeout_seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("{s:?} is not a number of seconds"))?;
    if !(v.is_finite() && v > 0.0 && v <= MAX_TIMEOUT_S) {
        return Err(format!(
            "must be a positive number of seconds up to {MAX_TIMEOUT_S}, got {s}"
        ));
    }
    Ok(v)
}

/// The real-time factors a mission can be paced at.
pub const RTF_RANGE: std::ops::RangeInclusive<f64> = 1e-3..=1e6;

/// A `--rtf` value: within [`RTF_RANGE`].
pub fn rtf(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("{s:?} is not a number"))?;
    if !RTF_RANGE.contains(&v) {
        return Err(format!(
            "must be a real-time factor from {} to {}, got {s}",
            RTF_RANGE.start(),
            RTF_RANGE.end()
        ));
    }
    Ok(v)
}

/// Logs on stderr, filtered by RUST_LOG (default: warnings; Zenoh's own chatter only on errors).
pub fn init_tracing() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn,zenoh=error"));
    use std::io::IsTerminal;
    // Colour only for a person at a terminal: piped stderr (a log file, a test) stays plain.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
}

/// The longest a role process waits, once its exit code is known, for its runtime's leftover
/// tasks: the end of a mission must not wait on a peer that is gone.
pub const TEARDOWN: std::time::Duration = std::time::Duration::from_millis(500);

/// Runs a role process's future on a multi-thread tokio runtime (Zenoh needs one) and returns
/// its exit code: the whole `main` of every role binary, and of `tether world` / `tether agent`.
pub fn run_process(fut: impl std::future::Future<Output = u8>) -> u8 {
    match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => {
            let code = rt.block_on(fut);
            // The exit code is known: tasks Zenoh left on this runtime (a reconnect to a peer
            // that died, a blocking address lookup) are not waited for beyond the bound.
            rt.shutdown_timeout(TEARDOWN);
            code
        }
        Err(e) => {
            crate::say!("cannot start the async runtime: {e}");
            crate::exit::INFRA
        }
    }
}
