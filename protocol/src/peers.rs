//! Which process holds each role, from the liveliness tokens the processes announce: a pure
//! state machine fed token events with the time they were seen, polled for when a vanished
//! token turns into a loss. The shells wrap it around their transport's token stream.

use crate::role::Role;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// A process appearing or disappearing (its liveliness token): its role and instance number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeerEvent {
    Alive(Role, u64),
    Lost(Role, u64),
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

/// How long a token may be gone before its process counts as lost. Well under the 2 s within
/// which the agents must notice a dead world.
pub const LOSS_GRACE: Duration = Duration::from_millis(400);

/// Binds each role to the first process seen holding it; later claimants are duplicates and
/// their comings and goings change nothing.
#[derive(Debug, Clone)]
pub struct Peers {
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
    queued: VecDeque<PeerChange>,
}

impl Peers {
    pub fn new(me: Role, instance: u64) -> Self {
        Self {
            me: (me, instance),
            bound: [None; 3],
            vanished: [None; 3],
            others: Default::default(),
            queued: Default::default(),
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

    /// A token event seen at `now`: the change it makes, if any.
    pub fn apply(&mut self, ev: PeerEvent, now: Instant) -> Option<PeerChange> {
        match ev {
            PeerEvent::Alive(r, i) if (r, i) == self.me => None,
            PeerEvent::Alive(r, _) if r == self.me.0 => Some(PeerChange::Duplicate(r)),
            PeerEvent::Alive(r, i) => match self.bound[r.index()] {
                None => {
                    self.bound[r.index()] = Some(i);
                    Some(PeerChange::Joined(r))
                }
                Some(b) if b == i => {
                    self.vanished[r.index()] = None;
                    None
                }
                Some(_) => {
                    if !self.others[r.index()].contains(&i) {
                        self.others[r.index()].push(i);
                    }
                    Some(PeerChange::Duplicate(r))
                }
            },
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

    /// A change decided earlier and not yet handed out (a takeover after a loss).
    pub fn poll_queued(&mut self) -> Option<PeerChange> {
        self.queued.pop_front()
    }

    /// When the earliest vanished token turns into a loss, if any has vanished.
    pub fn poll_timeout(&self) -> Option<Instant> {
        self.vanished
            .iter()
            .flatten()
            .map(|&t| t + LOSS_GRACE)
            .min()
    }

    /// Time has reached `now`: the first vanished token past its grace is a loss (a waiting
    /// claimant then takes over, handed out by [`Peers::poll_queued`]).
    pub fn handle_timeout(&mut self, now: Instant) -> Option<PeerChange> {
        let role = Role::ALL
            .into_iter()
            .filter(|r| self.vanished[r.index()].is_some_and(|t| t + LOSS_GRACE <= now))
            .min_by_key(|r| self.vanished[r.index()])?;
        let i = role.index();
        self.vanished[i] = None;
        self.bound[i] = None;
        if !self.others[i].is_empty() {
            self.bound[i] = Some(self.others[i].remove(0));
            self.queued.push_back(PeerChange::Joined(role));
        }
        Some(PeerChange::Lost(role))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_claimant_is_bound_and_later_ones_are_duplicates() {
        let now = Instant::now();
        let mut p = Peers::new(Role::Uav, 1);
        assert_eq!(p.apply(PeerEvent::Alive(Role::Uav, 1), now), None, "itself");
        assert_eq!(
            p.apply(PeerEvent::Alive(Role::Ugv, 7), now),
            Some(PeerChange::Joined(Role::Ugv))
        );
        assert_eq!(p.apply(PeerEvent::Alive(Role::Ugv, 7), now), None);
        assert_eq!(
            p.apply(PeerEvent::Alive(Role::Ugv, 8), now),
            Some(PeerChange::Duplicate(Role::Ugv))
        );
        assert_eq!(
            p.apply(PeerEvent::Alive(Role::Uav, 2), now),
            Some(PeerChange::Duplicate(Role::Uav)),
            "another claimant of its own role"
        );
        // The duplicate leaving changes nothing.
        assert_eq!(p.apply(PeerEvent::Lost(Role::Ugv, 8), now), None);
        assert_eq!(p.bound[Role::Ugv.index()], Some(7));
    }

    #[test]
    fn a_flap_is_not_a_loss_and_a_waiting_claimant_takes_over() {
        let t0 = Instant::now();
        let mut p = Peers::new(Role::Uav, 1);
        assert_eq!(
            p.apply(PeerEvent::Alive(Role::Ugv, 7), t0),
            Some(PeerChange::Joined(Role::Ugv))
        );
        // Gone and back within the grace: nothing happened.
        assert_eq!(p.apply(PeerEvent::Lost(Role::Ugv, 7), t0), None);
        assert_eq!(p.poll_timeout(), Some(t0 + LOSS_GRACE));
        assert_eq!(p.apply(PeerEvent::Alive(Role::Ugv, 7), t0), None);
        assert_eq!(p.poll_timeout(), None);
        // A restarted UGV announces itself before the old one's loss is confirmed.
        assert_eq!(
            p.apply(PeerEvent::Alive(Role::Ugv, 9), t0),
            Some(PeerChange::Duplicate(Role::Ugv))
        );
        assert_eq!(p.apply(PeerEvent::Lost(Role::Ugv, 7), t0), None);
        assert_eq!(
            p.handle_timeout(t0 + LOSS_GRACE / 2),
            None,
            "within the grace"
        );
        assert_eq!(
            p.handle_timeout(t0 + LOSS_GRACE),
            Some(PeerChange::Lost(Role::Ugv))
        );
        assert_eq!(p.poll_queued(), Some(PeerChange::Joined(Role::Ugv)));
        assert_eq!(p.bound[Role::Ugv.index()], Some(9));
    }
}
