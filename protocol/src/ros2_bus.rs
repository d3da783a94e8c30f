//! The live ROS 2 side of a mission (`--ros2`): a Zenoh session of its own, apart from the
//! mission's peers, that appears in a ROS 2 graph on rmw_zenoh as the node `tether` with one
//! publisher per [`Topic`] (liveliness tokens, keys and attachments of `ros2::graph`), and
//! publishes what `ros2::Translator` makes of each event-log line. Congestion control Drop:
//! a slow or absent ROS 2 side never holds the mission up.

use crate::LogLine;
use crate::ros2::graph::Entity;
use crate::ros2::{Topic, Translator, graph, ugv};
use clap::Args;
use zenoh::qos::CongestionControl;

/// The flags of `--ros2`.
#[derive(Debug, Clone, Args, Default)]
pub struct Ros2Args {
    /// Publish the mission live as ROS 2 topics over rmw_zenoh (docs/ros2.md).
    #[arg(long)]
    pub ros2: bool,
    /// The ROS 2 domain (default: $ROS_DOMAIN_ID, else 0).
    #[arg(long, value_name = "N")]
    pub ros_domain_id: Option<u32>,
    /// The Zenoh router of the ROS 2 graph (repeatable; default tcp/localhost:7447, where
    /// `ros2 run rmw_zenoh_cpp rmw_zenohd` listens).
    #[arg(long, value_name = "ENDPOINT")]
    pub ros2_connect: Vec<String>,
    /// Who moves the UGV: tether's own model, or (real time only) a robot outside tether that
    /// takes /tether/ugv/cmd_vel and answers each /clock tick with /tether/ugv/odom. External
    /// opens the --ros2 session (docs/ros2.md, "An external UGV").
    #[arg(long, value_enum, default_value_t = UgvBody::Internal, value_name = "WHO")]
    pub ugv: UgvBody,
    /// Whose clock the mission runs on (real time, docs/ros2.md "Clocks"): tether publishes
    /// /clock; external follows the graph's /clock as a use_sim_time node does (a simulator
    /// is the time master); system is the wall clock (ROS time = UNIX time, rtf 1).
    #[arg(long, value_enum, default_value_t = ClockKind::Tether, value_name = "WHOSE")]
    pub clock: ClockKind,
    /// s of the clock's time: the oldest odometry sample a tick's pose is extrapolated from
    /// (by its twist) when none brackets the tick.
    #[arg(long, default_value_t = DEFAULT_ODOM_MAX_AGE, value_parser = odom_max_age, value_name = "S")]
    pub odom_max_age: f64,
    /// The odometry frame taken besides `map`: its first pose is the depot, facing the
    /// scenario's heading (no /tf needed).
    #[arg(long, default_value = DEFAULT_ODOM_FRAME, value_name = "FRAME")]
    pub odom_frame: String,
}

/// s: `--odom-max-age`'s default.
pub const DEFAULT_ODOM_MAX_AGE: f64 = 0.1;

/// `--odom-frame`'s default: REP 105's odometry frame.
pub const DEFAULT_ODOM_FRAME: &str = "odom";

fn odom_max_age(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("{s:?} is not a number of seconds"))?;
    if !(v.is_finite() && v > 0.0 && v <= 10.0) {
        return Err(format!(
            "must be a positive number of seconds up to 10, got {s}"
        ));
    }
    Ok(v)
}

/// Whose clock a mission runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ClockKind {
    /// tether's own: the world paces the ticks and publishes /clock.
    #[default]
    Tether,
    /// The ROS 2 graph's /clock (a simulator's): a tick is due when it passes.
    External,
    /// The wall clock: ROS time is UNIX time; mission time starts at the first tick.
    System,
}

impl ClockKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ClockKind::Tether => "tether",
            ClockKind::External => "external",
            ClockKind::System => "system",
        }
    }
}

/// Who moves the UGV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum UgvBody {
    /// tether integrates the UGV agent's commands.
    #[default]
    Internal,
    /// A robot outside tether, over ROS 2 (cmd_vel out, odometry in).
    External,
}

/// Where rmw_zenoh's router listens by default.
pub const DEFAULT_ROUTER: &str = "tcp/localhost:7447";

impl Ros2Args {
    /// The domain: the flag, else `ROS_DOMAIN_ID`, else 0.
    pub fn domain(&self) -> Result<u32, String> {
        if let Some(d) = self.ros_domain_id {
            return Ok(d);
        }
        match std::env::var("ROS_DOMAIN_ID") {
            Ok(v) if !v.trim().is_empty() => v.trim().parse().map_err(|_| {
                format!(
                    "ROS_DOMAIN_ID must be a domain number, got {v:?} (or give --ros-domain-id)"
                )
            }),
            _ => Ok(0),
        }
    }

    /// Whether the ROS 2 session is open: `--ros2`, or an external UGV.
    pub fn enabled(&self) -> bool {
        self.ros2 || self.external_ugv()
    }

    pub fn external_ugv(&self) -> bool {
        self.ugv == UgvBody::External
    }

    /// The same flags, for a child process.
    pub fn to_args(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.ros2 {
            v.push("--ros2".into());
        }
        if self.external_ugv() {
            v.extend(["--ugv".into(), "external".into()]);
        }
        if let Some(d) = self.ros_domain_id {
            v.extend(["--ros-domain-id".into(), d.to_string()]);
        }
        for e in &self.ros2_connect {
            v.extend(["--ros2-connect".into(), e.clone()]);
        }
        if self.clock != ClockKind::Tether {
            v.extend(["--clock".into(), self.clock.as_str().into()]);
        }
        if self.odom_max_age != DEFAULT_ODOM_MAX_AGE {
            v.extend(["--odom-max-age".into(), self.odom_max_age.to_string()]);
        }
        if self.odom_frame != DEFAULT_ODOM_FRAME {
            v.extend(["--odom-frame".into(), self.odom_frame.clone()]);
        }
        v
    }

    /// What the flags cannot mean together, for a mission in real time or not: a clock other
    /// than tether's needs the ROS 2 session and real time, and the wall clock runs at rtf 1.
    pub fn check(&self, realtime: bool, rtf: f64) -> Result<(), String> {
        let clock = self.clock.as_str();
        if self.clock != ClockKind::Tether {
            if !self.enabled() {
                return Err(format!(
                    "--clock {clock} needs --ros2 or --ugv external: the clock comes from the ROS 2 graph"
                ));
            }
            if !realtime {
                return Err(format!(
                    "--clock {clock} needs --mode realtime: another clock moves on its own"
                ));
            }
        }
        if self.clock == ClockKind::System && rtf != 1.0 {
            return Err(format!(
                "--clock system runs at the wall clock's pace: --rtf must be 1, got {rtf}"
            ));
        }
        Ok(())
    }
}

/// One publisher with what its attachments carry.
struct Out {
    publisher: zenoh::pubsub::Publisher<'static>,
    gid: [u8; 16],
    seq: i64,
}

impl Out {
    /// Puts one sample with its attachment, stamped `unix_ns`. A failed put is lost for ROS 2
    /// only.
    async fn put_at(&mut self, bytes: Vec<u8>, unix_ns: i64) {
        self.seq += 1;
        let attachment = graph::attachment(self.seq, unix_ns, &self.gid);
        let _ = self
            .publisher
            .put(bytes)
            .attachment(attachment.to_vec())
            .await;
    }

    async fn put(&mut self, bytes: Vec<u8>) {
        self.put_at(bytes, unix_now_ns()).await;
    }
}

/// ns since the Unix epoch (0 if the clock is before it): the attachments' source timestamp.
fn unix_now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

impl ExternalIo {
    /// The cmd_vel publisher and the odometry subscriber, each with its liveliness token (entity
    /// ids after the topics').
    async fn open(
        session: &zenoh::Session,
        domain: u32,
        zid: &str,
        tokens: &mut Vec<zenoh::liveliness::LivelinessToken>,
    ) -> Result<Self, String> {
        let first = Topic::ALL.len() as u32 + 1;
        let pub_token = graph::entity_token(
            domain,
            zid,
            first,
            Entity::Publisher,
            ugv::CMD_VEL,
            ugv::TWIST,
        );
        let publisher = session
            .declare_publisher(graph::key(domain, ugv::CMD_VEL, ugv::TWIST))
            .congestion_control(CongestionControl::Drop)
            .await
            .map_err(|e| format!("ROS 2 publisher {}: {e}", ugv::CMD_VEL))?;
        let sub_token = graph::entity_token(
            domain,
            zid,
            first + 1,
            Entity::Subscriber,
            ugv::ODOM,
            ugv::ODOMETRY,
        );
        let odom = session
            .declare_subscriber(format!("{domain}{}/**", ugv::ODOM))
            .with(zenoh::handlers::RingChannel::new(ODOMETRY_QUEUE))
            .await
            .map_err(|e| format!("ROS 2 subscriber {}: {e}", ugv::ODOM))?;
        let gid = graph::gid(&pub_token);
        tokens.push(declare(session, pub_token).await?);
        tokens.push(declare(session, sub_token).await?);
        Ok(Self {
            cmd_vel: Out {
                publisher,
                gid,
                seq: 0,
            },
            odom,
            odom_type: graph::key(domain, ugv::ODOM, ugv::ODOMETRY),
        })
    }
}

/// Odometry samples held while the world is busy: the newest win, older ones are dropped.
const ODOMETRY_QUEUE: usize = 64;

/// The external UGV's side of the session: its motion out, its odometry in.
struct ExternalIo {
    cmd_vel: Out,
    odom: zenoh::pubsub::Subscriber<zenoh::handlers::RingChannelHandler<zenoh::sample::Sample>>,
    /// The key prefix an odometry sample of the right type carries (the rest is its hash).
    odom_type: String,
}

/// One sample on the odometry topic: its payload, if its key names the type tether reads.
pub enum OdometrySample {
    Payload(Vec<u8>),
    /// Another type or type hash on the topic's key, named.
    WrongType(String),
}

/// The open ROS 2 side.
pub struct Ros2Bus {
    session: zenoh::Session,
    clock_kind: ClockKind,
    /// `--clock external`: the graph's /clock, as it arrives.
    clock_in: Option<(ClockFeed, zenoh::pubsub::Subscriber<()>)>,
    outs: Vec<(Topic, Out)>,
    external: Option<ExternalIo>,
    /// Held for as long as the node is in the graph.
    tokens: Vec<zenoh::liveliness::LivelinessToken>,
    translator: Translator,
    pending: Vec<(Topic, Vec<u8>)>,
}

impl Ros2Bus {
    /// Opens the session (peer mode, connecting to the router; it keeps trying in the
    /// background if none is up yet) and declares the node and its publishers.
    pub async fn open(args: &Ros2Args) -> Result<Self, String> {
        let domain = args.domain()?;
        let connect = if args.ros2_connect.is_empty() {
            vec![DEFAULT_ROUTER.to_string()]
        } else {
            args.ros2_connect.clone()
        };
        let mut cfg = zenoh::Config::default();
        let list: Vec<String> = connect.iter().map(|e| format!("{e:?}")).collect();
        let set = |cfg: &mut zenoh::Config, k: &str, v: &str| {
            cfg.insert_json5(k, v)
                .map_err(|e| format!("--ros2-connect {connect:?}: {e}"))
        };
        set(&mut cfg, "mode", "\"peer\"")?;
        set(&mut cfg, "scouting/multicast/enabled", "false")?;
        set(&mut cfg, "listen/endpoints", "[\"tcp/127.0.0.1:0\"]")?;
        set(
            &mut cfg,
            "connect/endpoints",
            &format!("[{}]", list.join(",")),
        )?;
        let session = zenoh::open(cfg)
            .await
            .map_err(|e| format!("the ROS 2 session could not start: {e}"))?;
        let zid = graph::zid_string(&session.zid().to_le_bytes());
        let mut tokens = vec![declare(&session, graph::node_token(domain, &zid)).await?];
        let mut outs = Vec::new();
        for (i, topic) in Topic::ALL.into_iter().enumerate() {
            let token = graph::publisher_token(domain, &zid, i as u32 + 1, topic);
            let publisher = session
                .declare_publisher(graph::data_key(domain, topic))
                .congestion_control(CongestionControl::Drop)
                .await
                .map_err(|e| format!("ROS 2 publisher {}: {e}", topic.name()))?;
            outs.push((
                topic,
                Out {
                    publisher,
                    gid: graph::gid(&token),
                    seq: 0,
                },
            ));
            tokens.push(declare(&session, token).await?);
        }
        let external = match args.external_ugv() {
            true => Some(ExternalIo::open(&session, domain, &zid, &mut tokens).await?),
            false => None,
        };
        let clock_in = match args.clock {
            ClockKind::External => Some(clock_subscriber(&session, domain).await?),
            _ => None,
        };
        Ok(Self {
            session,
            clock_kind: args.clock,
            clock_in,
            outs,
            external,
            tokens,
            translator: Translator::default(),
            pending: Vec::new(),
        })
    }

    /// `--ugv external`: the twist over the tick (m/s forward, rad/s counter-clockwise), which
    /// the robot integrates when the clock next moves on.
    pub async fn twist(&mut self, twist: (f64, f64)) {
        if let Some(x) = &mut self.external {
            x.cmd_vel.put(ugv::twist(twist.0, twist.1)).await;
        }
    }

    /// `/clock` at `t` (s). With an external UGV the world publishes it itself, a tick ahead of
    /// the log, and again while it awaits the robot's answer (the robot answers a repeated tick
    /// with the same odometry).
    pub async fn clock(&mut self, t: f64) {
        if self.clock_kind != ClockKind::Tether {
            return;
        }
        if let Some((_, out)) = self.outs.iter_mut().find(|o| o.0 == Topic::Clock) {
            out.put(crate::ros2::clock(t)).await;
        }
    }

    /// `--ugv external`: the next sample on the odometry topic (pending for ever without one).
    pub async fn odometry(&self) -> OdometrySample {
        let Some(x) = &self.external else {
            return std::future::pending().await;
        };
        match x.odom.recv_async().await {
            Ok(s) => {
                let key = s.key_expr().as_str();
                if key == x.odom_type {
                    OdometrySample::Payload(s.payload().to_bytes().to_vec())
                } else {
                    OdometrySample::WrongType(key.to_string())
                }
            }
            Err(_) => std::future::pending().await,
        }
    }

    /// The graph's /clock as it arrives (`--clock external`).
    pub fn clock_feed(&self) -> Option<ClockFeed> {
        self.clock_in.as_ref().map(|(f, _)| f.clone())
    }

    /// A log line, with its JSON text: its messages wait for [`Ros2Bus::publish`]. With an
    /// external UGV the clock is not the log's: the world publishes it a tick ahead; on another
    /// clock than tether's, nobody in tether publishes /clock.
    pub fn line(&mut self, line: &LogLine, json: &str) {
        let own_clock = self.external.is_some() || self.clock_kind != ClockKind::Tether;
        let msgs = self.translator.line(line, json);
        self.pending.extend(
            msgs.into_iter()
                .filter(|m| !(own_clock && m.0 == Topic::Clock)),
        );
    }

    /// Publishes what the lines since the last call made. A failed put is lost for ROS 2 only.
    pub async fn publish(&mut self) {
        let now = unix_now_ns();
        for (topic, bytes) in std::mem::take(&mut self.pending) {
            if let Some((_, out)) = self.outs.iter_mut().find(|o| o.0 == topic) {
                out.put_at(bytes, now).await;
            }
        }
    }

    /// Closes the session (at most a second).
    pub async fn close(self) {
        drop(self.clock_in);
        drop(self.external);
        drop(self.outs);
        drop(self.tokens);
        let _ = tokio::time::timeout(std::time::Duration::from_secs(1), self.session.close()).await;
    }
}

/// The graph's /clock as it arrives: the newest ROS time (ns), the samples dropped, and a
/// wake-up for whoever waits on it. Untrusted bytes: each sample is decoded by
/// `ugv::decode_clock`; one that does not decode, or goes back in time, only counts.
#[derive(Debug, Clone, Default)]
pub struct ClockFeed {
    inner: std::sync::Arc<ClockState>,
}

#[derive(Debug, Default)]
struct ClockState {
    /// ns of ROS time, plus one (0: none yet).
    newest: std::sync::atomic::AtomicU64,
    dropped: std::sync::atomic::AtomicU64,
    notify: tokio::sync::Notify,
}

impl ClockFeed {
    /// s of ROS time: the newest clock heard, if any.
    pub fn newest(&self) -> Option<f64> {
        match self.inner.newest.load(std::sync::atomic::Ordering::Acquire) {
            0 => None,
            n => Some((n - 1) as f64 * 1e-9),
        }
    }

    /// Samples dropped: undecodable, or earlier than one already heard.
    pub fn dropped(&self) -> u64 {
        self.inner
            .dropped
            .load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Waits for the next clock sample, at most `wall`.
    pub async fn changed(&self, wall: std::time::Duration) {
        let _ = tokio::time::timeout(wall, self.inner.notify.notified()).await;
    }

    /// A sample's payload.
    pub fn feed(&self, bytes: &[u8]) {
        use std::sync::atomic::Ordering;
        let Ok(ns) = ugv::decode_clock(bytes) else {
            self.inner.dropped.fetch_add(1, Ordering::Relaxed);
            return;
        };
        let before = self.inner.newest.fetch_max(ns + 1, Ordering::AcqRel);
        if before > ns + 1 {
            self.inner.dropped.fetch_add(1, Ordering::Relaxed);
        }
        self.inner.notify.notify_waiters();
    }
}

async fn clock_subscriber(
    session: &zenoh::Session,
    domain: u32,
) -> Result<(ClockFeed, zenoh::pubsub::Subscriber<()>), String> {
    let feed = ClockFeed::default();
    let sink = feed.clone();
    let key = graph::key(domain, "/clock", crate::ros2::CLOCK);
    let sub = session
        .declare_subscriber(key)
        .callback(move |s| sink.feed(&s.payload().to_bytes()))
        .await
        .map_err(|e| format!("ROS 2 subscriber /clock: {e}"))?;
    Ok((feed, sub))
}

async fn declare(
    session: &zenoh::Session,
    key: String,
) -> Result<zenoh::liveliness::LivelinessToken, String> {
    session
        .liveliness()
        .declare_token(key.clone())
        .await
        .map_err(|e| format!("ROS 2 liveliness token {key}: {e}"))
}
