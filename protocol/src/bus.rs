//! The typed bus over a Zenoh session: the only code (with the process shells) that knows Zenoh.
//!
//! - Session: peer mode, multicast scouting off, explicit `--listen` / `--connect` endpoints
//!   (full mesh: every process listens on an address the others can reach), fast connect
//!   retries; a `--zenoh-config` json5 file is read first and the flags override it.
//! - Publishers: reliable, congestion control Block, priority RealTime: nothing the protocol
//!   needs may be dropped silently. Each frame carries the [`Header`] of `codec`.
//! - Subscribers: every frame goes through `codec::decode`; what fails is counted by reason,
//!   logged (rate-limited) and dropped.
//! - Liveliness: each process declares `alive/<role>`; [`Bus::watch_peers`] reports arrivals
//!   and losses.

use crate::Role;
use crate::admit::Inbox;
use crate::codec::{self, Header, PROTOCOL_VERSION, Reject, RejectCounts};
use crate::keys::{BadMissionId, Keys};
use crate::peers::PeerEvent;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use thiserror::Error;
use tokio::sync::mpsc;
use zenoh::bytes::Encoding;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::SampleKind;

/// How a process joins the network: the flags every role binary takes.
#[derive(Debug, Clone, Default)]
pub struct NetOptions {
    pub mission: String,
    /// Endpoints to listen on, e.g. `tcp/127.0.0.1:7447`.
    pub listen: Vec<String>,
    /// Endpoints of the other processes.
    pub connect: Vec<String>,
    /// A Zenoh json5 configuration read first; the flags above override it.
    pub zenoh_config: Option<PathBuf>,
}

#[derive(Debug, Error)]
pub enum BusError {
    #[error(transparent)]
    Mission(#[from] BadMissionId),
    #[error("cannot read the Zenoh configuration {path}: {message}")]
    Config { path: String, message: String },
    #[error("bad endpoint list: {0}")]
    Endpoint(String),
    #[error("Zenoh could not start: {0}")]
    Open(String),
    #[error("Zenoh error: {0}")]
    Zenoh(String),
}

impl BusError {
    /// The exit code this error calls for: bad input is the user's to fix (2), the rest is
    /// infrastructure (3).
    pub fn exit_code(&self) -> u8 {
        match self {
            BusError::Mission(_) | BusError::Config { .. } | BusError::Endpoint(_) => {
                crate::exit::USAGE
            }
            BusError::Open(_) | BusError::Zenoh(_) => crate::exit::INFRA,
        }
    }
}

fn zerr(e: impl std::fmt::Display) -> BusError {
    BusError::Zenoh(e.to_string())
}

/// One process's connection to the mission.
pub struct Bus {
    session: zenoh::Session,
    pub keys: Keys,
    pub mission: String,
    pub role: Role,
    /// Tells this process apart from another claiming the same role.
    pub instance: u64,
    /// The endpoints this process was given, in words (for a join that finds nobody).
    pub reach: String,
    rejects: Arc<Mutex<RejectCounts>>,
    keep: Mutex<Vec<zenoh::pubsub::Subscriber<()>>>,
    keep_live: Mutex<Vec<zenoh::liveliness::LivelinessToken>>,
}

/// Bytes: the largest message Zenoh itself reassembles, a frame plus room for Zenoh's headers.
pub const ZENOH_MAX_MESSAGE: usize = codec::MAX_FRAME + (64 << 10);

/// Where a process listens when neither `--listen` nor a Zenoh configuration says: loopback, a
/// port of the system's choosing.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:0";

/// Builds the Zenoh configuration from a file (if any) and the flags.
pub fn zenoh_config(opts: &NetOptions) -> Result<zenoh::Config, BusError> {
    let mut cfg = match &opts.zenoh_config {
        Some(p) => zenoh::Config::from_file(p).map_err(|e| BusError::Config {
            path: p.display().to_string(),
            message: e.to_string(),
        })?,
        None => {
            let mut c = zenoh::Config::default();
            c.insert_json5("mode", "\"peer\"").map_err(zerr)?;
            c.insert_json5("scouting/multicast/enabled", "false")
                .map_err(zerr)?;
            c
        }
    };
    let list = |v: &[String]| serde_json_list(v);
    if opts.listen.is_empty() && opts.zenoh_config.is_none() {
        // Nothing said: this machine only. Other hosts need an address given (--listen).
        cfg.insert_json5("listen/endpoints", &list(&[DEFAULT_LISTEN.to_string()]))
            .map_err(zerr)?;
    }
    if !opts.listen.is_empty() {
        cfg.insert_json5("listen/endpoints", &list(&opts.listen))
            .map_err(|e| BusError::Endpoint(format!("--listen {:?}: {e}", opts.listen)))?;
    }
    if !opts.connect.is_empty() {
        cfg.insert_json5("connect/endpoints", &list(&opts.connect))
            .map_err(|e| BusError::Endpoint(format!("--connect {:?}: {e}", opts.connect)))?;
    }
    // Zenoh refuses larger messages before buffering them: no frame of the protocol is larger
    // (a mission's large messages go in parts), so whatever is larger is an attack.
    cfg.insert_json5(
        "transport/link/rx/max_message_size",
        &ZENOH_MAX_MESSAGE.to_string(),
    )
    .map_err(zerr)?;
    if opts.zenoh_config.is_none() {
        cfg.insert_json5(
            "connect/retry",
            "{period_init_ms: 20, period_max_ms: 200, period_increase_factor: 2}",
        )
        .map_err(zerr)?;
    }
    Ok(cfg)
}

/// The endpoints a process was given, as a join timeout names them.
fn reach(opts: &NetOptions) -> String {
    let list = |v: &[String]| {
        if v.is_empty() {
            "none given".to_string()
        } else {
            v.join(", ")
        }
    };
    let listen = if opts.listen.is_empty() && opts.zenoh_config.is_none() {
        format!("{DEFAULT_LISTEN} (the default: this machine only)")
    } else {
        list(&opts.listen)
    };
    let mut s = format!(
        "listening on {listen}; connecting to {}",
        list(&opts.connect)
    );
    if let Some(p) = &opts.zenoh_config {
        s.push_str(&format!("; with the Zenoh configuration {}", p.display()));
    }
    s
}

fn serde_json_list(v: &[String]) -> String {
    let items: Vec<String> = v.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", items.join(","))
}

impl Bus {
    /// Opens the session for `role` in `opts.mission`.
    pub async fn open(opts: &NetOptions, role: Role) -> Result<Bus, BusError> {
        let keys = Keys::new(&opts.mission)?;
        let cfg = zenoh_config(opts)?;
        let session = zenoh::open(cfg)
            .await
            .map_err(|e| BusError::Open(e.to_string()))?;
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        let instance =
            planner_core::SplitMix64::new(nanos ^ ((std::process::id() as u64) << 40)).next_u64();
        Ok(Bus {
            session,
            keys,
            mission: opts.mission.clone(),
            role,
            instance,
            reach: reach(opts),
            rejects: Arc::new(Mutex::new(RejectCounts::default())),
            keep: Mutex::new(Vec::new()),
            keep_live: Mutex::new(Vec::new()),
        })
    }

    /// A typed publisher on `key`.
    pub async fn publisher(&self, key: String) -> Result<Pub, BusError> {
        let publisher = self
            .session
            .declare_publisher(key)
            .congestion_control(CongestionControl::Block)
            .priority(Priority::RealTime)
            .express(true)
            .await
            .map_err(zerr)?;
        Ok(Pub {
            publisher,
            seq: 0,
            mission: self.mission.clone(),
            role: self.role,
            instance: self.instance,
        })
    }

    /// Decoded frames from `sender` on `key`; anything else is counted and dropped. Which of
    /// them count is the receiver's to say ([`Inlet::recv`]).
    pub async fn subscribe<T>(&self, key: String, sender: Role) -> Result<Inlet<T>, BusError>
    where
        T: DeserializeOwned + Send + 'static,
    {
        let (tx, rx) = mpsc::unbounded_channel();
        let mission = self.mission.clone();
        let rejects = self.rejects.clone();
        let key_name = key.clone();
        let parts = Mutex::new(codec::Reassembly::default());
        let sub = self
            .session
            .declare_subscriber(key.clone())
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                let whole = codec::decode_part(&bytes, &mission, sender)
                    .and_then(|(h, body)| parts.lock().expect("not poisoned").push(h, body));
                let decoded = match whole {
                    Ok(Some((h, body))) => codec::decode_body::<T>(&body).map(|b| Some((h, b))),
                    Ok(None) => Ok(None),
                    Err(r) => Err(r),
                };
                match decoded {
                    Ok(Some(frame)) => {
                        let _ = tx.send(frame);
                    }
                    Ok(None) => {}
                    Err(r) => reject(&rejects, &key_name, &r),
                }
            })
            .await
            .map_err(zerr)?;
        self.keep.lock().expect("not poisoned").push(sub);
        Ok(Inlet {
            rx,
            inbox: Inbox::default(),
            rejects: self.rejects.clone(),
            key,
        })
    }

    /// Declares this process alive (`alive/<role>`), for as long as the bus lives.
    pub async fn announce(&self) -> Result<(), BusError> {
        let token = self
            .session
            .liveliness()
            .declare_token(self.keys.alive(self.role, self.instance))
            .await
            .map_err(zerr)?;
        self.keep_live.lock().expect("not poisoned").push(token);
        Ok(())
    }

    /// Arrivals (including those already alive) and losses of the mission's processes.
    pub async fn watch_peers(&self) -> Result<mpsc::UnboundedReceiver<PeerEvent>, BusError> {
        let (tx, rx) = mpsc::unbounded_channel();
        let sub = self
            .session
            .liveliness()
            .declare_subscriber(self.keys.alive_all())
            .history(true)
            .callback(move |sample| {
                let mut parts = sample.key_expr().as_str().rsplit('/');
                let Some(instance) = parts.next().and_then(|i| u64::from_str_radix(i, 16).ok())
                else {
                    return;
                };
                let role = match parts.next() {
                    Some("world") => Role::World,
                    Some("uav") => Role::Uav,
                    Some("ugv") => Role::Ugv,
                    _ => return,
                };
                let ev = match sample.kind() {
                    SampleKind::Put => PeerEvent::Alive(role, instance),
                    SampleKind::Delete => PeerEvent::Lost(role, instance),
                };
                let _ = tx.send(ev);
            })
            .await
            .map_err(zerr)?;
        self.keep.lock().expect("not poisoned").push(sub);
        Ok(rx)
    }

    /// A publisher for observers (telemetry): congestion control Drop, so a slow or absent
    /// subscriber can never stall the mission; `encoding` names the payload's format.
    pub async fn observer_publisher(
        &self,
        key: String,
        encoding: Encoding,
    ) -> Result<ObserverPub, BusError> {
        let publisher = self
            .session
            .declare_publisher(key)
            .congestion_control(CongestionControl::Drop)
            .priority(Priority::DataLow)
            .encoding(encoding)
            .await
            .map_err(zerr)?;
        let watched = Arc::new(AtomicBool::new(false));
        let w = watched.clone();
        // In the background: it lives as long as the publisher, and is undeclared with it (a
        // handle dropped after the publisher would report a missing listener at every exit).
        publisher
            .matching_listener()
            .callback(move |m| w.store(m.matching(), Ordering::Relaxed))
            .background()
            .await
            .map_err(zerr)?;
        Ok(ObserverPub { publisher, watched })
    }

    /// Frames rejected so far, by reason.
    pub fn rejects(&self) -> RejectCounts {
        *self.rejects.lock().expect("not poisoned")
    }

    /// Closes the session (queued data may be discarded: acknowledge what matters first). A
    /// close that takes over a second is abandoned: the process is about to exit anyway.
    pub async fn close(self) {
        drop(self.keep);
        drop(self.keep_live);
        let _ = tokio::time::timeout(std::time::Duration::from_secs(1), self.session.close()).await;
    }
}

/// Counts a rejected frame; logs the first few of each kind, then every thousandth.
fn reject(counts: &Mutex<RejectCounts>, key: &str, r: &Reject) {
    let mut c = counts.lock().expect("not poisoned");
    c.count(r);
    let n = c.total();
    if n <= 5 || n % 1000 == 0 {
        tracing::warn!(key, total_rejected = n, "dropped a frame: {r}");
    }
}

/// The payload encoding of telemetry.
pub const JSON: Encoding = Encoding::APPLICATION_JSON;

/// A publisher for anyone who watches: plain bytes (no frame header: observers are any Zenoh
/// client), never blocking the mission.
pub struct ObserverPub {
    publisher: zenoh::pubsub::Publisher<'static>,
    watched: Arc<AtomicBool>,
}

impl ObserverPub {
    /// Whether some subscriber matches (nothing need be built otherwise).
    pub fn watched(&self) -> bool {
        self.watched.load(Ordering::Relaxed)
    }

    /// Publishes `payload`; a failure loses it for observers only.
    pub async fn put(&self, payload: String) {
        let _ = self.publisher.put(payload).await;
    }
}

/// A key's decoded frames, taken only from the process bound to the sender's role and each
/// sequence number once ([`crate::admit::Inbox`]); the rest is counted and dropped.
pub struct Inlet<T> {
    rx: mpsc::UnboundedReceiver<(Header, T)>,
    inbox: Inbox,
    rejects: Arc<Mutex<RejectCounts>>,
    key: String,
}

impl<T> Inlet<T> {
    /// The next frame from the process `bound` to the sender's role (`None`: the bus is gone).
    /// Cancel-safe: a frame is taken and judged without an await between.
    pub async fn recv(&mut self, bound: Option<u64>) -> Option<(Header, T)> {
        self.next(|inbox, h| inbox.admit(h, bound)).await
    }

    /// The next frame from any process, each one's numbers once (a key anyone may ask on).
    pub async fn recv_any(&mut self) -> Option<(Header, T)> {
        self.next(Inbox::admit_any).await
    }

    async fn next(
        &mut self,
        admit: impl Fn(&mut Inbox, &Header) -> Result<(), Reject>,
    ) -> Option<(Header, T)> {
        loop {
            let (h, m) = self.rx.recv().await?;
            match admit(&mut self.inbox, &h) {
                Ok(()) => return Some((h, m)),
                Err(r) => reject(&self.rejects, &self.key, &r),
            }
        }
    }
}

/// A typed publisher with its own sequence numbers.
pub struct Pub {
    publisher: zenoh::pubsub::Publisher<'static>,
    seq: u64,
    mission: String,
    role: Role,
    instance: u64,
}

impl Pub {
    /// Publishes `body` stamped with `tick` and `sim_time` (s).
    pub async fn send<T: Serialize>(
        &mut self,
        tick: u64,
        sim_time: f64,
        body: &T,
    ) -> Result<(), BusError> {
        self.seq += 1;
        let header = Header {
            version: PROTOCOL_VERSION,
            mission: self.mission.clone(),
            sender: self.role,
            instance: self.instance,
            seq: self.seq,
            tick,
            sim_time,
            part: None,
        };
        for frame in codec::encode_frames(&header, body) {
            self.publisher.put(frame).await.map_err(zerr)?;
        }
        Ok(())
    }

    /// Frames published so far.
    pub fn sent(&self) -> u64 {
        self.seq
    }

    /// Whether a subscriber is matched (messages sent before are lost).
    pub async fn matched(&self) -> bool {
        self.publisher
            .matching_status()
            .await
            .map(|m| m.matching())
            .unwrap_or(false)
    }
}
