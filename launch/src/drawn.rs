//! What `--svg` and `--html` on `sim` and `run` make from the mission's event log once it has
//! ended: the picture (`render`) and the replay page (`replay`). Without `--events` the log
//! goes to a scratch file beside the first output, removed afterwards.

use crate::cli::DrawArgs;
use crate::exit::CliError;
use std::path::{Path, PathBuf};

/// The outputs a command was asked for.
pub struct Drawn<'a> {
    events: Option<&'a Path>,
    svg: Option<&'a Path>,
    html: Option<&'a Path>,
}

impl<'a> Drawn<'a> {
    /// For a command's `--events` and drawing flags.
    pub fn new(events: Option<&'a Path>, draw: &'a DrawArgs) -> Self {
        Drawn {
            events,
            svg: draw.svg.as_deref(),
            html: draw.html.as_deref(),
        }
    }

    /// Where the mission's log must go: the user's `--events`, a scratch file when only
    /// drawings were asked for, or nowhere.
    pub fn log_path(&self) -> Option<PathBuf> {
        match (self.events, self.svg.or(self.html)) {
            (Some(e), _) => Some(e.to_path_buf()),
            (None, Some(out)) => {
                let mut p = out.as_os_str().to_owned();
                p.push(format!(".{}.events.jsonl", std::process::id()));
                Some(PathBuf::from(p))
            }
            (None, None) => None,
        }
    }

    /// Draws what was asked for from `log`, then removes a scratch log.
    pub fn finish(&self, log: &Path) -> Result<(), CliError> {
        let mut result = Ok(());
        if let Some(svg) = self.svg {
            result = crate::render::render_file(log, svg);
        }
        if let (Ok(()), Some(html)) = (&result, self.html) {
            result = crate::replay::replay_file(log, html);
        }
        if self.events.is_none() {
            let _ = std::fs::remove_file(log);
        }
        result
    }
}
