//! What every process shell shares: joining the mission (the other roles' processes, matched
//! publishers), and the agent processes' loop, which only moves frames between the bus and an
//! [`AgentDriver`]. Nothing here decides anything about a tick.

use crate::Role;
use crate::bus::{Bus, Inlet, Pub};
use crate::cli::AgentArgs;
use crate::driver::{Agent, AgentDriver};
use crate::exit;
use crate::peers::{Claim, PeerChange, PeerEvent, Peers};
use crate::wire::{Ack, End, Join, Mode, Refusal, SpecMsg, Taken, spec_hash};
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

    /// The instance holding `r`: the only one whose frames count.
    pub fn bound(&self, r: Role) -> Option<u64> {
        self.peers.bound(r)
    }

    /// Whether any other process's token for `r` is live.
    pub fn seen(&self, r: Role) -> bool {
        self.peers.seen(r)
    }

    /// See [`Peers::claim`].
    pub fn claim(&mut self, r: Role, instance: u64) -> Claim {
        self.peers.claim(r, instance)
    }

    /// See [`Peers::bind`].
    pub fn bind(&mut self, r: Role, instance: u64) -> Option<PeerChange> {
        self.peers.bind(r, instance)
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

/// The error of a join that timed out waiting for `missing` (what, in words).
pub fn join_timeout(bus: &Bus, timeout: Duration, missing: &str, them: bool) -> ShellError {
    ShellError::Join(format!(
        "timed out after {} s waiting for the {missing} of mission {:?} ({}): start {} with the same --mission, reachable at these endpoints, or give a longer --join-timeout",
        timeout.as_secs_f64(),
        bus.mission,
        bus.reach,
        if them { "them" } else { "it" }
    ))
}

/// The processes of `roles` as a join timeout names them ("the uav-agent and the ugv-agent").
pub fn process_names(roles: &[Role]) -> String {
    let names: Vec<&str> = roles.iter().map(|r| r.process_name()).collect();
    names.join(" and the ")
}

/// Waits until a token of every role in `need` is live (no protocol spoken: for tools such as
/// `bench transport` that pair with a process of their own).
pub async fn wait_for_tokens(
    peers: &mut PeerWatch,
    need: &[Role],
    timeout: Duration,
    bus: &Bus,
) -> Result<(), ShellError> {
    let deadline = Instant::now() + timeout;
    // A token of a role nobody has claimed is only remembered: `next` returns no change for it,
    // so the tokens seen are looked at again every few milliseconds, not only on a change.
    while !need.iter().all(|&r| peers.seen(r)) {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            let missing: Vec<Role> = need.iter().copied().filter(|&r| !peers.seen(r)).collect();
            return Err(join_timeout(
                bus,
                timeout,
                &process_names(&missing),
                missing.len() > 1,
            ));
        }
        let look = left.min(Duration::from_millis(20));
        if let Ok(None) = tokio::time::timeout(look, peers.next()).await {
            return Err(ShellError::Join(
                "the bus closed while waiting for peers".into(),
            ));
        }
    }
    Ok(())
}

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
    spec: Inlet<SpecMsg>,
    taken: Inlet<Taken>,
    obs: Inlet<A::Obs>,
    peer_in: Inlet<A::PeerIn>,
    end: Inlet<End>,
    peers: PeerWatch,
    join: Pub,
    cmd: Pub,
    radio: Pub,
    ack: Pub,
    refusal: Pub,
}

/// How often an agent asks for its role until the spec comes.
const JOIN_EVERY: Duration = Duration::from_millis(100);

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
            taken: bus.subscribe(k.taken(), Role::World).await?,
            obs: bus.subscribe(k.observation(A::ROLE), Role::World).await?,
            peer_in: bus.subscribe(k.radio(A::PEER), A::PEER).await?,
            end: bus.subscribe(k.end(), Role::World).await?,
            peers: peers(bus).await?,
            join: bus.publisher(k.join(A::ROLE)).await?,
            cmd: bus.publisher(k.command(A::ROLE)).await?,
            radio: bus.publisher(k.radio(A::ROLE)).await?,
            ack: bus.publisher(k.ack(A::ROLE)).await?,
            refusal: bus.publisher(k.refusal(A::ROLE)).await?,
        };
        bus.announce().await?;
        Ok(io)
    }

    /// Asks the world for this process's role until a spec naming it arrives (binding the world
    /// that sent it and the peer it names), then checks the spec.
    async fn join(&mut self, bus: &Bus, args: &AgentArgs) -> Result<SpecMsg, Stop> {
        let join = Duration::from_secs_f64(args.join_timeout);
        let spec = self.ask(bus, join).await?;
        if let Err((code, reason)) = check_spec::<A>(&spec, args.net.mode) {
            // Only the world need hear a refusal: the other agent may be gone already.
            wait_matched(&[&self.refusal, &self.ack], join)
                .await
                .map_err(infra)?;
            // The world ends the mission with the reason at once instead of waiting for us.
            let refusal = Refusal {
                reason: reason.clone(),
            };
            let _ = self.refusal.send(0, 0.0, &refusal).await;
            // It arrived once the world ends the mission; acknowledge the end as usual.
            let world = self.peers.bound(Role::World);
            if let Ok(Some(_)) = tokio::time::timeout(join, self.end.recv(world)).await {
                let ack = Ack {
                    rejected: bus.rejects(),
                };
                let _ = self.ack.send(0, 0.0, &ack).await;
            }
            return Err((code, reason));
        }
        wait_matched(&[&self.cmd, &self.radio, &self.ack, &self.refusal], join)
            .await
            .map_err(infra)?;
        Ok(spec)
    }

    /// The join itself: `Join` every [`JOIN_EVERY`] until the spec names this process, or the
    /// world says another holds the role (exit 2), or `timeout` passes.
    async fn ask(&mut self, bus: &Bus, timeout: Duration) -> Result<SpecMsg, Stop> {
        let deadline = tokio::time::Instant::now() + timeout;
        let mut every = tokio::time::interval(JOIN_EVERY);
        loop {
            tokio::select! {
                _ = every.tick() => self.join.send(0, 0.0, &Join).await.map_err(infra)?,
                Some((h, spec)) = self.spec.recv_any() => {
                    // A spec naming another process is the world's word to someone else.
                    if spec.agents.get(A::ROLE) == Some(bus.instance) {
                        self.peers.bind(Role::World, h.instance);
                        if let Some(peer) = spec.agents.get(A::PEER) {
                            self.peers.bind(A::PEER, peer);
                        }
                        return Ok(spec);
                    }
                }
                Some((_, t)) = self.taken.recv_any() => {
                    if (t.role, t.instance) == (A::ROLE, bus.instance) {
                        let e = ShellError::Duplicate { role: A::ROLE, mission: bus.mission.clone() };
                        return Err((e.exit_code(), e.to_string()));
                    }
                }
                Some(_) = self.peers.next() => {}
                _ = tokio::time::sleep_until(deadline) => {
                    let missing = if self.peers.seen(Role::World) {
                        format!("mission spec from the world-sim (it starts once the {} have joined)", process_names(&[Role::Uav, Role::Ugv]))
                    } else {
                        Role::World.process_name().to_string()
                    };
                    return Err(infra(join_timeout(bus, timeout, &missing, false)));
                }
            }
        }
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

    /// The world re-sent the spec (a ugv-agent joined again, real time): the peer it names is
    /// the one whose radio counts.
    fn respec(&mut self, spec: &SpecMsg, me: u64) {
        if spec.agents.get(A::ROLE) == Some(me)
            && let Some(peer) = spec.agents.get(A::PEER)
        {
            self.peers.bind(A::PEER, peer);
        }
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
        // Unbiased: an agent behind the world must still hear its peer between observations.
        tokio::select! {
            Some((_, s)) = io.spec.recv(io.peers.bound(Role::World)) => io.respec(&s, bus.instance),
            Some((_, obs)) = io.obs.recv(io.peers.bound(Role::World)) => driver.observation(obs),
            Some((h, m)) = io.peer_in.recv(io.peers.bound(A::PEER)) => driver.peer_message(h.seq, h.tick, m),
            Some((_, end)) = io.end.recv(io.peers.bound(Role::World)) => return Ok(io.finish(bus, end).await),
            Some(c) = io.peers.next() => io.peer_change(c, spec.mode)?,
        }
        io.send(&mut driver, spec.dt).await?;
    }
}
