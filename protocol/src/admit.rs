//! Which decoded frames may change a mission: only those of the process bound to the sender's
//! role (its `instance`), and each of its sequence numbers on a key once, in order. So a frame
//! captured and played back, or one left over from another run of the same mission id, is
//! counted (`replay`, `instance`) and dropped instead of acted on.
//!
//! This is no authentication: on plain TCP anyone who reads the traffic can forge a frame with
//! the right instance and a fresh number (docs/security.md). It stops replays and strays; mutual
//! TLS with access control stops forgers.

use crate::codec::{Header, Reject};

/// One key's frames from one role, as the receiver takes them.
#[derive(Debug, Clone, Default)]
pub struct Inbox {
    /// The last frame taken: its sender's instance and its sequence number.
    last: Option<(u64, u64)>,
}

impl Inbox {
    /// Whether the frame with `h` may be acted on, given the instance bound to its sender's
    /// role (`None`: nobody holds it yet, so nothing is taken). A new instance on the key (a
    /// restarted process, once bound) starts its numbers afresh.
    pub fn admit(&mut self, h: &Header, bound: Option<u64>) -> Result<(), Reject> {
        if bound != Some(h.instance) {
            return Err(Reject::Instance {
                got: h.instance,
                bound,
            });
        }
        self.admit_any(h)
    }

    /// As [`Inbox::admit`] for a key any process may speak on (a join): only the numbers are
    /// checked, per instance.
    pub fn admit_any(&mut self, h: &Header) -> Result<(), Reject> {
        if let Some((i, last)) = self.last
            && i == h.instance
            && h.seq <= last
        {
            return Err(Reject::Replay { seq: h.seq, last });
        }
        self.last = Some((h.instance, h.seq));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Role;
    use crate::codec::PROTOCOL_VERSION;

    fn h(instance: u64, seq: u64) -> Header {
        Header {
            version: PROTOCOL_VERSION,
            mission: "m".into(),
            sender: Role::Ugv,
            instance,
            seq,
            tick: 0,
            sim_time: 0.0,
            part: None,
        }
    }

    #[test]
    fn each_number_once_and_only_from_the_bound_process() {
        let mut inbox = Inbox::default();
        assert_eq!(inbox.admit(&h(7, 1), Some(7)), Ok(()));
        assert_eq!(inbox.admit(&h(7, 2), Some(7)), Ok(()));
        assert_eq!(
            inbox.admit(&h(7, 2), Some(7)),
            Err(Reject::Replay { seq: 2, last: 2 })
        );
        assert_eq!(
            inbox.admit(&h(7, 1), Some(7)),
            Err(Reject::Replay { seq: 1, last: 2 })
        );
        // A gap (a frame lost on the way) is no replay.
        assert_eq!(inbox.admit(&h(7, 5), Some(7)), Ok(()));
        assert_eq!(
            inbox.admit(&h(8, 9), Some(7)),
            Err(Reject::Instance {
                got: 8,
                bound: Some(7)
            })
        );
        assert!(matches!(
            inbox.admit(&h(7, 6), None),
            Err(Reject::Instance { bound: None, .. })
        ));
        // The role passes to a restarted process: its numbers start again from 1.
        assert_eq!(inbox.admit(&h(9, 1), Some(9)), Ok(()));
        assert!(
            inbox.admit(&h(7, 6), Some(9)).is_err(),
            "the old one is out"
        );
    }

    #[test]
    fn an_open_key_checks_numbers_per_process() {
        let mut inbox = Inbox::default();
        assert_eq!(inbox.admit_any(&h(1, 3)), Ok(()));
        assert!(inbox.admit_any(&h(1, 3)).is_err());
        assert_eq!(inbox.admit_any(&h(2, 1)), Ok(()));
    }
}
