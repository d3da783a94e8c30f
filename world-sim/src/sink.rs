//! Where the world's events go: the logging seam. The world only ever calls `emit`; writing JSON
//! Lines (or publishing them) is the caller's business, so the world stays free of I/O.

use protocol::Event;

/// Where the world's log events go. `t` is in sim seconds.
pub trait EventSink {
    /// Whether the per-tick `uav` / `ugv` state lines are wanted (building them costs time).
    fn wants_states(&self) -> bool;
    fn emit(&mut self, t: f64, event: Event);
}

/// Drops everything: the fastest run.
pub struct NullSink;

impl EventSink for NullSink {
    fn wants_states(&self) -> bool {
        false
    }
    fn emit(&mut self, _: f64, _: Event) {}
}

/// Keeps every event in memory (tests, and the checker run in-process).
#[derive(Default)]
pub struct VecSink(pub Vec<(f64, Event)>);

impl EventSink for VecSink {
    fn wants_states(&self) -> bool {
        true
    }
    fn emit(&mut self, t: f64, event: Event) {
        self.0.push((t, event));
    }
}
