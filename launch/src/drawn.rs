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

    /// Refuses outputs that would overwrite the scenario or one another (`--events` equal to
    /// `--svg`, say): exit 2 before anything is flown.
    pub fn check(&self, scenario: &Path) -> Result<(), CliError> {
        let outputs = [
            ("--events", self.events),
            ("--svg", self.svg),
            ("--html", self.html),
        ];
        let given: Vec<(&str, PathBuf)> = outputs
            .iter()
            .filter_map(|(flag, p)| p.map(|p| (*flag, resolved(p))))
            .collect();
        let scenario_at = resolved(scenario);
        for (i, (flag, p)) in given.iter().enumerate() {
            if *p == scenario_at {
                return Err(CliError::Input(format!(
                    "{flag} {} is the scenario file: writing it would overwrite the scenario",
                    scenario.display()
                )));
            }
            if let Some((other, _)) = given[..i].iter().find(|(_, q)| q == p) {
                return Err(CliError::Input(format!(
                    "{other} and {flag} name the same file {}: give each its own",
                    p.display()
                )));
            }
        }
        Ok(())
    }

    /// Removes a scratch log after a failure (the user's own `--events` stays).
    pub fn abandon(&self, log: &Path) {
        if self.events.is_none() {
            let _ = std::fs::remove_file(log);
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
        self.abandon(log);
        result
    }
}

/// A path as the file system resolves it (symbolic links and `..` followed), also for a file
/// that does not exist yet (its folder resolved, its name kept).
fn resolved(p: &Path) -> PathBuf {
    if let Ok(c) = p.canonicalize() {
        return c;
    }
    let parent = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (parent.canonicalize(), p.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => p.to_path_buf(),
    }
}
