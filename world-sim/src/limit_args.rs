//! How long a mission may run, in ticks: a scenario whose `max_time / dt` asks for more is
//! refused before it starts (a mission of 10^7 ticks already takes minutes; `dt = 1e-9` would
//! take years). `--max-ticks` raises the limit for a user who means it.

use crate::scenario::Scenario;
use clap::Args;
use planner_core::ticks_covering;

/// The default limit on `sim.max_time / sim.dt`.
pub const MAX_TICKS: u64 = 10_000_000;

#[derive(Debug, Clone, Default, Args)]
pub struct LimitArgs {
    /// Most ticks a mission may ask for (sim.max_time / sim.dt) [default: 10000000].
    #[arg(long, value_name = "N")]
    pub max_ticks: Option<u64>,
}

impl LimitArgs {
    /// Refuses a scenario that asks for more ticks than the limit; the error names the fields
    /// and the flag.
    pub fn check(&self, s: &Scenario) -> Result<(), String> {
        check_ticks(s, self.max_ticks.unwrap_or(MAX_TICKS))
    }

    /// The flag again, for a child process.
    pub fn to_args(&self) -> Vec<String> {
        self.max_ticks
            .map(|n| vec!["--max-ticks".to_string(), n.to_string()])
            .unwrap_or_default()
    }
}

/// Refuses a scenario whose `sim.max_time / sim.dt` is over `limit` ticks.
pub fn check_ticks(s: &Scenario, limit: u64) -> Result<(), String> {
    let ticks = ticks_covering(s.sim.max_time, s.sim.dt);
    if ticks > limit {
        return Err(format!(
            "sim.max_time / sim.dt = {} s / {} s asks for {ticks} ticks, over the limit of {limit}: raise sim.dt, lower sim.max_time, or give --max-ticks N",
            s.sim.max_time, s.sim.dt
        ));
    }
    Ok(())
}
