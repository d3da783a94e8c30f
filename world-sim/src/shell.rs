//! The world's process: a thin tokio shell around [`World`] (the Zenoh side of docs/protocol.md).
//!
//! Lockstep: per tick, publish both observations (each with the peer-message count the barrier
//! needs), wait for both commands of that tick, step the world, log. Real time: ticks follow the
//! wall clock scaled by `--rtf`; the commands that have arrived are used, a silent agent's vehicle
//! keeps its last command, and nothing waits. Either way the world is the log's one writer.

use crate::sink::{EventSink, JsonlSink, NullSink};
use crate::stats::{MissionStatus, summary_json};
use crate::{Scenario, World};
use clap::Args;
use planner_core::online::UavAction;
use protocol::bus::{JSON, ObserverPub};
use protocol::cli::NetArgs;
use protocol::codec::Role;
use protocol::exit;
use protocol::links::WorldLinks;
use protocol::shell::{PeerChange, wait_for_peers, wait_matched};
use protocol::wire::{Ack, End, FromUav, FromUgv, Mode, SpecMsg, ToUav, ToUgv, spec_hash};
use protocol::{UavCommand, UgvCommand};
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
    #[arg(long, default_value_t = 1.0)]
    pub rtf: f64,
    #[command(flatten)]
    pub faults: crate::FaultArgs,
    #[command(flatten)]
    pub policy: crate::PolicyArgs,
    /// Seconds to wait for the agents to appear.
    #[arg(long, default_value_t = 30.0)]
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
    if let Err(e) = args
        .policy
        .apply(&mut scenario)
        .and_then(|()| crate::policy_args::refuse_oracle(&scenario))
    {
        return usage(e);
    }
    if !(args.rtf.is_finite() && args.rtf > 0.0) {
        return usage(format!("--rtf must be a positive number, got {}", args.rtf));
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

async fn fly(args: &WorldArgs, scenario: &Scenario, sink: &mut dyn EventSink) -> u8 {
    let bus = match protocol::shell::open(&args.net.options(), Role::World).await {
        Ok(b) => b,
        Err((code, e)) => {
            protocol::say!("world-sim: {e}");
            return code;
        }
    };
    let k = bus.keys.clone();
    let setup = async {
        let uav_cmds = bus.subscribe::<FromUav>(k.uav_command(), Role::Uav).await?;
        let ugv_cmds = bus.subscribe::<FromUgv>(k.ugv_command(), Role::Ugv).await?;
        let uav_acks = bus.subscribe::<Ack>(k.ack(Role::Uav), Role::Uav).await?;
        let ugv_acks = bus.subscribe::<Ack>(k.ack(Role::Ugv), Role::Ugv).await?;
        let peers = protocol::shell::peers(&bus).await?;
        let spec = bus.publisher(k.spec()).await?;
        let to_uav = bus.publisher(k.uav_observation()).await?;
        let to_ugv = bus.publisher(k.ugv_observation()).await?;
        let end = bus.publisher(k.end()).await?;
        let telemetry = bus.observer_publisher(k.telemetry(), JSON).await?;
        bus.announce().await?;
        Ok::<_, protocol::bus::BusError>((
            uav_cmds, ugv_cmds, uav_acks, ugv_acks, peers, spec, to_uav, to_ugv, end, telemetry,
        ))
    };
    let (
        mut uav_cmds,
        mut ugv_cmds,
        mut uav_acks,
        mut ugv_acks,
        peers,
        mut spec_pub,
        mut to_uav,
        mut to_ugv,
        mut end_pub,
        telemetry,
    ) = match setup.await {
        Ok(x) => x,
        Err(e) => return infra(e),
    };
    let mut peers = peers;
    let join = Duration::from_secs_f64(args.join_timeout);
    if let Err(e) = wait_for_peers(&mut peers, &[Role::Uav, Role::Ugv], join, &bus.mission).await {
        protocol::say!("world-sim: {e}");
        return e.exit_code();
    }
    let mut tee = TelemetrySink {
        inner: sink,
        telemetry,
        pending: Vec::new(),
    };
    if let Err(e) = wait_matched(&[&spec_pub, &to_uav, &to_ugv, &end_pub], join).await {
        return infra(e);
    }

    let mut world = World::new(scenario);
    let spec = world.spec();
    let msg = SpecMsg {
        spec_hash: spec_hash(&spec),
        spec,
        dt: scenario.sim.dt,
        seed: scenario.seed,
        version: protocol::VERSION.to_string(),
        mode: args.net.mode,
        faults: world.faults().clone(),
    };
    if let Err(e) = spec_pub.send(0, 0.0, &msg).await {
        return infra(e);
    }
    world.start(protocol::VERSION, &mut tee);
    let mut links = WorldLinks::new(world.faults(), scenario.sim.dt);
    let started = Instant::now();
    if args.net.mode == Mode::Realtime {
        // `tether run` times scripted process faults (--kill, --restart) from this line.
        protocol::say!("{MISSION_STARTED} (rtf {})", args.rtf);
    }
    let mut last_progress = Instant::now();
    let mut uav_sent = 0u64;
    let mut ugv_sent = 0u64;
    let mut uav_cmd = UavCommand {
        tick: 0,
        action: UavAction::Land,
        events: Vec::new(),
    };
    let still = UgvCommand {
        tick: 0,
        rotate: 0.0,
        drive: 0.0,
    };
    let mut ugv_cmd = still;
    // Real time only: the UGV agent may die and be restarted; its vehicle holds still meanwhile.
    let mut ugv_alive = true;
    loop {
        let n = world.clock().tick;
        let t = world.clock().now();
        if args.net.mode == Mode::Realtime {
            let due = started + Duration::from_secs_f64(t / args.rtf);
            tokio::time::sleep_until(due.into()).await;
        }
        let sends = async {
            to_uav
                .send(
                    n,
                    t,
                    &ToUav {
                        obs: world.observe_uav(),
                        peer_expected: ugv_sent,
                    },
                )
                .await?;
            to_ugv
                .send(
                    n,
                    t,
                    &ToUgv {
                        obs: world.observe_ugv(),
                        peer_expected: uav_sent,
                    },
                )
                .await
        };
        if let Err(e) = sends.await {
            return infra(e);
        }
        let stepping = links.send_observations(n);
        uav_cmd.events.clear();
        let mut gone = None;
        match args.net.mode {
            Mode::Lockstep => {
                // Wait for the commands of the agents that act this tick (the fault model may
                // have kept an observation from one: it then sends nothing).
                let (mut got_uav, mut got_ugv) = (!stepping.uav, !stepping.ugv);
                while !(got_uav && got_ugv) {
                    tokio::select! {
                        Some((h, m)) = uav_cmds.recv() => if h.tick == n {
                            uav_sent = m.sent;
                            links.uav_command(n, m.command.action);
                            uav_cmd.events = m.command.events;
                            got_uav = true;
                        },
                        Some((h, m)) = ugv_cmds.recv() => if h.tick == n {
                            ugv_sent = m.sent;
                            links.ugv_command(n, m.command);
                            got_ugv = true;
                        },
                        Some(c) = peers.next() => if let PeerChange::Lost(r) = c {
                            gone = Some(r);
                            break;
                        },
                    }
                }
                links.radio_sent(n, uav_sent, ugv_sent);
            }
            Mode::Realtime => {
                // This tick's commands may arrive until the next tick is due; whatever has not
                // by then is not waited for (the vehicle keeps its last command). Late commands'
                // events are still logged, once.
                let next_due =
                    started + Duration::from_secs_f64(world.clock().at(n + 1) / args.rtf);
                let (mut got_uav, mut got_ugv) = (!stepping.uav, !stepping.ugv || !ugv_alive);
                while !(got_uav && got_ugv) {
                    tokio::select! {
                        Some((h, m)) = uav_cmds.recv() => {
                            let sent = h.tick.min(n);
                            uav_sent = uav_sent.max(m.sent);
                            links.uav_command(sent, m.command.action);
                            uav_cmd.events.extend(m.command.events);
                            links.radio_sent(sent, uav_sent, ugv_sent);
                            got_uav |= h.tick == n;
                        }
                        Some((h, m)) = ugv_cmds.recv(), if ugv_alive => {
                            let sent = h.tick.min(n);
                            ugv_sent = ugv_sent.max(m.sent);
                            links.ugv_command(sent, m.command);
                            links.radio_sent(sent, uav_sent, ugv_sent);
                            got_ugv |= h.tick == n;
                        }
                        Some(c) = peers.next() => match c {
                            PeerChange::Lost(Role::Ugv) => {
                                protocol::say!(
                                    "world-sim: lost the ugv-agent at t = {:.2} s sim; the UGV holds still until one joins",
                                    world.clock().now()
                                );
                                ugv_alive = false;
                                got_ugv = true;
                            }
                            PeerChange::Lost(r) => { gone = Some(r); break; }
                            PeerChange::Joined(Role::Ugv) if !ugv_alive => {
                                // A new UGV agent: it needs the mission, then its pose comes with
                                // the next observation and its site from the UAV's re-sends.
                                if let Err(e) = spec_pub.send(n, t, &msg).await {
                                    return infra(e);
                                }
                                protocol::say!(
                                    "world-sim: a ugv-agent joined at t = {:.2} s sim",
                                    world.clock().now()
                                );
                                ugv_sent = 0;
                                links.ugv_restarted();
                                ugv_alive = true;
                            }
                            PeerChange::Joined(_) | PeerChange::Duplicate(_) => {}
                        },
                        _ = tokio::time::sleep_until(next_due.into()) => break,
                    }
                }
            }
        }
        if let Some(r) = gone {
            let reason = format!(
                "lost the {}-agent process at t = {:.2} s sim",
                r.as_str(),
                world.clock().now()
            );
            protocol::say!("world-sim: {reason}: the mission cannot go on");
            world.end_lost(&reason, &mut tee);
            break;
        }
        let (action, cmd) = links.commands(n);
        if let Some(a) = action {
            uav_cmd.action = a;
        }
        if let Some(c) = cmd {
            ugv_cmd = c;
        }
        if !ugv_alive {
            ugv_cmd = still;
        }
        uav_cmd.tick = n;
        let done = world.step(&uav_cmd, &ugv_cmd, links.take_faults(), &mut tee);
        tee.publish().await;
        if last_progress.elapsed() >= Duration::from_secs(2) {
            last_progress = Instant::now();
            protocol::say!(
                "world-sim: t = {:.1} s sim, tick {}, {:.1} s wall",
                world.clock().now(),
                world.clock().tick,
                started.elapsed().as_secs_f64()
            );
        }
        if done {
            break;
        }
    }

    let summary = world.summary();
    let wall = started.elapsed().as_secs_f64();
    let code = if summary.status == MissionStatus::Completed {
        exit::OK
    } else {
        exit::MISSION
    };
    let end = End {
        status: summary.status.as_str().to_string(),
        exit_code: code,
    };
    let _ = end_pub
        .send(world.clock().tick, world.clock().now(), &end)
        .await;
    // Acknowledged ends let every process exit knowing the others heard it.
    let deadline = tokio::time::Instant::now() + Duration::from_secs(2);
    let (mut a, mut b) = (None, None);
    while a.is_none() || b.is_none() {
        tokio::select! {
            Some((_, m)) = uav_acks.recv(), if a.is_none() => a = Some(m.rejected),
            Some((_, m)) = ugv_acks.recv(), if b.is_none() => b = Some(m.rejected),
            _ = tokio::time::sleep_until(deadline) => break,
        }
    }
    // Frames rejected anywhere in the mission: the world's and what the agents report.
    let mine = bus.rejects();
    let mut all = mine;
    for r in [a, b].iter().flatten() {
        all.add(r);
    }
    let mut v = summary_json(&summary, wall * 1e3, all);
    let map = v.as_object_mut().expect("an object");
    map.insert(
        "rejected_by".into(),
        serde_json::json!({ "world": mine, "uav": a, "ugv": b }),
    );
    map.insert("mode".into(), serde_json::json!(args.net.mode.as_str()));
    map.insert(
        "rtf".into(),
        serde_json::json!(if wall > 0.0 {
            summary.mission_time / wall
        } else {
            0.0
        }),
    );
    println!("{v}");
    bus.close().await;
    protocol::shell::report_rss("world-sim");
    code
}

/// The world's sink in a process: the log (file or nothing) and, while watched, telemetry.
struct TelemetrySink<'a> {
    inner: &'a mut dyn EventSink,
    telemetry: ObserverPub,
    pending: Vec<String>,
}

impl EventSink for TelemetrySink<'_> {
    fn wants_states(&self) -> bool {
        self.inner.wants_states() || self.telemetry.watched()
    }

    fn emit(&mut self, t: f64, event: protocol::Event) {
        if self.telemetry.watched() {
            let line = protocol::LogLine { t, event };
            if let Ok(s) = serde_json::to_string(&line) {
                self.pending.push(s);
            }
            self.inner.emit(t, line.event);
        } else {
            self.inner.emit(t, event);
        }
    }
}

impl TelemetrySink<'_> {
    /// Publishes what the last tick logged. A failed put loses a line for observers only.
    async fn publish(&mut self) {
        for line in self.pending.drain(..) {
            self.telemetry.put(line).await;
        }
    }
}
