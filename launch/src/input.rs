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

/// As [`load_scenario`], with the fault and policy flags applied (a bad flag is an input
/// error).
pub fn load_with_faults(
    path: &Path,
    seed: Option<u64>,
    faults: &world_sim::FaultArgs,
    policy: &world_sim::PolicyArgs,
) -> Result<Scenario, CliError> {
    let mut s = load_scenario(path, seed)?;
    faults.apply(&mut s).map_err(CliError::Input)?;
    policy.apply(&mut s).map_err(CliError::Input)?;
    Ok(s)
}
