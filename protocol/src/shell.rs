//! Pieces every process shell shares: waiting for the other processes, and for publishers to be
//! matched before their first message (Zenoh drops what is published before).

use crate::bus::{Bus, PeerEvent, Pub};
use crate::codec::Role;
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
            ShellError::Duplicate { .. } => crate::exit::USAGE,
            _ => crate::exit::INFRA,
        }
    }
}

/// What the liveliness tokens say, per role: which process this one works with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeerChange {
    /// A process took up a role nobody held (first sight, or after a loss).
    Joined(Role),
    /// The process holding a role is gone.
    Lost(Role),
    /// Another process claims a role already held (this process's own included).
    Duplicate(Role),
}

/// Binds each role to the first process seen holding it; later claimants are duplicates and
/// their comings and goings change nothing.
pub struct Peers {
    rx: UnboundedReceiver<PeerEvent>,
    me: (Role, u64),
    bound: [Option<u64>; 3],
    /// A bound process's token vanished at this moment; it is lost unless it is back within
    /// [`LOSS_GRACE`] (a link between two live processes can flap, e.g. when two connections
    /// between the same pair are folded into one).
    vanished: [Option<Instant>; 3],
    /// Other live instances claiming each role, first come first: one takes over when the
    /// bound one is lost (a restarted process can announce itself before the old one's loss
    /// is confirmed).
    others: [Vec<u64>; 3],
    queued: std::collections::VecDeque<PeerChange>,
}

/// How long a token may be gone before its process counts as lost. Well under the 2 s within
/// which the agents must notice a dead world.
pub const LOSS_GRACE: Duration = Duration::from_millis(400);

fn slot(r: Role) -> usize {
    match r {
        Role::World => 0,
        Role::Uav => 1,
        Role::Ugv => 2,
    }
}

impl Peers {
    pub fn new(rx: UnboundedReceiver<PeerEvent>, me: Role, instance: u64) -> Self {
        Self {
            rx,
            me: (me, instance),
            bound: [None; 3],
            vanished: [None; 3],
            others: Default::default(),
            queued: Default::default(),
        }
    }

    /// The bound process of slot `i` is lost: a waiting claimant takes over.
    fn lose(&mut self, i: usize) -> PeerChange {
        let role = [Role::World, Role::Uav, Role::Ugv][i];
        self.vanished[i] = None;
        self.bound[i] = None;
        if !self.others[i].is_empty() {
            self.bound[i] = Some(self.others[i].remove(0));
            self.queued.push_back(PeerChange::Joined(role));
        }
        PeerChange::Lost(role)
    }

    fn apply(&mut self, ev: PeerEvent) -> Option<PeerChange> {
        match ev {
            PeerEvent::Alive(r, i) if (r, i) == self.me => None,
            PeerEvent::Alive(r, _) if r == self.me.0 => Some(PeerChange::Duplicate(r)),
            PeerEvent::Alive(r, i) => match self.bound[slot(r)] {
                None => {
                    self.bound[slot(r)] = Some(i);
                    Some(PeerChange::Joined(r))
                }
                Some(b) if b == i => {
                    self.vanished[slot(r)] = None;
                    None
                }
                Some(_) => {
                    if !self.others[slot(r)].contains(&i) {
                        self.others[slot(r)].push(i);
                    }
                    Some(PeerChange::Duplicate(r))
                }
            },
            PeerEvent::Lost(r, i) if self.bound[slot(r)] == Some(i) => {
                self.vanished[slot(r)].get_or_insert_with(Instant::now);
                None
            }
            PeerEvent::Lost(r, i) => {
                self.others[slot(r)].retain(|&x| x != i);
                None
            }
        }
    }

    /// The next change that matters (`None`: the bus is gone).
    pub async fn next(&mut self) -> Option<PeerChange> {
        if let Some(c) = self.queued.pop_front() {
            return Some(c);
        }
        loop {
            let due = (0..3)
                .filter_map(|i| self.vanished[i].map(|t| (t + LOSS_GRACE, i)))
                .min();
            let ev = match due {
                Some((at, i)) => {
                    tokio::select! {
                        ev = self.rx.recv() => ev?,
                        _ = tokio::time::sleep_until(at.into()) => return Some(self.lose(i)),
                    }
                }
                None => self.rx.recv().await?,
            };
            if let Some(c) = self.apply(ev) {
                return Some(c);
            }
        }
    }

    fn has(&self, r: Role) -> bool {
        self.bound[slot(r)].is_some()
    }
}

/// The mission's processes as `bus`'s process sees them.
pub async fn peers(bus: &Bus) -> Result<Peers, crate::bus::BusError> {
    Ok(Peers::new(bus.watch_peers().await?, bus.role, bus.instance))
}

/// Waits until every role in `need` is held, then a moment more for tokens still on their way;
/// refuses when another process already holds this one's role.
pub async fn wait_for_peers(
    peers: &mut Peers,
    need: &[Role],
    timeout: Duration,
    mission: &str,
) -> Result<(), ShellError> {
    let deadline = Instant::now() + timeout;
    let duplicate = |r: Role| ShellError::Duplicate {
        role: r,
        mission: mission.to_string(),
    };
    let me = peers.me.0;
    while !need.iter().all(|&r| peers.has(r)) {
        let left = deadline.saturating_duration_since(Instant::now());
        match tokio::time::timeout(left, peers.next()).await {
            Ok(Some(PeerChange::Duplicate(r))) if r == me => return Err(duplicate(r)),
            Ok(Some(_)) => {}
            Ok(None) | Err(_) => {
                let missing: Vec<&str> = need
                    .iter()
                    .filter(|&&r| !peers.has(r))
                    .map(|r| r.as_str())
                    .collect();
                return Err(ShellError::Join(format!(
                    "timed out after {:.0} s waiting for: {}",
                    timeout.as_secs_f64(),
                    missing.join(", ")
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

use crate::cli::AgentArgs;
use crate::codec::Header;
use crate::exit;
use crate::faults::Link;
use crate::keys::Keys;
use crate::links::AgentLinks;
use crate::wire::{Ack, End, Mode, SpecMsg, spec_hash};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// What an agent process needs from its state machine: the rest of the loop is shared.
pub trait AgentCore: Sized {
    /// The world's per-tick message to this agent.
    type Obs: DeserializeOwned + Clone + Send + 'static;
    /// What the other agent sends this one.
    type PeerIn: DeserializeOwned + Clone + Send + 'static;
    /// What this agent sends the other one.
    type PeerOut: Serialize;
    /// The command sent back to the world.
    type Cmd: Serialize;
    const ROLE: Role;
    const PEER: Role;
    /// The fault model's links into this agent: the world's, and the other agent's.
    const OBS_LINK: Link;
    const PEER_LINK: Link;
    fn obs_key(keys: &Keys) -> String;
    fn cmd_key(keys: &Keys) -> String;
    fn peer_in_key(keys: &Keys) -> String;
    fn peer_out_key(keys: &Keys) -> String;
    /// Builds the state machine from the world's spec (an error refuses to fly: exit 2).
    fn from_spec(spec: &SpecMsg) -> Result<Self, String>;
    fn tick(obs: &Self::Obs) -> u64;
    fn peer_expected(obs: &Self::Obs) -> u64;
    fn handle_peer(&mut self, m: Self::PeerIn);
    /// One tick: returns the message for the other agent, if any.
    fn step(&mut self, obs: &Self::Obs) -> Option<Self::PeerOut>;
    /// The command of the last step, reporting `sent` peer messages so far.
    fn command(&self, sent: u64) -> Self::Cmd;
}

fn agent_fail(role: Role, code: u8, msg: impl std::fmt::Display) -> u8 {
    crate::say!("{}-agent: {msg}", role.as_str());
    code
}

/// Runs an agent process to the end of the mission; returns the exit code.
pub async fn run_agent<A: AgentCore>(args: AgentArgs) -> u8 {
    let role = A::ROLE;
    let bus = match open(&args.net.options(), role).await {
        Ok(b) => b,
        Err((code, e)) => return agent_fail(role, code, e),
    };
    let k = bus.keys.clone();
    let setup = async {
        let spec = bus.subscribe::<SpecMsg>(k.spec(), Role::World).await?;
        let obs = bus.subscribe::<A::Obs>(A::obs_key(&k), Role::World).await?;
        let peer_in = bus
            .subscribe::<A::PeerIn>(A::peer_in_key(&k), A::PEER)
            .await?;
        let end = bus.subscribe::<End>(k.end(), Role::World).await?;
        let peers = peers(&bus).await?;
        let cmd = bus.publisher(A::cmd_key(&k)).await?;
        let peer_out = bus.publisher(A::peer_out_key(&k)).await?;
        let ack = bus.publisher(k.ack(role)).await?;
        bus.announce().await?;
        Ok::<_, crate::bus::BusError>((spec, obs, peer_in, end, peers, cmd, peer_out, ack))
    };
    let (
        mut spec_rx,
        mut obs_rx,
        peer_in,
        mut end_rx,
        peers,
        mut cmd_pub,
        mut peer_pub,
        mut ack_pub,
    ) = match setup.await {
        Ok(x) => x,
        Err(e) => return agent_fail(role, exit::INFRA, e),
    };
    let mut peers = peers;
    let join = Duration::from_secs_f64(args.join_timeout);
    if let Err(e) = wait_for_peers(&mut peers, &[Role::World, A::PEER], join, &bus.mission).await {
        return agent_fail(role, e.exit_code(), e);
    }
    if let Err(e) = wait_matched(&[&cmd_pub, &peer_pub, &ack_pub], join).await {
        return agent_fail(role, exit::INFRA, e);
    }
    let spec = tokio::select! {
        Some((_, s)) = spec_rx.recv() => s,
        Some(PeerChange::Lost(r)) = peers.next() => return agent_fail(role, exit::INFRA, ShellError::Lost(r)),
        _ = tokio::time::sleep(join) => return agent_fail(role, exit::INFRA, "no mission spec from the world"),
    };
    if spec.version != crate::VERSION {
        return agent_fail(
            role,
            exit::USAGE,
            format!(
                "the world runs tether {}, this is {}: start every process from the same build",
                spec.version,
                crate::VERSION
            ),
        );
    }
    if spec.spec_hash != spec_hash(&spec.spec) || spec.mode != args.net.mode {
        return agent_fail(
            role,
            exit::USAGE,
            format!(
                "mission spec mismatch (hash {:x} vs {:x}, mode {} vs {}): the processes disagree on the mission",
                spec.spec_hash,
                spec_hash(&spec.spec),
                spec.mode.as_str(),
                args.net.mode.as_str()
            ),
        );
    }
    let mut core = match A::from_spec(&spec) {
        Ok(c) => c,
        Err(e) => return agent_fail(role, exit::USAGE, e),
    };
    let links = AgentLinks::new(&spec.faults, spec.dt, A::OBS_LINK, A::PEER_LINK);
    let mut inbox = Inbox::new(peer_in, links);
    loop {
        tokio::select! {
            Some((_, obs)) = obs_rx.recv() => {
                let n = A::tick(&obs);
                let expected = A::peer_expected(&obs);
                // The fault model may lose or delay this observation: then there is nothing
                // new to act on, and the agent sends nothing this tick (the world knows).
                let Some(obs) = inbox.links.observe(n, obs) else {
                    continue;
                };
                match spec.mode {
                    Mode::Lockstep => {
                        if let Err(e) = inbox.fill_to(expected, &mut peers).await {
                            return agent_fail(role, exit::INFRA, e);
                        }
                    }
                    Mode::Realtime => inbox.drain(),
                }
                while let Some(m) = inbox.links.heard(n) {
                    core.handle_peer(m);
                }
                let out = core.step(&obs);
                let t = n as f64 * spec.dt;
                if let Some(m) = out
                    && let Err(e) = peer_pub.send(n, t, &m).await
                {
                    return agent_fail(role, exit::INFRA, e);
                }
                if let Err(e) = cmd_pub.send(n, t, &core.command(peer_pub.sent())).await {
                    return agent_fail(role, exit::INFRA, e);
                }
            }
            Some((_, end)) = end_rx.recv() => {
                let _ = ack_pub.send(0, 0.0, &Ack { rejected: bus.rejects() }).await;
                // Stay until the world has gone (it waits for our ack), at most 2 s.
                let _ = tokio::time::timeout(Duration::from_secs(2), async {
                    while let Some(c) = peers.next().await {
                        if c == PeerChange::Lost(Role::World) {
                            break;
                        }
                    }
                })
                .await;
                bus.close().await;
                report_rss(&format!("{}-agent", role.as_str()));
                return end.exit_code;
            }
            Some(c) = peers.next() => match c {
                PeerChange::Lost(r) => {
                    // In real time the other agent may die and be restarted; the mission goes
                    // on (the planner's bounds cover its silence). Without the world nothing can.
                    if r == Role::World || spec.mode == Mode::Lockstep {
                        return agent_fail(role, exit::INFRA, ShellError::Lost(r));
                    }
                    crate::say!("{}-agent: lost the {} process; going on", role.as_str(), r.as_str());
                }
                PeerChange::Duplicate(r) => crate::say!(
                    "{}-agent: a second {} process appeared in this mission (a restart, or a duplicate that will refuse to start); this one carries on",
                    role.as_str(),
                    r.as_str()
                ),
                PeerChange::Joined(_) => {}
            },
        }
    }
}

/// Messages from the other agent, handed to the fault model as they arrive, which holds them
/// until the tick they are delivered at.
struct Inbox<O, T> {
    rx: UnboundedReceiver<(Header, T)>,
    links: AgentLinks<O, T>,
    received: u64,
}

impl<O: Clone, T: Clone> Inbox<O, T> {
    fn new(rx: UnboundedReceiver<(Header, T)>, links: AgentLinks<O, T>) -> Self {
        Self {
            rx,
            links,
            received: 0,
        }
    }

    fn arrived(&mut self, (h, m): (Header, T)) {
        self.received += 1;
        self.links.hear(h.seq, h.tick, m);
    }

    /// Waits until `expected` messages have arrived (the lockstep barrier).
    async fn fill_to(&mut self, expected: u64, peers: &mut Peers) -> Result<(), ShellError> {
        while self.received < expected {
            tokio::select! {
                Some(m) = self.rx.recv() => self.arrived(m),
                Some(c) = peers.next() => if let PeerChange::Lost(r) = c {
                    return Err(ShellError::Lost(r));
                },
            }
        }
        Ok(())
    }

    /// Takes whatever has arrived (real time: no barrier).
    fn drain(&mut self) {
        while let Ok(m) = self.rx.try_recv() {
            self.arrived(m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peers() -> (tokio::sync::mpsc::UnboundedSender<PeerEvent>, Peers) {
        let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
        (tx, Peers::new(rx, Role::Uav, 1))
    }

    #[test]
    fn first_claimant_is_bound_and_later_ones_are_duplicates() {
        let (_tx, mut p) = peers();
        assert_eq!(p.apply(PeerEvent::Alive(Role::Uav, 1)), None, "itself");
        assert_eq!(
            p.apply(PeerEvent::Alive(Role::Ugv, 7)),
            Some(PeerChange::Joined(Role::Ugv))
        );
        assert_eq!(p.apply(PeerEvent::Alive(Role::Ugv, 7)), None);
        assert_eq!(
            p.apply(PeerEvent::Alive(Role::Ugv, 8)),
            Some(PeerChange::Duplicate(Role::Ugv))
        );
        assert_eq!(
            p.apply(PeerEvent::Alive(Role::Uav, 2)),
            Some(PeerChange::Duplicate(Role::Uav)),
            "another claimant of its own role"
        );
        // The duplicate leaving changes nothing.
        assert_eq!(p.apply(PeerEvent::Lost(Role::Ugv, 8)), None);
        assert_eq!(p.bound[slot(Role::Ugv)], Some(7));
    }

    #[tokio::test(flavor = "current_thread")]
    async fn a_flap_is_not_a_loss_and_a_waiting_claimant_takes_over() {
        let (tx, mut p) = peers();
        tx.send(PeerEvent::Alive(Role::Ugv, 7)).unwrap();
        assert_eq!(p.next().await, Some(PeerChange::Joined(Role::Ugv)));
        // Gone and back within the grace: nothing happened.
        tx.send(PeerEvent::Lost(Role::Ugv, 7)).unwrap();
        tx.send(PeerEvent::Alive(Role::Ugv, 7)).unwrap();
        tx.send(PeerEvent::Alive(Role::World, 3)).unwrap();
        assert_eq!(p.next().await, Some(PeerChange::Joined(Role::World)));
        // A restarted UGV announces itself before the old one's loss is confirmed.
        tx.send(PeerEvent::Alive(Role::Ugv, 9)).unwrap();
        assert_eq!(p.next().await, Some(PeerChange::Duplicate(Role::Ugv)));
        tx.send(PeerEvent::Lost(Role::Ugv, 7)).unwrap();
        assert_eq!(
            p.next().await,
            Some(PeerChange::Lost(Role::Ugv)),
            "after the grace"
        );
        assert_eq!(p.next().await, Some(PeerChange::Joined(Role::Ugv)));
        assert_eq!(p.bound[slot(Role::Ugv)], Some(9));
    }
}
