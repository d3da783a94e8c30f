//! Being told to stop: SIGINT or SIGTERM, or — for `tether run`'s children — the parent gone,
//! seen as the end of the stdin pipe it holds (which closes however the parent died, SIGKILL
//! included). The world turns either into a failed `mission_end`, "interrupted", written and
//! flushed like any other end; nothing else in a process needs to know how it was stopped.

use tokio::signal::unix::{SignalKind, signal};
use tokio::sync::mpsc;

/// Why a process was told to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCause {
    /// A signal (its number).
    Signal(i32),
    /// The parent's pipe closed.
    ParentGone,
}

impl StopCause {
    /// The exit code: 128 + the signal's number, as a shell reports it; 1 (a failed mission)
    /// when the parent went away.
    pub fn exit_code(self) -> u8 {
        match self {
            StopCause::Signal(n) => (128 + n).clamp(0, 255) as u8,
            StopCause::ParentGone => crate::exit::MISSION,
        }
    }

    /// Words for the mission's end reason.
    pub fn describe(self) -> String {
        match self {
            StopCause::Signal(2) => "SIGINT".into(),
            StopCause::Signal(15) => "SIGTERM".into(),
            StopCause::Signal(n) => format!("signal {n}"),
            StopCause::ParentGone => "tether run was stopped, or went away".into(),
        }
    }
}

/// Where stop requests arrive.
pub struct StopWatch {
    rx: mpsc::UnboundedReceiver<StopCause>,
    /// Keeps the channel open, so waiting never mistakes "no sender" for a stop.
    _keep: mpsc::UnboundedSender<StopCause>,
}

impl StopWatch {
    /// Starts watching SIGINT and SIGTERM and, with `parent_pipe`, stdin. Needs a tokio runtime.
    pub fn start(parent_pipe: bool) -> StopWatch {
        let (tx, rx) = mpsc::unbounded_channel();
        for (kind, n) in [(SignalKind::interrupt(), 2), (SignalKind::terminate(), 15)] {
            let tx = tx.clone();
            if let Ok(mut s) = signal(kind) {
                tokio::spawn(async move {
                    while s.recv().await.is_some() {
                        let _ = tx.send(StopCause::Signal(n));
                    }
                });
            }
        }
        if parent_pipe {
            let tx = tx.clone();
            std::thread::spawn(move || {
                let mut sink = [0u8; 256];
                let mut stdin = std::io::stdin().lock();
                // Nothing is ever written: read returns 0 (or fails) once the parent is gone.
                while matches!(std::io::Read::read(&mut stdin, &mut sink), Ok(n) if n > 0) {}
                let _ = tx.send(StopCause::ParentGone);
            });
        }
        StopWatch { rx, _keep: tx }
    }

    /// A stop request, if one has come.
    pub fn poll(&mut self) -> Option<StopCause> {
        self.rx.try_recv().ok()
    }

    /// Waits for a stop request.
    pub async fn next(&mut self) -> StopCause {
        self.rx.recv().await.unwrap_or(StopCause::ParentGone)
    }
}
