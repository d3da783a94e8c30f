//! Whose clock a real-time mission runs on (`--clock`, docs/ros2.md "Clocks"): tether's own
//! (the world paces the ticks at `--rtf` and publishes `/clock`), the ROS 2 graph's `/clock`
//! (a simulator is the time master: a tick is due when its clock passes it), or the wall clock
//! (a robot base stamps with UNIX time: mission time starts at the first tick). Robots' stamps
//! are put on mission time here, by the epoch: the clock's reading at the mission's t = 0.

use protocol::ros2_bus::{ClockFeed, ClockKind};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Real time: a tick due this long ago on the wall clock means the world itself was stalled
/// (stopped, or starved of the CPU); on its own clock it goes on from where it is instead of
/// bursting through the missed ticks.
pub const STALL: Duration = Duration::from_millis(250);

/// Wall clock between looks at an external clock that has not moved.
const EXTERNAL_POLL: Duration = Duration::from_millis(50);

/// The mission's clock, and when each tick is due on the wall clock.
pub(crate) struct MissionClock {
    kind: ClockKind,
    rtf: f64,
    realtime: bool,
    /// The wall instant of the mission's t = 0 (tether's: moved on past stalls).
    started: Instant,
    /// s of the clock's own time at the mission's t = 0 (tether's: 0).
    epoch: f64,
    feed: Option<ClockFeed>,
}

fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl MissionClock {
    pub fn new(kind: ClockKind, rtf: f64, realtime: bool, feed: Option<ClockFeed>) -> Self {
        Self {
            kind,
            rtf: if kind == ClockKind::System { 1.0 } else { rtf },
            realtime,
            started: Instant::now(),
            epoch: 0.0,
            feed,
        }
    }

    pub fn kind(&self) -> ClockKind {
        self.kind
    }

    /// `--clock external`: waits for the graph's first /clock, at most `timeout`. True when
    /// one came (or the clock is not external).
    pub async fn await_source(&self, timeout: Duration) -> bool {
        let Some(feed) = &self.feed else {
            return self.kind != ClockKind::External;
        };
        let until = Instant::now() + timeout;
        while feed.newest().is_none() && Instant::now() < until {
            feed.changed(EXTERNAL_POLL).await;
        }
        feed.newest().is_some()
    }

    /// The mission's t = 0 is now.
    pub fn start(&mut self) {
        self.started = Instant::now();
        self.epoch = match self.kind {
            ClockKind::Tether => 0.0,
            ClockKind::System => unix_now(),
            ClockKind::External => self.external_now().unwrap_or(0.0),
        };
    }

    fn external_now(&self) -> Option<f64> {
        self.feed.as_ref().and_then(|f| f.newest())
    }

    /// s of mission time now.
    pub fn now(&self) -> f64 {
        match self.kind {
            ClockKind::Tether => self.started.elapsed().as_secs_f64() * self.rtf,
            ClockKind::System => unix_now() - self.epoch,
            ClockKind::External => self.external_now().unwrap_or(self.epoch) - self.epoch,
        }
    }

    /// s of mission time a stamp of the clock's own time is.
    pub fn to_mission(&self, stamp: f64) -> f64 {
        stamp - self.epoch
    }

    /// Mission time per wall time: the rtf flag on tether's clock, 1 on the wall clock, the
    /// external clock's measured rate (the flag until a fifth of a second has passed).
    pub fn rate(&self) -> f64 {
        let wall = self.started.elapsed().as_secs_f64();
        match self.kind {
            ClockKind::External if wall > 0.2 => (self.now() / wall).max(1e-3),
            _ => self.rtf,
        }
    }

    /// When mission time `t` (s) is due on the wall clock (an estimate on an external clock);
    /// `None` in lockstep (nothing is paced).
    pub fn due(&self, t: f64) -> Option<Instant> {
        if !self.realtime {
            return None;
        }
        Some(match self.kind {
            ClockKind::Tether | ClockKind::System => {
                self.started + Duration::from_secs_f64((t / self.rtf).max(0.0))
            }
            ClockKind::External => {
                let ahead = ((t - self.now()) / self.rate()).clamp(0.0, 3600.0);
                Instant::now() + Duration::from_secs_f64(ahead)
            }
        })
    }

    /// Waits until mission time `t` (s) is due. On tether's clock, a tick due over [`STALL`]
    /// ago re-anchors the clock so that it is due now, and the stall is returned (for the
    /// operator); another clock is not the world's to move.
    pub async fn wait(&mut self, t: f64) -> Option<Duration> {
        let due = self.due(t)?;
        if self.kind == ClockKind::Tether {
            let late = Instant::now().saturating_duration_since(due);
            if late >= STALL {
                self.started += late;
                return Some(late);
            }
        }
        self.wait_until(t).await;
        None
    }

    /// Waits until mission time `t` (s) has come on the mission's clock.
    pub async fn wait_until(&self, t: f64) {
        let Some(due) = self.due(t) else {
            return;
        };
        match (self.kind, &self.feed) {
            (ClockKind::External, Some(feed)) => {
                while self.now() < t - 1e-9 {
                    let left = self.due(t).map_or(EXTERNAL_POLL, |d| {
                        d.saturating_duration_since(Instant::now())
                    });
                    feed.changed(left.clamp(Duration::from_millis(1), EXTERNAL_POLL))
                        .await;
                }
            }
            _ => tokio::time::sleep_until(due.into()).await,
        }
    }
}
