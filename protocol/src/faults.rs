//! The fault model: what happens to each message on each link — delivered at some tick,
//! dropped, or delivered twice — as a pure function of (seed, link, sequence number, send tick)
//! and the link's run of consecutive drops so far.
//!
//! It is applied at the receiver, to messages the transport delivered intact, so the in-process
//! engine and the lockstep processes see exactly the same faults and write the same log. The
//! world evaluates the same function on the same numbers to log each injected fault and to know
//! which commands to wait for, so dropped messages never deadlock the lockstep barrier.
//! No clock and no transport here: ticks in, ticks out (docs/faults.md).

use planner_core::{CommsParams, SplitMix64, ticks_covering};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A directed link between two of the three processes.
/// s: the longest delay or outage end a fault profile may name (about 31 years): beyond it,
/// tick counts stop being meaningful, and a typo (1e18) is refused instead of wrapping round.
pub const MAX_FAULT_SECONDS: f64 = 1e9;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Link {
    /// Refuel sites, UAV -> UGV (radio).
    UavToUgv,
    /// Status reports, UGV -> UAV (radio).
    UgvToUav,
    /// The UAV's observation of itself (its sensors).
    WorldToUav,
    /// The UGV's observation of itself.
    WorldToUgv,
    /// The UAV's command (its actuators).
    UavToWorld,
    /// The UGV's command.
    UgvToWorld,
}

impl Link {
    pub const ALL: [Link; 6] = [
        Link::UavToUgv,
        Link::UgvToUav,
        Link::WorldToUav,
        Link::WorldToUgv,
        Link::UavToWorld,
        Link::UgvToWorld,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Link::UavToUgv => "uav_to_ugv",
            Link::UgvToUav => "ugv_to_uav",
            Link::WorldToUav => "world_to_uav",
            Link::WorldToUgv => "world_to_ugv",
            Link::UavToWorld => "uav_to_world",
            Link::UgvToWorld => "ugv_to_world",
        }
    }

    /// The radio between the vehicles (what `comms.max_delay` bounds).
    pub fn is_radio(self) -> bool {
        matches!(self, Link::UavToUgv | Link::UgvToUav)
    }

    /// Ticks from send to delivery without faults: radio messages sent at tick n are heard at
    /// n + 1; observations and commands act within their own tick.
    pub fn lag(self) -> u64 {
        if self.is_radio() { 1 } else { 0 }
    }

    /// Parses a link name, or a group: `radio` (both radio links), `world_to_agent`,
    /// `agent_to_world`, `all`.
    pub fn parse_group(name: &str) -> Result<Vec<Link>, FaultError> {
        let one = Link::ALL.iter().find(|l| l.as_str() == name);
        if let Some(&l) = one {
            return Ok(vec![l]);
        }
        Ok(match name {
            "radio" => vec![Link::UavToUgv, Link::UgvToUav],
            "world_to_agent" => vec![Link::WorldToUav, Link::WorldToUgv],
            "agent_to_world" => vec![Link::UavToWorld, Link::UgvToWorld],
            "all" => Link::ALL.to_vec(),
            _ => {
                return Err(FaultError(format!(
                    "unknown link {name:?}: expected one of {}, or radio, world_to_agent, agent_to_world, all",
                    Link::ALL.map(|l| l.as_str()).join(", ")
                )));
            }
        })
    }
}

/// A scheduled outage: every message sent on `link` from `from` (inclusive) to `to`
/// (exclusive), sim seconds, is lost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Outage {
    pub link: Link,
    /// s
    pub from: f64,
    /// s
    pub to: f64,
}

/// The faults of a mission: random ones on `links`, scheduled outages on theirs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultProfile {
    /// Links the random faults (delay, drop, duplicate, reorder) apply to.
    pub links: Vec<Link>,
    /// s: extra delay, uniform in [delay_min, delay_max].
    pub delay_min: f64,
    pub delay_max: f64,
    /// Probability that a message is lost.
    pub drop: f64,
    /// Most consecutive random losses per link (`None`: no cap).
    pub burst: Option<u32>,
    /// Probability that a message is delivered twice (the copy with its own delay draw).
    pub duplicate: f64,
    /// Probability that a message is held back `reorder_delay` more, so later ones overtake it.
    pub reorder: f64,
    /// s
    pub reorder_delay: f64,
    pub outages: Vec<Outage>,
    /// Seeds the draws; the mission's seed when not given.
    pub seed: Option<u64>,
}

impl Default for FaultProfile {
    fn default() -> Self {
        Self {
            links: vec![Link::UavToUgv, Link::UgvToUav],
            delay_min: 0.0,
            delay_max: 0.0,
            drop: 0.0,
            burst: None,
            duplicate: 0.0,
            reorder: 0.0,
            reorder_delay: 0.0,
            outages: Vec::new(),
            seed: None,
        }
    }
}

/// A fault profile that makes no sense, with what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct FaultError(pub String);

impl FaultError {
    /// The message with the command-line flags' names instead of the scenario's keys.
    pub fn for_flags(&self) -> String {
        self.0
            .replace("faults.reorder_delay", "--fault-reorder-delay")
            .replace("faults.outages", "--fault-outage")
            .replace("faults.", "--fault-")
    }
}

impl FaultProfile {
    /// No faults at all.
    pub fn is_none(&self) -> bool {
        self.outages.is_empty() && (self.links.is_empty() || !self.has_random())
    }

    fn has_random(&self) -> bool {
        self.delay_max > 0.0 || self.drop > 0.0 || self.duplicate > 0.0 || self.reorder > 0.0
    }

    /// Checks ranges; names the field at fault.
    pub fn check(&self) -> Result<(), FaultError> {
        let prob = [
            ("drop", self.drop),
            ("duplicate", self.duplicate),
            ("reorder", self.reorder),
        ];
        for (field, p) in prob {
            if !(0.0..=1.0).contains(&p) {
                return Err(FaultError(format!(
                    "faults.{field} must be a probability in [0, 1], got {p}"
                )));
            }
        }
        let secs = [
            ("delay", self.delay_min),
            ("delay", self.delay_max),
            ("reorder_delay", self.reorder_delay),
        ];
        for (field, v) in secs {
            if !(v.is_finite() && (0.0..=MAX_FAULT_SECONDS).contains(&v)) {
                return Err(FaultError(format!(
                    "faults.{field} must be a number of seconds in [0, {MAX_FAULT_SECONDS:e}], got {v}"
                )));
            }
        }
        if self.delay_min > self.delay_max {
            return Err(FaultError(format!(
                "faults.delay: the minimum ({} s) exceeds the maximum ({} s)",
                self.delay_min, self.delay_max
            )));
        }
        if self.reorder > 0.0 && self.reorder_delay == 0.0 {
            return Err(FaultError(
                "faults.reorder needs faults.reorder_delay > 0 (how long a message is held back)"
                    .into(),
            ));
        }
        for o in &self.outages {
            if !(o.from.is_finite()
                && o.to.is_finite()
                && 0.0 <= o.from
                && o.from < o.to
                && o.to <= MAX_FAULT_SECONDS)
            {
                return Err(FaultError(format!(
                    "faults.outages: {} from {} s to {} s is not an interval 0 <= from < to <= {MAX_FAULT_SECONDS:e}",
                    o.link.as_str(),
                    o.from,
                    o.to
                )));
            }
        }
        Ok(())
    }

    /// Whether the planner's guarantee covers this profile: faults only on the radio, and each
    /// radio message arrives within `comms.max_delay` of the tick after its first send — its
    /// delays, plus its worst run of losses (random bursts, an outage) times the re-send period,
    /// stay under the bound, all counted in ticks of `dt`.
    pub fn within_bound(&self, comms: &CommsParams, dt: f64) -> bool {
        self.beyond_bound(comms, dt).is_empty()
    }

    /// The links on which this profile goes beyond the declared bound, each with its worst case
    /// in ticks (empty: within the bound).
    pub fn beyond_bound(&self, comms: &CommsParams, dt: f64) -> Vec<Beyond> {
        if self.is_none() {
            return Vec::new();
        }
        let ticks = |s: f64| ticks_covering(s, dt);
        let resend = ticks(comms.resend_period).max(1);
        let bound = ticks(comms.max_delay);
        let random_on = |l: Link| self.links.contains(&l) && self.has_random();
        let mut out = Vec::new();
        for link in Link::ALL {
            let outage = self
                .outages
                .iter()
                .filter(|o| o.link == link)
                .map(|o| ticks(o.to) - ticks(o.from))
                .max();
            // None: no bound at all (losses without a burst cap).
            let mut worst = Some(0u64);
            if random_on(link) {
                if self.drop > 0.0 {
                    worst = self.burst.map(|b| b as u64 * resend);
                }
                worst = worst.map(|w| w.saturating_add(ticks(self.delay_max)));
                if self.reorder > 0.0 {
                    worst = worst.map(|w| w.saturating_add(ticks(self.reorder_delay)));
                }
            }
            if let Some(o) = outage {
                worst = worst.map(|w| w.saturating_add(o + resend));
            }
            let faulty = random_on(link) || outage.is_some();
            let beyond = if link.is_radio() {
                worst.is_none_or(|w| w > bound)
            } else {
                faulty
            };
            if beyond {
                out.push(Beyond {
                    link,
                    worst_ticks: worst,
                    bound_ticks: if link.is_radio() { bound } else { 0 },
                });
            }
        }
        out
    }
}

/// A link a fault profile takes beyond the declared radio bound (`FaultProfile::beyond_bound`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Beyond {
    pub link: Link,
    /// Ticks a message can be held up, re-sends included; `None`: without bound.
    pub worst_ticks: Option<u64>,
    /// Ticks `comms.max_delay` allows (0 on the world's links, which the bound does not cover).
    pub bound_ticks: u64,
}

impl Beyond {
    /// One sentence for stderr, naming the link and both figures in ticks.
    pub fn warning(&self, comms: &CommsParams, dt: f64) -> String {
        let worst = match self.worst_ticks {
            Some(w) => format!("hold a message up to {w} ticks ({} s)", w as f64 * dt),
            None => "lose messages without end (drops with no burst cap)".into(),
        };
        if self.link.is_radio() {
            format!(
                "warning: the faults on {} can {worst}, beyond the declared radio bound comms.max_delay = {} s ({} ticks at dt {dt} s): the planner's guarantee does not cover this mission (docs/faults.md)",
                self.link.as_str(),
                comms.max_delay,
                self.bound_ticks
            )
        } else {
            format!(
                "warning: faults on {}, a world link the radio bound does not cover (they can {worst}): the planner's guarantee does not cover this mission (docs/faults.md)",
                self.link.as_str()
            )
        }
    }
}

/// What befell a message, for the log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Lost at random.
    Drop,
    /// Lost in a scheduled outage.
    Outage,
    /// Delivered late.
    Delay,
    /// Delivered twice.
    Duplicate,
    /// Held back so later messages overtake it.
    Reorder,
}

impl FaultKind {
    pub fn as_str(self) -> &'static str {
        match self {
            FaultKind::Drop => "drop",
            FaultKind::Outage => "outage",
            FaultKind::Delay => "delay",
            FaultKind::Duplicate => "duplicate",
            FaultKind::Reorder => "reorder",
        }
    }
}

/// One injected fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Injected {
    pub kind: FaultKind,
    pub link: Link,
    /// The message's sequence number on its link, from 1.
    pub seq: u64,
    /// s the message (or the copy) arrives later than without faults.
    pub delay: Option<f64>,
}

impl fmt::Display for Injected {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {} #{}",
            self.kind.as_str(),
            self.link.as_str(),
            self.seq
        )
    }
}

/// A message's fate: the ticks it is delivered at (none: lost), and the faults injected.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Fate {
    pub due: Option<u64>,
    /// A duplicate's delivery tick.
    pub copy: Option<u64>,
    pub injected: [Option<Injected>; 3],
}

impl Fate {
    pub fn faults(&self) -> impl Iterator<Item = Injected> + '_ {
        self.injected.iter().flatten().copied()
    }

    fn note(&mut self, i: Injected) {
        if let Some(slot) = self.injected.iter_mut().find(|s| s.is_none()) {
            *slot = Some(i);
        }
    }
}

/// What the draws are for, so they stay independent.
#[derive(Clone, Copy)]
enum Draw {
    Drop = 1,
    Delay = 2,
    Duplicate = 3,
    CopyDelay = 4,
    Reorder = 5,
}

/// One link's faults, and its run of consecutive random losses.
#[derive(Debug, Clone)]
pub struct Channel {
    link: Link,
    seed: u64,
    dt: f64,
    random: bool,
    delay: (f64, f64),
    drop: f64,
    burst: Option<u32>,
    duplicate: f64,
    reorder: f64,
    reorder_ticks: u64,
    /// Outages as tick ranges [from, to).
    outages: Vec<(u64, u64)>,
    run: u32,
}

impl Channel {
    /// The channel of `link` under `profile`, drawing from `seed` (the profile's own seed wins).
    pub fn new(profile: &FaultProfile, link: Link, seed: u64, dt: f64) -> Self {
        let tick_at = |s: f64| ticks_covering(s, dt);
        Self {
            link,
            seed: profile.seed.unwrap_or(seed),
            dt,
            random: profile.links.contains(&link) && profile.has_random(),
            delay: (profile.delay_min, profile.delay_max),
            drop: profile.drop,
            burst: profile.burst,
            duplicate: profile.duplicate,
            reorder: profile.reorder,
            reorder_ticks: tick_at(profile.reorder_delay),
            outages: profile
                .outages
                .iter()
                .filter(|o| o.link == link)
                .map(|o| (tick_at(o.from), tick_at(o.to)))
                .collect(),
            run: 0,
        }
    }

    pub fn link(&self) -> Link {
        self.link
    }

    /// Uniform in [0, 1) for message `seq` sent at `tick`.
    fn unit(&self, seq: u64, tick: u64, what: Draw) -> f64 {
        let key = self.seed
            ^ (self.link as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ seq.wrapping_mul(0xD1B5_4A32_D192_ED03)
            ^ tick.wrapping_mul(0x8CB9_2BA7_2F3D_8DD7)
            ^ (what as u64).wrapping_mul(0xA076_1D64_78BD_642F);
        (SplitMix64::new(key).next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn delay_ticks(&self, seq: u64, tick: u64, what: Draw) -> u64 {
        let (lo, hi) = self.delay;
        let s = lo + (hi - lo) * self.unit(seq, tick, what);
        ticks_covering(s, self.dt)
    }

    /// The fate of message `seq` (from 1, in sending order) sent at tick `sent`. Must be called
    /// once per message, in order: the burst cap counts the run of losses so far.
    pub fn fate(&mut self, seq: u64, sent: u64) -> Fate {
        let nominal = sent.saturating_add(self.link.lag());
        let mut fate = Fate {
            due: Some(nominal),
            ..Fate::default()
        };
        let injected = |kind, delay| Injected {
            kind,
            link: self.link,
            seq,
            delay,
        };
        if self.outages.iter().any(|&(a, b)| (a..b).contains(&sent)) {
            fate.due = None;
            fate.note(injected(FaultKind::Outage, None));
            return fate;
        }
        if !self.random {
            return fate;
        }
        if self.drop > 0.0
            && self.unit(seq, sent, Draw::Drop) < self.drop
            && self.burst.is_none_or(|b| self.run < b)
        {
            self.run += 1;
            fate.due = None;
            fate.note(injected(FaultKind::Drop, None));
            return fate;
        }
        self.run = 0;
        // Saturating: a delay of years in ticks must never wrap round to "on time".
        let mut due = nominal.saturating_add(self.delay_ticks(seq, sent, Draw::Delay));
        if due > nominal {
            fate.note(injected(
                FaultKind::Delay,
                Some((due - nominal) as f64 * self.dt),
            ));
        }
        if self.reorder > 0.0
            && self.reorder_ticks > 0
            && self.unit(seq, sent, Draw::Reorder) < self.reorder
        {
            due = due.saturating_add(self.reorder_ticks);
            fate.note(injected(
                FaultKind::Reorder,
                Some(self.reorder_ticks as f64 * self.dt),
            ));
        }
        fate.due = Some(due);
        if self.duplicate > 0.0 && self.unit(seq, sent, Draw::Duplicate) < self.duplicate {
            let copy = nominal.saturating_add(self.delay_ticks(seq, sent, Draw::CopyDelay));
            fate.copy = Some(copy);
            fate.note(injected(
                FaultKind::Duplicate,
                Some((copy - nominal) as f64 * self.dt),
            ));
        }
        fate
    }
}

/// Messages held by the receiver until their delivery tick.
#[derive(Debug, Clone)]
pub struct Delivery<T> {
    /// (due tick, arrival order, send tick, message), unsorted; a handful at a time.
    held: Vec<(u64, u64, u64, T)>,
    order: u64,
}

impl<T> Default for Delivery<T> {
    fn default() -> Self {
        Self {
            held: Vec::new(),
            order: 0,
        }
    }
}

impl<T: Clone> Delivery<T> {
    /// Holds `msg`, sent at tick `sent`, for the ticks its fate names.
    pub fn push(&mut self, fate: &Fate, sent: u64, msg: T) {
        if let Some(c) = fate.copy {
            self.held.push((c, self.order, sent, msg.clone()));
            self.order += 1;
        }
        if let Some(d) = fate.due {
            self.held.push((d, self.order, sent, msg));
            self.order += 1;
        }
    }

    /// The next message due at or before tick `now` (earliest due first, then arrival order),
    /// with its send tick.
    pub fn pop_due(&mut self, now: u64) -> Option<(u64, T)> {
        let i = (0..self.held.len())
            .filter(|&i| self.held[i].0 <= now)
            .min_by_key(|&i| (self.held[i].0, self.held[i].1))?;
        let (_, _, sent, m) = self.held.swap_remove(i);
        Some((sent, m))
    }

    pub fn is_empty(&self) -> bool {
        self.held.is_empty()
    }
}

/// A receiver of state messages (observations, commands): of what is due, only the newest by
/// send tick counts, and nothing older than what it already used.
#[derive(Debug, Clone)]
pub struct Latest<T> {
    inbox: Delivery<T>,
    newest: Option<u64>,
}

impl<T> Default for Latest<T> {
    fn default() -> Self {
        Self {
            inbox: Delivery::default(),
            newest: None,
        }
    }
}

impl<T: Clone> Latest<T> {
    pub fn push(&mut self, fate: &Fate, sent: u64, msg: T) {
        self.inbox.push(fate, sent, msg);
    }

    /// The newest message due by `now` that is newer than any taken before.
    pub fn take(&mut self, now: u64) -> Option<T> {
        let mut best: Option<(u64, T)> = None;
        while let Some((sent, m)) = self.inbox.pop_due(now) {
            if self.newest.is_none_or(|n| sent > n) && best.as_ref().is_none_or(|b| sent > b.0) {
                best = Some((sent, m));
            }
        }
        let (sent, m) = best?;
        self.newest = Some(sent);
        Some(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn radio(drop: f64, burst: Option<u32>) -> FaultProfile {
        FaultProfile {
            delay_max: 0.3,
            drop,
            burst,
            duplicate: 0.1,
            reorder: 0.1,
            reorder_delay: 0.2,
            ..FaultProfile::default()
        }
    }

    #[test]
    fn no_faults_deliver_on_the_nominal_tick() {
        let mut c = Channel::new(&FaultProfile::default(), Link::UavToUgv, 7, 0.05);
        for seq in 1..100 {
            let f = c.fate(seq, seq * 3);
            assert_eq!(f.due, Some(seq * 3 + 1));
            assert_eq!(f.copy, None);
            assert_eq!(f.faults().count(), 0);
        }
        let mut w = Channel::new(&FaultProfile::default(), Link::WorldToUav, 7, 0.05);
        assert_eq!(w.fate(1, 5).due, Some(5));
    }

    #[test]
    fn outages_drop_what_is_sent_inside() {
        let p = FaultProfile {
            outages: vec![Outage {
                link: Link::UgvToUav,
                from: 1.0,
                to: 2.0,
            }],
            ..FaultProfile::default()
        };
        let mut c = Channel::new(&p, Link::UgvToUav, 1, 0.1);
        assert!(c.fate(1, 9).due.is_some());
        assert_eq!(c.fate(2, 10).due, None);
        assert_eq!(c.fate(3, 19).due, None);
        assert!(c.fate(4, 20).due.is_some());
        let mut other = Channel::new(&p, Link::UavToUgv, 1, 0.1);
        assert!(other.fate(1, 15).due.is_some());
    }

    #[test]
    fn within_bound_counts_delays_bursts_and_outages() {
        let comms = CommsParams {
            max_delay: 1.0,
            resend_period: 0.2,
        };
        // 0.3 + 0.2 + 2 * 0.2 = 0.9 <= 1.0
        assert!(radio(0.2, Some(2)).within_bound(&comms, 0.05));
        assert!(!radio(0.2, Some(3)).within_bound(&comms, 0.05));
        assert!(!radio(0.2, None).within_bound(&comms, 0.05));
        let world = FaultProfile {
            links: vec![Link::WorldToUav],
            drop: 0.1,
            burst: Some(1),
            ..FaultProfile::default()
        };
        assert!(!world.within_bound(&comms, 0.05));
        assert!(FaultProfile::default().within_bound(&CommsParams::default(), 0.05));
    }

    #[test]
    fn latest_takes_the_newest_and_never_goes_back() {
        let mut l = Latest::default();
        let at = |d| Fate {
            due: Some(d),
            ..Fate::default()
        };
        l.push(&at(5), 1, "a");
        l.push(&at(3), 2, "b");
        assert_eq!(l.take(3), Some("b"));
        assert_eq!(l.take(5), None, "older than what was taken");
        l.push(&at(6), 3, "c");
        assert_eq!(l.take(6), Some("c"));
    }

    proptest! {
        #[test]
        fn fates_are_deterministic_and_respect_the_burst_cap(
            seed in any::<u64>(), drop in 0.0..=1.0f64, burst in 0u32..4, n in 1u64..400,
        ) {
            let p = radio(drop, Some(burst));
            let mut a = Channel::new(&p, Link::UavToUgv, seed, 0.05);
            let mut b = Channel::new(&p, Link::UavToUgv, seed, 0.05);
            let mut run = 0;
            for seq in 1..=n {
                let (fa, fb) = (a.fate(seq, seq), b.fate(seq, seq));
                prop_assert_eq!(fa, fb);
                if fa.due.is_none() {
                    run += 1;
                    prop_assert!(run <= burst);
                } else {
                    run = 0;
                    let due = fa.due.unwrap();
                    prop_assert!(due > seq);
                    prop_assert!(due <= seq + 1 + 6 + 4, "delay and reorder bounded");
                }
            }
        }
    }
}
