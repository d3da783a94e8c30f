//! Reading what a user hands the commands: scenario files, with the fault and policy flags
//! applied on top. Every command that flies or plans a scenario loads it here, so a bad file or
//! flag reads the same everywhere (file, line and field; exit 2).

use crate::exit::{CliError, read_input};
use std::path::Path;
use world_sim::Scenario;

/// Reads and validates a scenario file, `seed` replacing the file's; errors carry file, line
/// and field.
pub fn load_scenario(path: &Path, seed: Option<u64>) -> Result<Scenario, CliError> {
    let text = read_input(path, "scenario")?;
    Scenario::from_toml_str_seeded(&text, &path.display().to_string(), seed)
        .map_err(|e| CliError::Input(e.to_string()))
}

/// The mission flags of a command's arguments (`sim`, `run` and `faults` all have `faults`,
/// `policy` and `limits`).
macro_rules! mission_flags {
    ($args:expr) => {
        $crate::input::MissionFlags {
            faults: &$args.faults,
            policy: &$args.policy,
            limits: &$args.limits,
        }
    };
}
pub(crate) use mission_flags;

/// The flags a mission is loaded with, on top of its file.
pub struct MissionFlags<'a> {
    pub faults: &'a world_sim::FaultArgs,
    pub policy: &'a world_sim::PolicyArgs,
    pub limits: &'a world_sim::LimitArgs,
}

/// As [`load_scenario`], with the fault and policy flags applied and the tick limit checked
/// (a bad flag, or a mission too long, is an input error).
pub fn load_with_faults(
    path: &Path,
    seed: Option<u64>,
    flags: MissionFlags<'_>,
) -> Result<Scenario, CliError> {
    let mut s = load_scenario(path, seed)?;
    flags.faults.apply(&mut s).map_err(CliError::Input)?;
    flags.policy.apply(&mut s).map_err(CliError::Input)?;
    let at = |e: String| CliError::Input(format!("{}: {e}", path.display()));
    flags.limits.check(&s).map_err(at)?;
    Ok(s)
}
