//! The simulation clock: a tick count and a fixed step. Time is `tick * dt`, computed afresh
//! each time so it never accumulates rounding.

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    pub tick: u64,
    /// s per tick.
    pub dt: f64,
}

impl Clock {
    pub fn new(dt: f64) -> Self {
        Self { tick: 0, dt }
    }

    /// s at the current tick.
    pub fn now(&self) -> f64 {
        self.at(self.tick)
    }

    /// s at `tick`.
    pub fn at(&self, tick: u64) -> f64 {
        tick as f64 * self.dt
    }

    /// Whole ticks covering `seconds` (a duration of 0 takes none).
    pub fn ticks_for(&self, seconds: f64) -> u64 {
        planner_core::ticks_covering(seconds, self.dt)
    }
}
