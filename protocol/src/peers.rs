//! Which process holds each role: a pure state machine fed the liveliness tokens the processes
//! announce (with the time they were seen) and told which process spoke for a role, polled for
//! when a vanished token turns into a loss. The shells wrap it around their transport.
//!
//! A token alone never holds a role: anyone on the network can declare one. A role is bound to
//! a process that speaks the protocol — at the world, an agent whose `Join` comes with a live
//! token ([`Peers::claim`]); at an agent, the world that sent the spec naming it, and the peer
//! that spec names ([`Peers::bind`]). The token then tells when that process is gone.

use crate::role::Role;
use std::time::{Duration, Instant};

/// A process appearing or disappearing (its liveliness token): its role and instance number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeerEvent {
    Alive(Role, u64),
    Lost(Role, u64),
}

/// What changed about who holds a role.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeerChange {
    /// A process took up a role nobody held (first, or after a loss).
    Joined(Role),
    /// The process holding a role is gone.
    Lost(Role),
    /// A token of another process for a role that is held (a restart on its way, a duplicate
    /// that will be refused, or a stray token): it changes nothing.
    Duplicate(Role),
}

/// The answer to a process asking for a role ([`Peers::claim`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Claim {
    /// The role is now this process's.
    Joined,
    /// It already was (a re-sent join).
    Again,
    /// Another live process holds it: this one must not start.
    Taken,
    /// Not yet: its token has not been seen, or the holder's has vanished and its loss is not
    /// yet confirmed. The process asks again.
    Pending,
}

/// How long a token may be gone before its process counts as lost. Well under the 2 s within
/// which the agents must notice a dead world.
pub const LOSS_GRACE: Duration = Duration::from_millis(400);

/// Live tokens of unbound processes remembered per role; the oldest is forgotten beyond this
/// (a flood of tokens cannot grow memory).
pub const MAX_CLAIMANTS: usize = 64;

#[derive(Debug, Clone)]
pub struct Peers {
    me: (Role, u64),
    bound: [Option<u64>; 3],
    /// A bound process's token vanished at this moment; it is lost unless it is back within
    /// [`LOSS_GRACE`] (a link between two live processes can flap, e.g. when two connections
    /// between the same pair are folded into one).
    vanished: [Option<Instant>; 3],
    /// Live tokens of processes not bound, per role, oldest first.
    others: [Vec<u64>; 3],
}

impl Peers {
    pub fn new(me: Role, instance: u64) -> Self {
        Self {
            me: (me, instance),
            bound: [None; 3],
            vanished: [None; 3],
            others: Default::default(),
        }
    }

    /// This process's role.
    pub fn role(&self) -> Role {
        self.me.0
    }

    /// Whether some process holds `r`.
    pub fn has(&self, r: Role) -> bool {
        self.bound[r.index()].is_some()
    }

    /// The instance holding `r`, if any.
    pub fn bound(&self, r: Role) -> Option<u64> {
        self.bound[r.index()]
    }

    /// Whether any token of `r` but this process's own is live (held or not).
    pub fn seen(&self, r: Role) -> bool {
        self.has(r) || !self.others[r.index()].is_empty()
    }

    /// A token event seen at `now`: the change it makes, if any.
    pub fn apply(&mut self, ev: PeerEvent, now: Instant) -> Option<PeerChange> {
        match ev {
            PeerEvent::Alive(r, i) if (r, i) == self.me => None,
            PeerEvent::Alive(r, i) if self.bound[r.index()] == Some(i) => {
                self.vanished[r.index()] = None;
                None
            }
            PeerEvent::Alive(r, i) => {
                let others = &mut self.others[r.index()];
                if !others.contains(&i) {
                    if others.len() == MAX_CLAIMANTS {
                        others.remove(0);
                    }
                    others.push(i);
                }
                (self.has(r) || r == self.me.0).then_some(PeerChange::Duplicate(r))
            }
            PeerEvent::Lost(r, i) if self.bound[r.index()] == Some(i) => {
                self.vanished[r.index()].get_or_insert(now);
                None
            }
            PeerEvent::Lost(r, i) => {
                self.others[r.index()].retain(|&x| x != i);
                None
            }
        }
    }

    /// Process `i` asked for role `r` (the world's side): bound if nobody holds it and its
    /// token is live.
    pub fn claim(&mut self, r: Role, i: u64) -> Claim {
        let live = self.others[r.index()].contains(&i);
        match self.bound[r.index()] {
            Some(b) if b == i => Claim::Again,
            Some(_) if self.vanished[r.index()].is_some() => Claim::Pending,
            Some(_) if live => Claim::Taken,
            Some(_) => Claim::Pending,
            None if live => {
                self.bind(r, i);
                Claim::Joined
            }
            None => Claim::Pending,
        }
    }

    /// Binds `r` to `i` on the word of a process that holds authority over it (an agent's side:
    /// the spec). Returns `Joined` when the holder changed.
    pub fn bind(&mut self, r: Role, i: u64) -> Option<PeerChange> {
        let k = r.index();
        if self.bound[k] == Some(i) {
            return None;
        }
        self.bound[k] = Some(i);
        self.vanished[k] = None;
        self.others[k].retain(|&x| x != i);
        Some(PeerChange::Joined(r))
    }

    /// When the earliest vanished token turns into a loss, if any has vanished.
    pub fn poll_timeout(&self) -> Option<Instant> {
        self.vanished
            .iter()
            .flatten()
            .map(|&t| t + LOSS_GRACE)
            .min()
    }

    /// Time has reached `now`: the first vanished token past its grace is a loss.
    pub fn handle_timeout(&mut self, now: Instant) -> Option<PeerChange> {
        let role = Role::ALL
            .into_iter()
            .filter(|r| self.vanished[r.index()].is_some_and(|t| t + LOSS_GRACE <= now))
            .min_by_key(|r| self.vanished[r.index()])?;
        let i = role.index();
        self.vanished[i] = None;
        self.bound[i] = None;
        Some(PeerChange::Lost(role))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_alone_holds_nothing() {
        let now = Instant::now();
        let mut w = Peers::new(Role::World, 1);
        assert_eq!(w.apply(PeerEvent::Alive(Role::Uav, 66), now), None);
        assert!(!w.has(Role::Uav) && w.seen(Role::Uav));
        // The process that speaks, with a live token, gets the role.
        assert_eq!(w.claim(Role::Uav, 7), Claim::Pending, "no token seen yet");
        assert_eq!(w.apply(PeerEvent::Alive(Role::Uav, 7), now), None);
        assert_eq!(w.claim(Role::Uav, 7), Claim::Joined);
        assert_eq!(w.bound(Role::Uav), Some(7));
        assert_eq!(w.claim(Role::Uav, 7), Claim::Again);
        // Another live claimant is refused; a mute token's coming and going changes nothing.
        assert_eq!(
            w.apply(PeerEvent::Alive(Role::Uav, 8), now),
            Some(PeerChange::Duplicate(Role::Uav))
        );
        assert_eq!(w.claim(Role::Uav, 8), Claim::Taken);
        assert_eq!(w.apply(PeerEvent::Lost(Role::Uav, 66), now), None);
        assert_eq!(w.bound(Role::Uav), Some(7));
    }

    #[test]
    fn a_flap_is_not_a_loss_and_a_restart_joins_after_the_loss() {
        let t0 = Instant::now();
        let mut p = Peers::new(Role::World, 1);
        p.apply(PeerEvent::Alive(Role::Ugv, 7), t0);
        assert_eq!(p.claim(Role::Ugv, 7), Claim::Joined);
        // Gone and back within the grace: nothing happened.
        assert_eq!(p.apply(PeerEvent::Lost(Role::Ugv, 7), t0), None);
        assert_eq!(p.poll_timeout(), Some(t0 + LOSS_GRACE));
        assert_eq!(p.apply(PeerEvent::Alive(Role::Ugv, 7), t0), None);
        assert_eq!(p.poll_timeout(), None);
        // A restarted UGV asks before the old one's loss is confirmed: it waits, then joins.
        p.apply(PeerEvent::Alive(Role::Ugv, 9), t0);
        assert_eq!(p.apply(PeerEvent::Lost(Role::Ugv, 7), t0), None);
        assert_eq!(p.claim(Role::Ugv, 9), Claim::Pending);
        assert_eq!(
            p.handle_timeout(t0 + LOSS_GRACE / 2),
            None,
            "within the grace"
        );
        assert_eq!(
            p.handle_timeout(t0 + LOSS_GRACE),
            Some(PeerChange::Lost(Role::Ugv))
        );
        assert_eq!(p.claim(Role::Ugv, 9), Claim::Joined);
    }

    #[test]
    fn an_agent_binds_what_the_spec_names_and_tokens_are_bounded() {
        let now = Instant::now();
        let mut a = Peers::new(Role::Uav, 1);
        assert_eq!(
            a.apply(PeerEvent::Alive(Role::Uav, 2), now),
            Some(PeerChange::Duplicate(Role::Uav)),
            "another claimant of its own role is reported, and decides nothing"
        );
        for i in 100..100 + 2 * MAX_CLAIMANTS as u64 {
            a.apply(PeerEvent::Alive(Role::World, i), now);
        }
        assert_eq!(a.others[Role::World.index()].len(), MAX_CLAIMANTS);
        assert_eq!(
            a.bind(Role::World, 5),
            Some(PeerChange::Joined(Role::World))
        );
        assert_eq!(a.bind(Role::World, 5), None);
        assert_eq!(a.bind(Role::Ugv, 7), Some(PeerChange::Joined(Role::Ugv)));
        assert_eq!(
            a.bind(Role::Ugv, 9),
            Some(PeerChange::Joined(Role::Ugv)),
            "a restart"
        );
        assert_eq!(
            a.apply(PeerEvent::Lost(Role::Ugv, 7), now),
            None,
            "the old one"
        );
        assert_eq!(a.poll_timeout(), None);
    }
}
