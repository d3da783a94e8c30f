//! The wire codec: the only place that knows how messages become bytes (bincode 2, through its
//! serde support), so it can be swapped without touching anything else.
//!
//! A frame is a [`Header`] followed by the body. The header is decoded first, so a frame from
//! another protocol version or another mission is told apart from garbage and rejected for that
//! reason, without trusting its body. Decoding is bounded ([`MAX_FRAME`]): bytes off the network
//! cannot make it allocate without limit.
//!
//! A message whose body is over [`PART_BYTES`] (a plan over a huge area, the spec of tens of
//! thousands of targets) goes as several frames, its parts, each with the message's header and
//! its place (`part`); a [`Reassembly`] per key puts them back together, holding at most one
//! message of at most [`MAX_MESSAGE`] bytes. So every frame on the wire stays under the limit,
//! and the mission's own messages always arrive.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::Role;

/// Bumped whenever the bytes of any message change meaning.
pub const PROTOCOL_VERSION: u16 = 6;

/// Largest frame accepted, bytes. A tick's messages are tens of bytes; plans are the largest.
pub const MAX_FRAME: usize = 1 << 20;

/// Largest body sent in one frame, bytes: larger bodies are split into parts of this size.
pub const PART_BYTES: usize = 512 << 10;

/// Largest message put back together from parts, bytes (128 parts).
pub const MAX_MESSAGE: usize = 64 << 20;

/// Where a frame's body sits in a message sent in parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Part {
    /// From 0.
    pub index: u32,
    pub count: u32,
}

/// What precedes every body on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub version: u16,
    pub mission: String,
    pub sender: Role,
    /// The sending process, a random number drawn at its start (its liveliness token's): frames
    /// are accepted only from the process bound to the role ([`crate::admit`]).
    pub instance: u64,
    /// Per sender and key, counting from 1: a receiver takes each number once, in order.
    pub seq: u64,
    /// The tick the sender was in.
    pub tick: u64,
    /// s, the sim time the sender stamped.
    pub sim_time: f64,
    /// `Some` when the message goes in parts (every part carries the same header but this).
    pub part: Option<Part>,
}

/// Why a frame was dropped. Each is counted (see [`RejectCounts`]), never fatal.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Reject {
    #[error("frame of {0} bytes is over the {MAX_FRAME}-byte limit")]
    Oversized(usize),
    #[error("undecodable frame: {0}")]
    Garbage(String),
    #[error("protocol version {got}, expected {PROTOCOL_VERSION}")]
    Version { got: u16 },
    #[error("frame for mission {got:?}, this is mission {expected:?}")]
    Mission { got: String, expected: String },
    #[error("frame from {got:?}, only {expected:?} sends on this key")]
    Role { got: Role, expected: Role },
    #[error("frame {seq} on this key again (the last taken was {last}): a replay")]
    Replay { seq: u64, last: u64 },
    #[error("frame from process {got:x}, not the one that holds the role ({})", bound_name(.bound))]
    Instance { got: u64, bound: Option<u64> },
}

fn bound_name(b: &Option<u64>) -> String {
    match b {
        Some(i) => format!("{i:x}"),
        None => "none yet".into(),
    }
}

/// Rejected frames by reason: the summary's `rejected` object.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RejectCounts {
    pub oversized: u64,
    pub garbage: u64,
    pub version: u64,
    pub mission: u64,
    pub role: u64,
    /// A sequence number seen before on its key from the same process.
    #[serde(default)]
    pub replay: u64,
    /// A frame from a process that does not hold the sender's role in this mission.
    #[serde(default)]
    pub instance: u64,
}

impl RejectCounts {
    pub fn count(&mut self, r: &Reject) {
        match r {
            Reject::Oversized(_) => self.oversized += 1,
            Reject::Garbage(_) => self.garbage += 1,
            Reject::Version { .. } => self.version += 1,
            Reject::Mission { .. } => self.mission += 1,
            Reject::Role { .. } => self.role += 1,
            Reject::Replay { .. } => self.replay += 1,
            Reject::Instance { .. } => self.instance += 1,
        }
    }

    pub fn total(&self) -> u64 {
        self.oversized
            + self.garbage
            + self.version
            + self.mission
            + self.role
            + self.replay
            + self.instance
    }

    /// Adds another process's counts.
    pub fn add(&mut self, o: &RejectCounts) {
        self.oversized += o.oversized;
        self.garbage += o.garbage;
        self.version += o.version;
        self.mission += o.mission;
        self.role += o.role;
        self.replay += o.replay;
        self.instance += o.instance;
    }
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_FRAME>()
}

fn message_config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_MESSAGE>()
}

/// Encodes `header` then `body` as one frame.
pub fn encode<T: Serialize>(header: &Header, body: &T) -> Vec<u8> {
    let b = bincode::serde::encode_to_vec(body, message_config())
        .expect("protocol messages always encode");
    frame(header, &b)
}

fn frame(header: &Header, body: &[u8]) -> Vec<u8> {
    let mut out = bincode::serde::encode_to_vec(header, config()).expect("a header always encodes");
    out.extend_from_slice(body);
    out
}

/// Encodes a message as the frames that carry it: one, or its parts when the body is over
/// [`PART_BYTES`].
pub fn encode_frames<T: Serialize>(header: &Header, body: &T) -> Vec<Vec<u8>> {
    let b = bincode::serde::encode_to_vec(body, message_config())
        .expect("protocol messages always encode");
    if b.len() <= PART_BYTES {
        return vec![frame(header, &b)];
    }
    let count = b.len().div_ceil(PART_BYTES) as u32;
    b.chunks(PART_BYTES)
        .enumerate()
        .map(|(i, chunk)| {
            let part = Some(Part {
                index: i as u32,
                count,
            });
            frame(
                &Header {
                    part,
                    ..header.clone()
                },
                chunk,
            )
        })
        .collect()
}

/// Decodes a frame for `mission` whose key only `sender` may publish on (a part of a larger
/// message is [`Reassembly`]'s to put together: use [`decode_part`] for keys that carry them).
pub fn decode<T: DeserializeOwned>(
    bytes: &[u8],
    mission: &str,
    sender: Role,
) -> Result<(Header, T), Reject> {
    let (header, body) = decode_part(bytes, mission, sender)?;
    if header.part.is_some() {
        return Err(Reject::Garbage(
            "a part of a message where whole ones are expected".into(),
        ));
    }
    Ok((header, decode_body(body)?))
}

/// A message's body, from its bytes (one frame's, or its parts' put together).
pub fn decode_body<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, Reject> {
    // bincode's limit bounds what decoding may claim in memory (a segment's in-memory size is
    // several times its bytes), so a message is allowed MAX_MESSAGE whatever its length.
    let (body, used): (T, usize) = bincode::serde::decode_from_slice(bytes, message_config())
        .map_err(|e| Reject::Garbage(e.to_string()))?;
    if used != bytes.len() {
        return Err(Reject::Garbage(format!(
            "{} trailing bytes",
            bytes.len() - used
        )));
    }
    Ok(body)
}

/// Checks a frame's header (version, mission, sender) and returns it with the body's bytes.
pub fn decode_part<'a>(
    bytes: &'a [u8],
    mission: &str,
    sender: Role,
) -> Result<(Header, &'a [u8]), Reject> {
    if bytes.len() > MAX_FRAME {
        return Err(Reject::Oversized(bytes.len()));
    }
    let (header, used): (Header, usize) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| Reject::Garbage(e.to_string()))?;
    if header.version != PROTOCOL_VERSION {
        return Err(Reject::Version {
            got: header.version,
        });
    }
    if header.mission != mission {
        return Err(Reject::Mission {
            got: header.mission,
            expected: mission.to_string(),
        });
    }
    if header.sender != sender {
        return Err(Reject::Role {
            got: header.sender,
            expected: sender,
        });
    }
    Ok((header, &bytes[used..]))
}

/// Puts the parts of one key's messages back together: at most one message in progress (the
/// first part of another one replaces it), parts in order (Zenoh delivers one publisher's frames
/// in order; a part that does not continue the open message is dropped), at most
/// [`MAX_MESSAGE`] bytes.
#[derive(Debug, Default)]
pub struct Reassembly {
    /// The message in progress: its header (`part` cleared), the next index, its bytes so far.
    open: Option<(Header, u32, Vec<u8>)>,
}

impl Reassembly {
    /// A frame's header and body: the whole message when this completes one (or was one).
    pub fn push(
        &mut self,
        header: Header,
        body: &[u8],
    ) -> Result<Option<(Header, Vec<u8>)>, Reject> {
        let Some(part) = header.part else {
            return Ok(Some((header, body.to_vec())));
        };
        let most = MAX_MESSAGE.div_ceil(PART_BYTES) as u32;
        if part.count < 2
            || part.count > most
            || part.index >= part.count
            || body.len() > PART_BYTES
        {
            self.open = None;
            return Err(Reject::Garbage(format!(
                "part {} of {} ({} bytes) is not a part of a message of at most {MAX_MESSAGE} bytes",
                part.index,
                part.count,
                body.len()
            )));
        }
        let whole = Header {
            part: None,
            ..header
        };
        let continues = self.open.as_ref().is_some_and(|(h, next, _)| {
            (h.instance, h.seq) == (whole.instance, whole.seq) && *next == part.index
        });
        if part.index == 0 {
            self.open = Some((whole, 0, Vec::with_capacity(body.len())));
        } else if !continues {
            // A stray part (lost neighbours, or someone else's) leaves the open message be.
            return Err(Reject::Garbage(format!(
                "part {} of message {} without the parts before it",
                part.index, whole.seq
            )));
        }
        let (h, next, bytes) = self.open.as_mut().expect("opened above");
        bytes.extend_from_slice(body);
        *next += 1;
        if *next < part.count {
            return Ok(None);
        }
        let h = h.clone();
        let bytes = std::mem::take(bytes);
        self.open = None;
        Ok(Some((h, bytes)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::{SiteUpdate, UgvStatus};
    use nalgebra::Point2;
    use planner_core::Pose;
    use proptest::prelude::*;

    fn header(seq: u64) -> Header {
        Header {
            version: PROTOCOL_VERSION,
            mission: "m1".into(),
            sender: Role::Uav,
            instance: 0xabc,
            seq,
            tick: 5,
            sim_time: 1.25,
            part: None,
        }
    }

    #[test]
    fn a_large_message_goes_in_parts_and_comes_back_whole() {
        let body: Vec<u8> = (0..(2 * PART_BYTES + 1000))
            .map(|i| (i % 251) as u8)
            .collect();
        let frames = encode_frames(&header(9), &body);
        assert_eq!(frames.len(), 3);
        assert!(frames.iter().all(|f| f.len() <= MAX_FRAME));
        let mut r = Reassembly::default();
        let mut out = None;
        for f in &frames {
            let (h, b) = decode_part(f, "m1", Role::Uav).unwrap();
            assert!(
                decode::<Vec<u8>>(f, "m1", Role::Uav).is_err(),
                "a part is not a message"
            );
            out = r.push(h, b).unwrap().or(out);
        }
        let (h, bytes) = out.expect("complete after the last part");
        assert_eq!(h, header(9));
        assert_eq!(decode_body::<Vec<u8>>(&bytes).unwrap(), body);
        // A small message stays one frame, byte for byte what `encode` gives.
        assert_eq!(
            encode_frames(&header(1), &7u32),
            vec![encode(&header(1), &7u32)]
        );
    }

    #[test]
    fn parts_out_of_order_or_too_many_are_dropped() {
        let body = vec![1u8; PART_BYTES * 2];
        let frames = encode_frames(&header(3), &body);
        let part = |i: usize| decode_part(&frames[i], "m1", Role::Uav).unwrap();
        let mut r = Reassembly::default();
        let (h, b) = part(1);
        assert!(r.push(h, b).is_err(), "part 1 without part 0");
        // A newer message's first part replaces an unfinished one.
        let (h, b) = part(0);
        assert_eq!(r.push(h, b).unwrap(), None);
        let newer = encode_frames(&header(4), &body);
        let (h, b) = decode_part(&newer[0], "m1", Role::Uav).unwrap();
        assert_eq!(r.push(h, b).unwrap(), None);
        let (h, b) = part(2);
        assert!(r.push(h, b).is_err(), "the older message was dropped");
        // That stray part cost the open message nothing.
        let (h, b) = decode_part(&newer[1], "m1", Role::Uav).unwrap();
        assert_eq!(r.push(h, b).unwrap(), None);
        let (h, b) = decode_part(&newer[2], "m1", Role::Uav).unwrap();
        assert!(
            r.push(h, b).unwrap().is_some(),
            "the newer message completes"
        );
        // A claim of more parts than MAX_MESSAGE allows.
        let huge = Header {
            part: Some(Part {
                index: 0,
                count: 10_000,
            }),
            ..header(5)
        };
        assert!(r.push(huge, &[0u8; 10]).is_err());
    }

    #[test]
    fn round_trip() {
        let site = SiteUpdate {
            seq: 4,
            site: Point2::new(1.5, -2.0),
        };
        let bytes = encode(&header(7), &site);
        let (h, back): (Header, SiteUpdate) = decode(&bytes, "m1", Role::Uav).unwrap();
        assert_eq!(h, header(7));
        assert_eq!(back, site);
        let status = UgvStatus {
            tick: 3,
            pose: Pose::new(Point2::new(1.0, 2.0), 0.5),
            speed: 0.25,
            site_seq: 2,
            goal: Some(Point2::new(3.0, 4.0)),
        };
        let bytes = encode(
            &Header {
                sender: Role::Ugv,
                ..header(1)
            },
            &status,
        );
        assert_eq!(
            decode::<UgvStatus>(&bytes, "m1", Role::Ugv).unwrap().1,
            status
        );
    }

    #[test]
    fn every_tick_message_round_trips() {
        use crate::messages::{UavCommand, UgvObservation};
        use crate::wire::{FromUav, ToUgv};
        use planner_core::online::{PlannerEvent, SiteReason, UavAction};
        let cmd = FromUav {
            command: UavCommand {
                tick: 3,
                action: UavAction::Fly {
                    to: Point2::new(1.0, 2.0),
                },
                events: vec![
                    PlannerEvent::SiteUpdate {
                        segment: 1,
                        site: Point2::new(3.0, 4.0),
                        reason: SiteReason::Backtrack,
                    },
                    PlannerEvent::TargetDeferred {
                        target: 2,
                        from_segment: 1,
                        to_segment: 2,
                    },
                ],
            },
            sent: 5,
        };
        let bytes = encode(&header(3), &cmd);
        assert_eq!(decode::<FromUav>(&bytes, "m1", Role::Uav).unwrap().1, cmd);
        let obs = ToUgv {
            obs: UgvObservation {
                tick: 3,
                pose: Pose::new(Point2::new(1.0, 1.0), 0.2),
                uav_landed: true,
            },
            peer_expected: 2,
        };
        let bytes = encode(
            &Header {
                sender: Role::World,
                ..header(3)
            },
            &obs,
        );
        assert_eq!(decode::<ToUgv>(&bytes, "m1", Role::World).unwrap().1, obs);
    }

    #[test]
    fn rejections_name_their_reason() {
        let site = SiteUpdate {
            seq: 1,
            site: Point2::new(0.0, 0.0),
        };
        let other_version = encode(
            &Header {
                version: 99,
                ..header(1)
            },
            &site,
        );
        assert_eq!(
            decode::<SiteUpdate>(&other_version, "m1", Role::Uav),
            Err(Reject::Version { got: 99 })
        );
        let other_mission = encode(&header(1), &site);
        assert!(matches!(
            decode::<SiteUpdate>(&other_mission, "m2", Role::Uav),
            Err(Reject::Mission { .. })
        ));
        assert!(matches!(
            decode::<SiteUpdate>(&other_mission, "m1", Role::World),
            Err(Reject::Role { .. })
        ));
        assert!(matches!(
            decode::<SiteUpdate>(b"\xff\xff\xff", "m1", Role::Uav),
            Err(Reject::Garbage(_))
        ));
        let big = vec![0u8; MAX_FRAME + 1];
        assert_eq!(
            decode::<SiteUpdate>(&big, "m1", Role::Uav),
            Err(Reject::Oversized(MAX_FRAME + 1))
        );
        let mut trailing = encode(&header(1), &site);
        trailing.push(0);
        assert!(matches!(
            decode::<SiteUpdate>(&trailing, "m1", Role::Uav),
            Err(Reject::Garbage(_))
        ));
        let mut counts = RejectCounts::default();
        counts.count(&Reject::Version { got: 2 });
        counts.count(&Reject::Garbage("x".into()));
        assert_eq!((counts.version, counts.garbage, counts.total()), (1, 1, 2));
    }

    proptest! {
        // Bytes off the network: any input is decoded or rejected, never a panic.
        #[test]
        fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
            let _ = decode::<SiteUpdate>(&bytes, "m1", Role::Uav);
            let _ = decode::<UgvStatus>(&bytes, "m1", Role::Ugv);
        }

        // A valid frame with any byte flipped decodes to something or is rejected, never panics.
        #[test]
        fn corrupted_frames_never_panic(i in 0usize..64, v in any::<u8>()) {
            let site = SiteUpdate { seq: 9, site: Point2::new(3.0, 4.0) };
            let mut bytes = encode(&header(2), &site);
            let k = i % bytes.len();
            bytes[k] = v;
            let _ = decode::<SiteUpdate>(&bytes, "m1", Role::Uav);
        }
    }
}
