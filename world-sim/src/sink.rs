//! Where the world's events go: the logging seam. The world only ever calls `emit`; writing JSON
//! Lines (or publishing them) is the caller's business, so the world stays free of I/O.

use protocol::{Event, LogLine};
use std::io::Write;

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

/// A sink that writes JSON Lines. The first write error is kept and reported by `finish`.
pub struct JsonlSink<W: Write> {
    out: std::io::BufWriter<W>,
    error: Option<std::io::Error>,
}

impl<W: Write> JsonlSink<W> {
    pub fn new(out: W) -> Self {
        Self {
            out: std::io::BufWriter::with_capacity(1 << 16, out),
            error: None,
        }
    }

    /// Flushes and returns the first error, if any write failed.
    pub fn finish(mut self) -> std::io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()
    }
}

impl<W: Write> EventSink for JsonlSink<W> {
    fn wants_states(&self) -> bool {
        true
    }

    fn emit(&mut self, t: f64, event: Event) {
        if self.error.is_some() {
            return;
        }
        let line = LogLine { t, event };
        let r = serde_json::to_writer(&mut self.out, &line)
            .map_err(std::io::Error::other)
            .and_then(|_| self.out.write_all(b"\n"));
        if let Err(e) = r {
            self.error = Some(e);
        }
    }
}
