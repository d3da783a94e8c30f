//! Helpers shared by the end-to-end tests: where the CLI and the reference material are, and
//! how to run the CLI as a user would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root (scenarios/ lives here).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// `../shared/` beside the checkout, if present.
///
/// Without it the tests that need it say so loudly and pass, unless `TETHER_REQUIRE_SHARED=1`
/// (set by .ci/run), which turns the skip into a failure so CI can never skip silently.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = workspace_root().join("../shared");
    if dir.join("tsplib/optimal.txt").exists() {
        return Some(dir);
    }
    if std::env::var("TETHER_REQUIRE_SHARED").as_deref() == Ok("1") {
        panic!(
            "../shared/ is required (TETHER_REQUIRE_SHARED=1) but missing at {}",
            dir.display()
        );
    }
    eprintln!("SKIPPED: ../shared/ not found beside the checkout; this test needs it");
    None
}

/// Runs the CLI binary `bin` with `args` from the workspace root. Test files pass
/// `env!("CARGO_BIN_EXE_tether-under-test")`, which Cargo sets only for integration tests.
pub fn run_cli(bin: &str, args: &[&str]) -> Output {
    Command::new(bin)
        .args(args)
        .current_dir(workspace_root())
        .output()
        .expect("the CLI binary runs")
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
