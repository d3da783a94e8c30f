//! Writing the event log: one JSON object per line (docs/events.md).

use protocol::{Event, LogLine};
use std::io::Write;
use world_sim::EventSink;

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
