//! The world's process: a thin tokio shell around [`WorldDriver`] (the Zenoh side of
//! docs/protocol.md). It moves frames between the bus and the driver, paces the ticks by the
//! wall clock in real time (scaled by `--rtf`), writes the log and prints the summary; the
//! driver decides what each tick waits for and what a missing command means.

use crate::driver::{WorldDriver, WorldOut};
use crate::fault_args::FaultArgs;
use crate::mission_clock::MissionClock;
use crate::policy_args::PolicyArgs;
use crate::scenario::Scenario;
use crate::sink::{EventSink, JsonlSink, NullSink};
use crate::stats::{RejectedBy, Summary, SummaryLine};
use clap::Args;
use protocol::MissionStatus;
use protocol::bus::{Bus, BusError, Inlet, JSON, ObserverPub, Pub};
use protocol::cli::NetArgs;
use protocol::codec::RejectCounts;
use protocol::exit;
use protocol::peers::{Claim, PeerChange};
use protocol::shell::{PeerWatch, wait_matched};
use protocol::wire::{Ack, Agents, End, FromUav, FromUgv, Join, Mode, Refusal, Taken};
use protocol::{Event, LogLine, Role};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// What the world prints on stderr when a real-time mission's clock starts.
pub const MISSION_STARTED: &str = "world-sim: mission clock started";

/// The world process's flags.
#[derive(Debug, Clone, Args)]
pub struct WorldArgs {
    /// Scenario file (TOML, docs/scenario.md).
    pub scenario: PathBuf,
    #[command(flatten)]
    pub net: NetArgs,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write the event log (JSON Lines) to this file.
    #[arg(long)]
    pub events: Option<PathBuf>,
    /// Real-time factor in realtime mode (1 = real time).
    #[arg(long, default_value_t = 1.0, value_parser = protocol::cli::rtf)]
    pub rtf: f64,
    #[command(flatten)]
    pub faults: FaultArgs,
    #[command(flatten)]
    pub policy: PolicyArgs,
    #[command(flatten)]
    pub limits: crate::LimitArgs,
    #[command(flatten)]
    pub ros2: protocol::ros2_bus::Ros2Args,
    /// Seconds to wait for the agents to appear; in real time also how long a lost ugv-agent
    /// has to be replaced before the mission ends, in lockstep how long a tick waits for a
    /// command before the mission ends for want of progress.
    #[arg(long, default_value_t = 30.0, value_parser = protocol::cli::timeout_seconds)]
    pub join_timeout: f64,
}

/// Runs the world process to the end of the mission; returns the exit code.
pub async fn run_role(args: WorldArgs) -> u8 {
    let text = match std::fs::read_to_string(&args.scenario) {
        Ok(t) => t,
        Err(e) => {
            return usage(format!(
                "cannot read scenario {}: {e}",
                args.scenario.display()
            ));
        }
    };
    let mut scenario = match Scenario::from_toml_str_seeded(
        &text,
        &args.scenario.display().to_string(),
        args.seed,
    ) {
        Ok(s) => s,
        Err(e) => return usage(e.to_string()),
    };
    if let Err(e) = args.faults.apply(&mut scenario) {
        return usage(e);
    }
    if let Err(e) = args.limits.check(&scenario) {
        return usage(format!("{}: {e}", args.scenario.display()));
    }
    if let Err(e) = args
        .policy
        .apply(&mut scenario)
        .and_then(|()| crate::policy_args::refuse_oracle(&scenario))
    {
        return usage(e);
    }
    if args.ros2.enabled()
        && let Err(e) = args.ros2.domain()
    {
        return usage(e);
    }
    if args.ros2.external_ugv() && args.net.mode != Mode::Realtime {
        return usage(
            "--ugv external needs --mode realtime: a robot outside tether moves on the wall clock"
                .into(),
        );
    }
    if let Err(e) = args.ros2.check(args.net.mode == Mode::Realtime, args.rtf) {
        return usage(e);
    }
    for w in scenario.bound_warnings() {
        protocol::say!("world-sim: {w}");
    }
    match &args.events {
        Some(path) => match std::fs::File::create(path) {
            Ok(f) => {
                let mut sink = JsonlSink::new(f);
                let code = fly(&args, &scenario, &mut sink).await;
                if let Err(e) = sink.finish() {
                    protocol::say!("world-sim: cannot write event log {}: {e}", path.display());
                    return exit::INFRA;
                }
                code
            }
            Err(e) => usage(format!("cannot create event log {}: {e}", path.display())),
        },
        None => fly(&args, &scenario, &mut NullSink).await,
    }
}

fn usage(msg: String) -> u8 {
    protocol::say!("world-sim: {msg}");
    exit::USAGE
}

fn infra(msg: impl std::fmt::Display) -> u8 {
    protocol::say!("world-sim: {msg}");
    exit::INFRA
}

/// The world process's subscriptions and publishers.
struct WorldIo {
    uav_joins: Inlet<Join>,
    ugv_joins: Inlet<Join>,
    uav_cmds: Inlet<FromUav>,
    ugv_cmds: Inlet<FromUgv>,
    uav_acks: Inlet<Ack>,
    ugv_acks: Inlet<Ack>,
    uav_refusals: Inlet<Refusal>,
    ugv_refusals: Inlet<Refusal>,
    peers: PeerWatch,
    spec: Pub,
    taken: Pub,
    to_uav: Pub,
    to_ugv: Pub,
    end: Pub,
}

impl WorldIo {
    async fn open(bus: &Bus) -> Result<(Self, ObserverPub), BusError> {
        let k = &bus.keys;
        let io = Self {
            uav_joins: bus.subscribe(k.join(Role::Uav), Role::Uav).await?,
            ugv_joins: bus.subscribe(k.join(Role::Ugv), Role::Ugv).await?,
            uav_cmds: bus.subscribe(k.uav_command(), Role::Uav).await?,
            ugv_cmds: bus.subscribe(k.ugv_command(), Role::Ugv).await?,
            uav_acks: bus.subscribe(k.ack(Role::Uav), Role::Uav).await?,
            ugv_acks: bus.subscribe(k.ack(Role::Ugv), Role::Ugv).await?,
            uav_refusals: bus.subscribe(k.refusal(Role::Uav), Role::Uav).await?,
            ugv_refusals: bus.subscribe(k.refusal(Role::Ugv), Role::Ugv).await?,
            peers: protocol::shell::peers(bus).await?,
            spec: bus.publisher(k.spec()).await?,
            taken: bus.publisher(k.taken()).await?,
            to_uav: bus.publisher(k.uav_observation()).await?,
            to_ugv: bus.publisher(k.ugv_observation()).await?,
            end: bus.publisher(k.end()).await?,
        };
        let telemetry = bus.observer_publisher(k.telemetry(), JSON).await?;
        bus.announce().await?;
        Ok((io, telemetry))
    }

    /// Binds both agent roles to the processes that ask for them (a token alone holds none),
    /// then waits for every publisher to be matched.
    async fn join(&mut self, bus: &Bus, timeout: Duration) -> Result<(), u8> {
        let deadline = tokio::time::Instant::now() + timeout;
        while !(self.peers.has(Role::Uav) && self.peers.has(Role::Ugv)) {
            tokio::select! {
                Some((h, _)) = self.uav_joins.recv_any() => { self.claim(Role::Uav, h.instance).await?; }
                Some((h, _)) = self.ugv_joins.recv_any() => { self.claim(Role::Ugv, h.instance).await?; }
                Some(_) = self.peers.next() => {}
                _ = tokio::time::sleep_until(deadline) => {
                    let missing: Vec<Role> = [Role::Uav, Role::Ugv]
                        .into_iter()
                        .filter(|&r| !self.peers.has(r))
                        .collect();
                    let names = protocol::shell::process_names(&missing);
                    let e = protocol::shell::join_timeout(bus, timeout, &names, missing.len() > 1);
                    protocol::say!("world-sim: {e}");
                    return Err(e.exit_code());
                }
            }
        }
        let pubs = [&self.spec, &self.to_uav, &self.to_ugv, &self.end];
        wait_matched(&pubs, timeout).await.map_err(infra)
    }

    /// A process asked for `role`: whether it now holds it. One that asks for a role another
    /// live process holds is told so, and refuses to start.
    async fn claim(&mut self, role: Role, instance: u64) -> Result<bool, u8> {
        match self.peers.claim(role, instance) {
            Claim::Joined => Ok(true),
            Claim::Taken => {
                let taken = Taken { role, instance };
                self.taken.send(0, 0.0, &taken).await.map_err(infra)?;
                Ok(false)
            }
            Claim::Again | Claim::Pending => Ok(false),
        }
    }

    /// The processes holding the agent roles, as the spec names them.
    fn agents(&self) -> Agents {
        Agents {
            uav: self.peers.bound(Role::Uav).unwrap_or(0),
            ugv: self.peers.bound(Role::Ugv).unwrap_or(0),
        }
    }

    /// Sends or says what the driver handed out, stamped with its clock.
    async fn flush(&mut self, driver: &mut WorldDriver) -> Result<(), u8> {
        let (n, t) = (driver.clock().tick, driver.clock().now());
        while let Some(out) = driver.poll_out() {
            let sent = match out {
                WorldOut::Spec(mut m) => {
                    m.agents = self.agents();
                    self.spec.send(n, t, &*m).await
                }
                WorldOut::ToUav(m) => self.to_uav.send(n, t, &m).await,
                WorldOut::ToUgv(m) => self.to_ugv.send(n, t, &m).await,
                WorldOut::Say(line) => {
                    protocol::say!("{line}");
                    Ok(())
                }
            };
            sent.map_err(infra)?;
        }
        Ok(())
    }

    /// Gathers the tick's commands until the driver has what it waits for or, in real time,
    /// until `deadline`; past it, a tick the driver holds (the late ticks the reserve pays for
    /// are spent, or the tick would empty the tank on a missing UAV command) waits on, up to
    /// [`SILENCE_FLOOR`].
    async fn gather(
        &mut self,
        driver: &mut WorldDriver,
        deadline: Option<Instant>,
        stall: Duration,
        sink: &mut dyn EventSink,
    ) -> Result<(), u8> {
        // Without a deadline the sleep branch is disabled; `until` is only its placeholder.
        let mut until = deadline.unwrap_or_else(Instant::now);
        let mut held = false;
        // Lockstep waits for every command, but not for ever.
        let give_up = Instant::now() + stall;
        // A held tick waits until the driver stops holding it, not for every command.
        while !driver.ready() && (!held || driver.holds()) {
            let (uav, ugv) = (self.peers.bound(Role::Uav), self.peers.bound(Role::Ugv));
            tokio::select! {
                Some((h, m)) = self.uav_cmds.recv(uav) => driver.command_from_uav(h.tick, m),
                Some((h, m)) = self.ugv_cmds.recv(ugv) => driver.command_from_ugv(h.tick, m),
                Some((_, m)) = self.uav_refusals.recv(uav) => driver.refused(Role::Uav, &m.reason, sink),
                Some((_, m)) = self.ugv_refusals.recv(ugv) => driver.refused(Role::Ugv, &m.reason, sink),
                Some((h, _)) = self.uav_joins.recv_any() => {
                    if self.claim(Role::Uav, h.instance).await? {
                        driver.process_joined(Role::Uav);
                    }
                }
                Some((h, _)) = self.ugv_joins.recv_any() => {
                    if self.claim(Role::Ugv, h.instance).await? {
                        driver.process_joined(Role::Ugv);
                    }
                }
                Some(c) = self.peers.next() => {
                    if let PeerChange::Lost(r) = c {
                        driver.process_lost(r, sink);
                    }
                }
                _ = tokio::time::sleep_until(until.into()), if deadline.is_some() => {
                    if held || !driver.holds() {
                        break;
                    }
                    held = true;
                    until = Instant::now() + SILENCE_FLOOR;
                }
                _ = tokio::time::sleep_until(give_up.into()), if deadline.is_none() => {
                    driver.stalled(stall.as_secs_f64(), sink);
                }
                else => return Err(infra("the bus closed before the tick's commands arrived")),
            }
            self.flush(driver).await?;
        }
        Ok(())
    }

    /// Ends the mission for the agents: the end, then their acknowledgements (at most 2 s),
    /// with the frames each rejected.
    async fn finish(&mut self, driver: &WorldDriver, code: u8) -> [Option<RejectCounts>; 2] {
        let summary = driver.summary();
        let end = End {
            status: summary.status.as_str().to_string(),
            exit_code: code,
        };
        let (n, t) = (driver.clock().tick, driver.clock().now());
        let _ = self.end.send(n, t, &end).await;
        let deadline = tokio::time::Instant::now() + Duration::from_secs(2);
        let (uav, ugv) = (self.peers.bound(Role::Uav), self.peers.bound(Role::Ugv));
        let (mut a, mut b) = (None, None);
        while a.is_none() || b.is_none() {
            tokio::select! {
                Some((_, m)) = self.uav_acks.recv(uav), if a.is_none() => a = Some(m.rejected),
                Some((_, m)) = self.ugv_acks.recv(ugv), if b.is_none() => b = Some(m.rejected),
                _ = tokio::time::sleep_until(deadline) => break,
            }
        }
        [a, b]
    }
}

/// Real time: an agent owing commands this long on the wall clock (and for the radio's bound
/// plus two ticks) is silent, not late: well over a loaded machine's hiccups, and over the
/// 400 ms after which a dead process's vanished token is a loss. An external UGV's odometry is
/// awaited at least this long too.
pub const SILENCE_FLOOR: Duration = Duration::from_secs(1);

/// Waits for both agents, unless told to stop first (then there is no mission to end).
async fn join_or_stop(
    io: &mut WorldIo,
    bus: &Bus,
    args: &WorldArgs,
    stop: &mut protocol::stop::StopWatch,
) -> Result<(), u8> {
    tokio::select! {
        joined = io.join(bus, Duration::from_secs_f64(args.join_timeout)) => joined,
        cause = stop.next() => {
            protocol::say!("world-sim: interrupted ({}) before the mission started", cause.describe());
            Err(cause.exit_code())
        }
    }
}

/// The world's driver for `scenario`, with the real-time limits the flags set.
fn new_driver(args: &WorldArgs, scenario: &Scenario) -> WorldDriver {
    let mut driver = WorldDriver::new(scenario, args.net.mode);
    // Real time: a lost UGV agent has the join timeout, in sim seconds at this rtf, to return.
    driver.set_rejoin_timeout(args.join_timeout * args.rtf);
    if args.net.mode == Mode::Realtime {
        driver.set_silence_floor(SILENCE_FLOOR.as_secs_f64() * args.rtf);
    }
    if args.ros2.external_ugv() {
        let floor = SILENCE_FLOOR.as_secs_f64() * args.rtf;
        driver.set_external_ugv(floor, args.ros2.odom_max_age);
    }
    driver
}

/// The ROS 2 side, with `--ros2`.
async fn open_ros2(
    args: &protocol::ros2_bus::Ros2Args,
) -> Result<Option<protocol::ros2_bus::Ros2Bus>, u8> {
    if !args.enabled() {
        return Ok(None);
    }
    protocol::ros2_bus::Ros2Bus::open(args)
        .await
        .map(Some)
        .map_err(usage)
}

/// The mission is over: the agents are told and acknowledge, the summary is printed, the ROS 2
/// side closed. Returns the world's exit code.
async fn conclude(
    io: &mut WorldIo,
    bus: &Bus,
    driver: &WorldDriver,
    tee: &mut TelemetrySink<'_>,
    stopped: Option<protocol::stop::StopCause>,
    (mode, wall, clock): (Mode, f64, Option<&'static str>),
) -> u8 {
    let summary = driver.summary();
    let code = match stopped {
        Some(cause) => cause.exit_code(),
        None if summary.status == MissionStatus::Completed => exit::OK,
        None => exit::MISSION,
    };
    // The agents end as for any failed mission; the world's own code says it was stopped.
    let agents_code = if stopped.is_some() {
        exit::MISSION
    } else {
        code
    };
    let acks = io.finish(driver, agents_code).await;
    let mut line = summary_line(summary, mode, bus.rejects(), acks, wall);
    line.odometry = driver.odometry_counts();
    line.clock = clock;
    println!("{line}");
    if let Some(r) = tee.ros2.take() {
        r.close().await;
    }
    code
}

/// One tick of the world process: paced, handed out, its commands gathered, the external UGV
/// driven, stepped and published.
struct Tick<'a> {
    /// Lockstep: how long a tick waits for a command the world still expects.
    stall: Duration,
    robot: &'a mut crate::robot_io::RobotIo,
}

impl Tick<'_> {
    async fn fly(
        self,
        io: &mut WorldIo,
        driver: &mut WorldDriver,
        tee: &mut TelemetrySink<'_>,
        pace: &mut MissionClock,
    ) -> Result<(), u8> {
        let clock = driver.clock();
        if let Some(stalled) = pace.wait(clock.now()).await {
            protocol::say!(
                "world-sim: stalled for {:.2} s wall before t = {:.2} s sim (tick {}); the clock goes on from here",
                stalled.as_secs_f64(),
                clock.now(),
                clock.tick
            );
        }
        driver.tick_due(tee);
        let next = pace.due(clock.at(clock.tick + 1));
        io.flush(driver).await?;
        io.gather(driver, next, self.stall, tee).await?;
        self.robot.drive(&mut tee.ros2, driver, pace, next).await;
        driver.step(tee);
        tee.publish().await;
        Ok(())
    }
}

async fn fly(args: &WorldArgs, scenario: &Scenario, sink: &mut dyn EventSink) -> u8 {
    let bus = match protocol::shell::open(&args.net.options(), Role::World).await {
        Ok(b) => b,
        Err((code, e)) => {
            protocol::say!("world-sim: {e}");
            return code;
        }
    };
    let (mut io, telemetry) = match WorldIo::open(&bus).await {
        Ok(x) => x,
        Err(e) => return infra(e),
    };
    let mut stop = protocol::stop::StopWatch::start(args.net.parent_pipe);
    if let Err(code) = join_or_stop(&mut io, &bus, args, &mut stop).await {
        return code;
    }
    let ros2 = match open_ros2(&args.ros2).await {
        Ok(r) => r,
        Err(code) => return code,
    };
    let mut tee = TelemetrySink {
        inner: sink,
        telemetry,
        pending: Vec::new(),
        ros2,
    };
    let mut driver = new_driver(args, scenario);
    let realtime = args.net.mode == Mode::Realtime;
    let feed = tee.ros2.as_ref().and_then(|r| r.clock_feed());
    let mut pace = MissionClock::new(args.ros2.clock, args.rtf, realtime, feed);
    let mut robot = crate::robot_io::RobotIo::new(&args.ros2.odom_frame, SILENCE_FLOOR);
    if let Err(code) = start(
        args,
        &mut io,
        &mut driver,
        (&mut pace, &mut robot),
        &mut tee,
    )
    .await
    {
        return code;
    }
    let began = Instant::now();
    let stopped = match fly_ticks(
        args,
        &mut io,
        &mut driver,
        &mut tee,
        &mut pace,
        &mut robot,
        &mut stop,
    )
    .await
    {
        Ok(s) => s,
        Err(code) => return code,
    };
    // What the last tick had to say (a failsafe's reason) is said before the summary.
    if let Err(code) = io.flush(&mut driver).await {
        return code;
    }
    let wall = began.elapsed().as_secs_f64();
    let code = conclude(
        &mut io,
        &bus,
        &driver,
        &mut tee,
        stopped,
        (
            args.net.mode,
            wall,
            (args.net.mode == Mode::Realtime && args.ros2.enabled())
                .then(|| args.ros2.clock.as_str()),
        ),
    )
    .await;
    bus.close().await;
    protocol::shell::report_rss("world-sim");
    code
}

/// The ticks until the mission ends or the process is told to stop (the cause, if it was),
/// with a progress line every 2 s of wall time.
async fn fly_ticks(
    args: &WorldArgs,
    io: &mut WorldIo,
    driver: &mut WorldDriver,
    tee: &mut TelemetrySink<'_>,
    pace: &mut MissionClock,
    robot: &mut crate::robot_io::RobotIo,
    stop: &mut protocol::stop::StopWatch,
) -> Result<Option<protocol::stop::StopCause>, u8> {
    // Lockstep: a tick that waits this long for a command the world still expects ends the
    // mission (the same patience as for joining).
    let stall = Duration::from_secs_f64(args.join_timeout);
    // The wall clock since the start, stalls included (the pacer's own anchor moves past them).
    let began = Instant::now();
    let mut last_progress = Instant::now();
    while !driver.done() {
        if let Some(cause) = stop.poll() {
            driver.interrupt(&cause.describe(), tee);
            tee.publish().await;
            return Ok(Some(cause));
        }
        let tick = Tick { stall, robot };
        tick.fly(io, driver, tee, pace).await?;
        if last_progress.elapsed() >= Duration::from_secs(2) {
            last_progress = Instant::now();
            let c = driver.clock();
            let wall = began.elapsed().as_secs_f64();
            protocol::say!(
                "world-sim: t = {:.1} s sim, tick {}, {wall:.1} s wall",
                c.now(),
                c.tick
            );
        }
    }
    Ok(None)
}

/// Starts the mission on its clock and says so. When the start waits on something (an
/// external clock, a robot's first pose) the agents get the spec first. An external clock is
/// awaited first (at most the join timeout; without one the mission ends failed, logged);
/// another clock than tether's starts before the robot's first pose is awaited (its stamps need
/// the epoch), tether's after it.
async fn start(
    args: &WorldArgs,
    io: &mut WorldIo,
    driver: &mut WorldDriver,
    (pace, robot): (&mut MissionClock, &mut crate::robot_io::RobotIo),
    tee: &mut TelemetrySink<'_>,
) -> Result<(), u8> {
    use protocol::ros2_bus::ClockKind;
    let kind = pace.kind();
    if args.ros2.external_ugv() || kind != ClockKind::Tether {
        driver.announce();
        io.flush(driver).await?;
    }
    if kind == ClockKind::External {
        protocol::say!(
            "world-sim: waiting for /clock from the ROS 2 graph (--clock external), at most {} s (--join-timeout)",
            args.join_timeout
        );
        if !pace
            .await_source(Duration::from_secs_f64(args.join_timeout))
            .await
        {
            let reason = format!(
                "no /clock arrived from the ROS 2 graph within {} s (--join-timeout): is the simulator running and publishing /clock on this ROS domain?",
                args.join_timeout
            );
            driver.start_failed(&reason, tee);
            return io.flush(driver).await;
        }
    }
    if kind != ClockKind::Tether {
        pace.start();
    }
    if args.ros2.external_ugv() {
        robot
            .first_pose(&mut tee.ros2, driver, pace, args.join_timeout)
            .await;
    }
    driver.start(tee);
    if kind == ClockKind::Tether {
        pace.start();
    }
    io.flush(driver).await?;
    if args.net.mode == Mode::Realtime {
        // `tether run` times scripted process faults (--kill, --restart) from this line.
        let rtf = match kind {
            ClockKind::External => "set by /clock".to_string(),
            _ => args.rtf.to_string(),
        };
        protocol::say!("{MISSION_STARTED} (rtf {rtf}, clock {})", kind.as_str());
    }
    Ok(())
}

/// The summary line of a process run: the frames rejected anywhere in the mission (the
/// world's and what the agents acknowledged with), the mode, and the real-time factor reached.
fn summary_line(
    summary: Summary,
    mode: Mode,
    mine: RejectCounts,
    [uav, ugv]: [Option<RejectCounts>; 2],
    wall: f64,
) -> SummaryLine {
    let mut all = mine;
    for r in [uav, ugv].iter().flatten() {
        all.add(r);
    }
    let rtf = if wall > 0.0 {
        summary.mission_time / wall
    } else {
        0.0
    };
    SummaryLine {
        rejected: all,
        rejected_by: Some(RejectedBy {
            world: mine,
            uav,
            ugv,
        }),
        mode: Some(mode),
        rtf: Some(rtf),
        ..SummaryLine::new(summary, wall * 1e3)
    }
}

/// The world's sink in a process: the log (file or nothing), telemetry while watched, and the
/// ROS 2 topics with `--ros2`.
struct TelemetrySink<'a> {
    inner: &'a mut dyn EventSink,
    telemetry: ObserverPub,
    pending: Vec<String>,
    ros2: Option<protocol::ros2_bus::Ros2Bus>,
}

impl EventSink for TelemetrySink<'_> {
    fn wants_states(&self) -> bool {
        self.inner.wants_states() || self.telemetry.watched() || self.ros2.is_some()
    }

    fn emit(&mut self, t: f64, event: Event) {
        let watched = self.telemetry.watched();
        if !watched && self.ros2.is_none() {
            self.inner.emit(t, event);
            return;
        }
        let line = LogLine { t, event };
        if let Ok(s) = serde_json::to_string(&line) {
            if let Some(r) = &mut self.ros2 {
                r.line(&line, &s);
            }
            if watched {
                self.pending.push(s);
            }
        }
        self.inner.emit(t, line.event);
    }
}

impl TelemetrySink<'_> {
    /// Publishes what the last tick logged. A failed put loses a line for observers only.
    async fn publish(&mut self) {
        for line in self.pending.drain(..) {
            self.telemetry.put(line).await;
        }
        if let Some(r) = &mut self.ros2 {
            r.publish().await;
        }
    }
}
