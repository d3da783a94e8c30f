//! The wire codec: the only place that knows how messages become bytes (bincode 2, through its
//! serde support), so it can be swapped without touching anything else.
//!
//! A frame is a [`Header`] followed by the body. The header is decoded first, so a frame from
//! another protocol version or another mission is told apart from garbage and rejected for that
//! reason, without trusting its body. Decoding is bounded ([`MAX_FRAME`]): bytes off the network
//! cannot make it allocate without limit.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::Role;

/// Bumped whenever the bytes of any message change meaning.
pub const PROTOCOL_VERSION: u16 = 2;

/// Largest frame accepted, bytes. A tick's messages are tens of bytes; plans are the largest.
pub const MAX_FRAME: usize = 1 << 20;

/// What precedes every body on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub version: u16,
    pub mission: String,
    pub sender: Role,
    /// Per sender and key, counting from 1.
    pub seq: u64,
    /// The tick the sender was in.
    pub tick: u64,
    /// s, the sim time the sender stamped.
    pub sim_time: f64,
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
}

/// Rejected frames by reason: the summary's `rejected` object.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RejectCounts {
    pub oversized: u64,
    pub garbage: u64,
    pub version: u64,
    pub mission: u64,
    pub role: u64,
}

impl RejectCounts {
    pub fn count(&mut self, r: &Reject) {
        match r {
            Reject::Oversized(_) => self.oversized += 1,
            Reject::Garbage(_) => self.garbage += 1,
            Reject::Version { .. } => self.version += 1,
            Reject::Mission { .. } => self.mission += 1,
            Reject::Role { .. } => self.role += 1,
        }
    }

    pub fn total(&self) -> u64 {
        self.oversized + self.garbage + self.version + self.mission + self.role
    }

    /// Adds another process's counts.
    pub fn add(&mut self, o: &RejectCounts) {
        self.oversized += o.oversized;
        self.garbage += o.garbage;
        self.version += o.version;
        self.mission += o.mission;
        self.role += o.role;
    }
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_FRAME>()
}

/// Encodes `header` then `body`.
pub fn encode<T: Serialize>(header: &Header, body: &T) -> Vec<u8> {
    let mut out = bincode::serde::encode_to_vec(header, config()).expect("a header always encodes");
    let b = bincode::serde::encode_to_vec(body, config()).expect("protocol messages always encode");
    out.extend_from_slice(&b);
    out
}

/// Decodes a frame for `mission` whose key only `sender` may publish on.
pub fn decode<T: DeserializeOwned>(
    bytes: &[u8],
    mission: &str,
    sender: Role,
) -> Result<(Header, T), Reject> {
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
    let (body, rest): (T, usize) = bincode::serde::decode_from_slice(&bytes[used..], config())
        .map_err(|e| Reject::Garbage(e.to_string()))?;
    if used + rest != bytes.len() {
        return Err(Reject::Garbage(format!(
            "{} trailing bytes",
            bytes.len() - used - rest
        )));
    }
    Ok((header, body))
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
            seq,
            tick: 5,
            sim_time: 1.25,
        }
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
