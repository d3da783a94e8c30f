//! The live ROS 2 side of a mission (`--ros2`): a Zenoh session of its own, apart from the
//! mission's peers, that appears in a ROS 2 graph on rmw_zenoh as the node `tether` with one
//! publisher per [`Topic`] (liveliness tokens, keys and attachments of `ros2::graph`), and
//! publishes what `ros2::Translator` makes of each event-log line. Congestion control Drop:
//! a slow or absent ROS 2 side never holds the mission up.

use crate::LogLine;
use crate::ros2::{Topic, Translator, graph};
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

    /// The same flags, for a child process.
    pub fn to_args(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.ros2 {
            v.push("--ros2".into());
        }
        if let Some(d) = self.ros_domain_id {
            v.extend(["--ros-domain-id".into(), d.to_string()]);
        }
        for e in &self.ros2_connect {
            v.extend(["--ros2-connect".into(), e.clone()]);
        }
        v
    }
}

struct Out {
    topic: Topic,
    publisher: zenoh::pubsub::Publisher<'static>,
    gid: [u8; 16],
    seq: i64,
}

/// The open ROS 2 side.
pub struct Ros2Bus {
    session: zenoh::Session,
    outs: Vec<Out>,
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
            outs.push(Out {
                topic,
                publisher,
                gid: graph::gid(&token),
                seq: 0,
            });
            tokens.push(declare(&session, token).await?);
        }
        Ok(Self {
            session,
            outs,
            tokens,
            translator: Translator::default(),
            pending: Vec::new(),
        })
    }

    /// A log line, with its JSON text: its messages wait for [`Ros2Bus::publish`].
    pub fn line(&mut self, line: &LogLine, json: &str) {
        let msgs = self.translator.line(line, json);
        self.pending.extend(msgs);
    }

    /// Publishes what the lines since the last call made. A failed put is lost for ROS 2 only.
    pub async fn publish(&mut self) {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as i64)
            .unwrap_or(0);
        for (topic, bytes) in std::mem::take(&mut self.pending) {
            let Some(out) = self.outs.iter_mut().find(|o| o.topic == topic) else {
                continue;
            };
            out.seq += 1;
            let attachment = graph::attachment(out.seq, now, &out.gid);
            let _ = out
                .publisher
                .put(bytes)
                .attachment(attachment.to_vec())
                .await;
        }
    }

    /// Closes the session (at most a second).
    pub async fn close(self) {
        drop(self.outs);
        drop(self.tokens);
        let _ = tokio::time::timeout(std::time::Duration::from_secs(1), self.session.close()).await;
    }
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
