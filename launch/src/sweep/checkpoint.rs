//! Resuming a study: every finished run is appended to `runs.partial.csv` in the output folder
//! as soon as it is flown (one write and a flush per row), so a study killed at any point —
//! SIGTERM, SIGKILL, a cluster's time limit — and started again with the same command and
//! `--out` flies only what is missing. The final files are written from all rows in the study's
//! order, so they are the same bytes as an uninterrupted run's; the partial file then goes.

use super::record::{COLUMNS, Record};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The file's name in a study's folder.
pub const FILE: &str = "runs.partial.csv";

/// The rows flown so far, by run number, and the file new ones are appended to.
pub struct Checkpoint {
    path: PathBuf,
    file: Mutex<std::fs::File>,
    pub done: BTreeMap<usize, Record>,
}

impl Checkpoint {
    /// Opens `dir`'s checkpoint, keeping every whole row an earlier run of the same study left
    /// (a row cut short by a kill is dropped and flown again).
    pub fn open(dir: &Path) -> Result<Checkpoint, String> {
        let path = dir.join(FILE);
        let done = match std::fs::read_to_string(&path) {
            Ok(text) => read_rows(&text),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => BTreeMap::new(),
            Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
        };
        // Rewrite what was kept, so the file holds whole rows only before anything is added.
        let mut text = COLUMNS.join(",");
        text.push('\n');
        for r in done.values() {
            text.push_str(&r.to_csv());
            text.push('\n');
        }
        let tmp = dir.join(format!("{FILE}.tmp"));
        std::fs::write(&tmp, &text)
            .and_then(|()| std::fs::rename(&tmp, &path))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(|e| format!("cannot append to {}: {e}", path.display()))?;
        Ok(Checkpoint {
            path,
            file: Mutex::new(file),
            done,
        })
    }

    /// Appends one finished run (from any thread).
    pub fn record(&self, r: &Record) -> Result<(), String> {
        let mut line = r.to_csv();
        line.push('\n');
        let mut f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        f.write_all(line.as_bytes())
            .and_then(|()| f.flush())
            .map_err(|e| format!("cannot append to {}: {e}", self.path.display()))
    }

    /// The study is written: the checkpoint is no longer needed.
    pub fn remove(self) -> Result<(), String> {
        drop(self.file);
        std::fs::remove_file(&self.path)
            .map_err(|e| format!("cannot remove {}: {e}", self.path.display()))
    }
}

/// The whole rows of a checkpoint's text: the header, then rows; a torn last line (no newline,
/// or one that does not parse) and repeats are dropped.
fn read_rows(text: &str) -> BTreeMap<usize, Record> {
    let mut done = BTreeMap::new();
    let whole = match text.rfind('\n') {
        Some(i) => &text[..=i],
        None => "",
    };
    for line in whole.lines().skip(1) {
        if let Ok(r) = Record::from_csv(line) {
            done.entry(r.run).or_insert(r);
        }
    }
    done
}
