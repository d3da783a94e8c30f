//! What every process shell shares: joining the mission (the other roles' processes, matched
//! publishers), and the agent processes' loop, which only moves frames between the bus and an
//! [`AgentDriver`]. Nothing here decides anything about a tick.

use crate::bus::{Bus, Pub};
use crate::cli::AgentArgs;
use crate::driver::{Agent, AgentDriver};
use crate::exit;
use crate::peers::{PeerChange, PeerEvent, Peers};
use crate::wire::{Ack, End, Mode, Refusal, SpecMsg, spec_hash};
use crate::{Role, codec::Header};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::time::{Duration, Instant};
use tokio::sync::mpsc::UnboundedReceiver;

/// Why a process gave up before or during the mission.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShellError {
    /// A peer did not appear in time.
    Join(String),
    /// A peer disappeared.
    Lost(Role),
    /// Another process already holds this process's role in the mission.
    Duplicate { role: Role, mission: String },
}

impl std::fmt::Display for ShellError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShellError::Join(w) => write!(f, "{w}"),
            ShellError::Lost(r) => write!(f, "lost the {} process", r.as_str()),
            ShellError::Duplicate { role, mission } => write!(
                f,
                "another {} process is already in mission {mission:?}: refusing to start a second one (pick another --mission, or stop the other)",
                role.as_str()
            ),
        }
    }
}

impl ShellError {
    /// A duplicate role is the user's mistake (2); the rest is infrastructure (3).
    pub fn exit_code(&self) -> u8 {
        match self {
            ShellError::Duplicate { .. } => exit::USAGE,
            _ => exit::INFRA,
        }
    }
}

/// [`Peers`] fed from the bus's liveliness stream, with the wall clock as its time.
pub struct PeerWatch {
    rx: UnboundedReceiver<PeerEvent>,
    peers: Peers,
}

impl PeerWatch {
    pub fn new(rx: UnboundedReceiver<PeerEvent>, me: Role, instance: u64) -> Self {
        Self {
            rx,
            peers: Peers::new(me, instance),
        }
    }

    /// The next change that matters (`None`: the bus is gone).
    pub async fn next(&mut self) -> Option<PeerChange> {
        if let Some(c) = self.peers.poll_queued() {
            return Some(c);
        }
        loop {
            let ev = match self.peers.poll_timeout() {
                Some(at) => tokio::select! {
                    ev = self.rx.recv() => ev?,
                    _ = tokio::time::sleep_until(at.into()) => {
                        match self.peers.handle_timeout(Instant::now()) {
                            Some(c) => return Some(c),
                            None => continue,
                        }
                    }
                },
                None => self.rx.recv().await?,
            };
            if let Some(c) = self.peers.apply(ev, Instant::now()) {
                return Some(c);
            }
        }
    }

    pub fn has(&self, r: Role) -> bool {
        self.peers.has(r)
    }
}

/// The mission's processes as `bus`'s process sees them.
pub async fn peers(bus: &Bus) -> Result<PeerWatch, crate::bus::BusError> {
    Ok(PeerWatch::new(
        bus.watch_peers().await?,
        bus.role,
        bus.instance,
    ))
}

/// Waits until every role in `need` is held, then a moment more for tokens still on their way;
/// refuses when another process already holds this one's role.
pub async fn wait_for_peers(
    peers: &mut PeerWatch,
    need: &[Role],
    timeout: Duration,
    bus: &Bus,
) -> Result<(), ShellError> {
    let mission = bus.mission.as_str();
    let deadline = Instant::now() + timeout;
    let duplicate = |r: Role| ShellError::Duplicate {
        role: r,
        mission: mission.to_string(),
    };
    let me = peers.peers.role();
    while !need.iter().all(|&r| peers.has(r)) {
        let left = deadline.saturating_duration_since(Instant::now());
        match tokio::time::timeout(left, peers.next()).await {
            Ok(Some(PeerChange::Duplicate(r))) if r == me => return Err(duplicate(r)),
            Ok(Some(_)) => {}
            Ok(None) | Err(_) => {
                let missing: Vec<&str> = need
                    .iter()
                    .filter(|&&r| !peers.has(r))
                    .map(|r| r.process_name())
                    .collect();
                return Err(ShellError::Join(format!(
                    "timed out after {} s waiting for the {} of mission {mission:?} ({}): start {} with the same --mission, reachable at these endpoints, or give a longer --join-timeout",
                    timeout.as_secs_f64(),
                    missing.join(" and the "),
                    bus.reach,
                    if missing.len() == 1 { "it" } else { "them" }
                )));
            }
        }
    }
    // The holder of this role may be reachable only through a peer met a moment ago.
    let settle = Instant::now() + SETTLE;
    while let Ok(Some(c)) = tokio::time::timeout_at(settle.into(), peers.next()).await {
        if c == PeerChange::Duplicate(me) {
            return Err(duplicate(me));
        }
    }
    Ok(())
}

/// How long a joining process listens for another holder of its role after meeting the others.
const SETTLE: Duration = Duration::from_millis(150);

/// Waits until each publisher has a matched subscriber.
pub async fn wait_matched(pubs: &[&Pub], timeout: Duration) -> Result<(), ShellError> {
    let deadline = Instant::now() + timeout;
    for p in pubs {
        while !p.matched().await {
            if Instant::now() >= deadline {
                return Err(ShellError::Join(
                    "a peer's subscriptions did not arrive in time".into(),
                ));
            }
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
    }
    Ok(())
}

/// Peak resident memory of this process in kB (Linux `VmHWM`), if known.
pub fn peak_rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// With `TETHER_REPORT_RSS=1`, prints `peak_rss_kb <role> <kB>` on stderr (for benchmarks).
pub fn report_rss(role: &str) {
    if std::env::var("TETHER_REPORT_RSS").as_deref() == Ok("1")
        && let Some(kb) = peak_rss_kb()
    {
        // One write, so lines from processes sharing the stream cannot splice together.
        use std::io::Write;
        let _ = std::io::stderr().write_all(format!("peak_rss_kb {role} {kb}\n").as_bytes());
    }
}

/// Opens the bus; a failure comes with its exit code and a message for the user.
pub async fn open(opts: &crate::bus::NetOptions, role: Role) -> Result<Bus, (u8, String)> {
    Bus::open(opts, role)
        .await
        .map_err(|e| (e.exit_code(), e.to_string()))
}

/// Why an agent process stops: its exit code and what to tell the user.
type Stop = (u8, String);

fn infra(e: impl std::fmt::Display) -> Stop {
    (exit::INFRA, e.to_string())
}

/// An agent process's subscriptions and publishers.
struct AgentIo<A: Agent> {
    spec: UnboundedReceiver<(Header, SpecMsg)>,
    obs: UnboundedReceiver<(Header, A::Obs)>,
    peer_in: UnboundedReceiver<(Header, A::PeerIn)>,
    end: UnboundedReceiver<(Header, End)>,
    peers: PeerWatch,
    cmd: Pub,
    radio: Pub,
    ack: Pub,
    refusal: Pub,
}

impl<A: Agent> AgentIo<A>
where
    A::Obs: DeserializeOwned + Send + 'static,
    A::PeerIn: DeserializeOwned + Send + 'static,
    A::PeerOut: Serialize,
    A::Cmd: Serialize,
{
    async fn open(bus: &Bus) -> Result<Self, crate::bus::BusError> {
        let k = &bus.keys;
        let io = Self {
            spec: bus.subscribe(k.spec(), Role::World).await?,
            obs: bus.subscribe(k.observation(A::ROLE), Role::World).await?,
            peer_in: bus.subscribe(k.radio(A::PEER), A::PEER).await?,
            end: bus.subscribe(k.end(), Role::World).await?,
            peers: peers(bus).await?,
            cmd: bus.publisher(k.command(A::ROLE)).await?,
            radio: bus.publisher(k.radio(A::ROLE)).await?,
            ack: bus.publisher(k.ack(A::ROLE)).await?,
            refusal: bus.publisher(k.refusal(A::ROLE)).await?,
        };
        bus.announce().await?;
        Ok(io)
    }

    /// Meets the world and the other agent, then takes the mission spec and checks it.
    async fn join(&mut self, bus: &Bus, args: &AgentArgs) -> Result<SpecMsg, Stop> {
        let join = Duration::from_secs_f64(args.join_timeout);
        wait_for_peers(&mut self.peers, &[Role::World, A::PEER], join, bus)
            .await
            .map_err(|e| (e.exit_code(), e.to_string()))?;
        wait_matched(&[&self.cmd, &self.radio, &self.ack, &self.refusal], join)
            .await
            .map_err(infra)?;
        let spec = tokio::select! {
            Some((_, s)) = self.spec.recv() => s,
            Some(PeerChange::Lost(r)) = self.peers.next() => return Err(infra(ShellError::Lost(r))),
            _ = tokio::time::sleep(join) => return Err(infra("no mission spec from the world")),
        };
        if let Err((code, reason)) = check_spec::<A>(&spec, args.net.mode) {
            // The world ends the mission with the reason at once instead of waiting for us.
            let refusal = Refusal {
                reason: reason.clone(),
            };
            let _ = self.refusal.send(0, 0.0, &refusal).await;
            // It arrived once the world ends the mission; acknowledge the end as usual.
            if let Ok(Some(_)) = tokio::time::timeout(join, self.end.recv()).await {
                let ack = Ack {
                    rejected: bus.rejects(),
                };
                let _ = self.ack.send(0, 0.0, &ack).await;
            }
            return Err((code, reason));
        }
        Ok(spec)
    }

    /// Publishes what the driver stepped: the radio message, then the command.
    async fn send(&mut self, driver: &mut AgentDriver<A>, dt: f64) -> Result<(), Stop> {
        while let Some(step) = driver.poll_step() {
            let t = step.tick as f64 * dt;
            if let Some((_, m)) = &step.radio {
                self.radio.send(step.tick, t, m).await.map_err(infra)?;
            }
            self.cmd
                .send(step.tick, t, &step.command)
                .await
                .map_err(infra)?;
        }
        Ok(())
    }

    /// A change among the other processes: whether the mission can go on.
    fn peer_change(&self, c: PeerChange, mode: Mode) -> Result<(), Stop> {
        let me = A::ROLE.as_str();
        match c {
            // In real time the other agent may die and be restarted; the mission goes on (the
            // planner's bounds cover its silence). Without the world nothing can.
            PeerChange::Lost(r) if r == Role::World || mode == Mode::Lockstep => {
                Err(infra(ShellError::Lost(r)))
            }
            PeerChange::Lost(r) => {
                crate::say!("{me}-agent: lost the {} process; going on", r.as_str());
                Ok(())
            }
            PeerChange::Duplicate(r) => {
                crate::say!(
                    "{me}-agent: a second {} process appeared in this mission (a restart, or a duplicate that will refuse to start); this one carries on",
                    r.as_str()
                );
                Ok(())
            }
            PeerChange::Joined(_) => Ok(()),
        }
    }

    /// The world ended the mission: acknowledge, stay until it has gone (at most 2 s).
    async fn finish(mut self, bus: Bus, end: End) -> u8 {
        let _ = self
            .ack
            .send(
                0,
                0.0,
                &Ack {
                    rejected: bus.rejects(),
                },
            )
            .await;
        let _ = tokio::time::timeout(Duration::from_secs(2), async {
            while let Some(c) = self.peers.next().await {
                if c == PeerChange::Lost(Role::World) {
                    break;
                }
            }
        })
        .await;
        bus.close().await;
        report_rss(&format!("{}-agent", A::ROLE.as_str()));
        end.exit_code
    }
}

/// An agent refuses a mission from another build, or one it disagrees on; the reason names the
/// setting that differs and both values.
fn check_spec<A: Agent>(spec: &SpecMsg, mode: Mode) -> Result<(), Stop> {
    let me = A::ROLE.process_name();
    if spec.version != crate::VERSION {
        return Err((
            exit::USAGE,
            format!(
                "version differs: the world runs tether {}, this {me} {}: start every process from the same build",
                spec.version,
                crate::VERSION
            ),
        ));
    }
    if spec.mode != mode {
        return Err((
            exit::USAGE,
            format!(
                "mode differs: the world runs --mode {}, this {me} --mode {}: give every process the same --mode",
                spec.mode.as_str(),
                mode.as_str()
            ),
        ));
    }
    let here = spec_hash(&spec.spec);
    if spec.spec_hash != here {
        return Err((
            exit::USAGE,
            format!(
                "mission spec differs: the world's hashes to {:x}, the one this {me} decoded to {here:x} (another build's encoding?)",
                spec.spec_hash
            ),
        ));
    }
    Ok(())
}

/// Runs an agent process to the end of the mission; returns the exit code.
pub async fn run_agent<A: Agent>(args: AgentArgs) -> u8
where
    A::Obs: DeserializeOwned + Send + 'static,
    A::PeerIn: DeserializeOwned + Send + 'static,
    A::PeerOut: Serialize,
    A::Cmd: Serialize,
{
    if args.net.parent_pipe {
        // Under `tether run`, Ctrl-C reaches the whole process group: the world ends the
        // mission and tells this agent, which must live to hear it and acknowledge.
        tokio::spawn(async { while tokio::signal::ctrl_c().await.is_ok() {} });
    }
    match fly_agent::<A>(&args).await {
        Ok(code) => code,
        Err((code, msg)) => {
            crate::say!("{}-agent: {msg}", A::ROLE.as_str());
            code
        }
    }
}

async fn fly_agent<A: Agent>(args: &AgentArgs) -> Result<u8, Stop>
where
    A::Obs: DeserializeOwned + Send + 'static,
    A::PeerIn: DeserializeOwned + Send + 'static,
    A::PeerOut: Serialize,
    A::Cmd: Serialize,
{
    let bus = open(&args.net.options(), A::ROLE).await?;
    let mut io = AgentIo::<A>::open(&bus).await.map_err(infra)?;
    let spec = io.join(&bus, args).await?;
    let agent = A::from_spec(&spec).map_err(|e| (exit::USAGE, e))?;
    let mut driver = AgentDriver::new(agent, &spec.faults, spec.dt, spec.mode);
    loop {
        tokio::select! {
            Some((_, obs)) = io.obs.recv() => driver.observation(obs),
            Some((h, m)) = io.peer_in.recv() => driver.peer_message(h.seq, h.tick, m),
            Some((_, end)) = io.end.recv() => return Ok(io.finish(bus, end).await),
            Some(c) = io.peers.next() => io.peer_change(c, spec.mode)?,
        }
        io.send(&mut driver, spec.dt).await?;
    }
}
