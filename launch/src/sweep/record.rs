//! runs.csv: one record per run, written and read back by the same code, so a merge of
//! shards computes everything from exactly the numbers a single run computed them from (Rust
//! prints floats shortest-round-trip, so parsing a printed float gives the same bits).

use super::grid::RunSpec;
use planner_core::Policy;
use world_sim::Summary;

/// One run's parameters and outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Place in the study's order.
    pub run: usize,
    pub targets: u32,
    pub capacity: f64,
    pub ratio: f64,
    pub cost_scale: f64,
    pub area: f64,
    pub dt: f64,
    pub seed_index: u32,
    pub seed: u64,
    pub policy: Policy,
    pub status: String,
    pub reason: String,
    pub processed: u64,
    pub unserviceable: u64,
    pub uav_distance: f64,
    pub ugv_distance: f64,
    pub mission_time: f64,
    pub rendezvous: u64,
    pub site_updates: u64,
    pub backtracks: u64,
    pub deferred: u64,
    pub abandoned: u64,
    pub min_fuel: f64,
    pub fuel_depletions: u64,
    pub ticks: u64,
    pub rejected_commands: u64,
    pub faults_injected: u64,
    /// Frames dropped off the network (always 0 in-process).
    pub rejected: u64,
}

/// The columns, in order (docs/sweep.md). `wall_ms` is left out: it is not reproducible.
pub const COLUMNS: [&str; 28] = [
    "run",
    "targets",
    "capacity",
    "ratio",
    "cost_scale",
    "area",
    "dt",
    "seed_index",
    "seed",
    "policy",
    "status",
    "reason",
    "processed",
    "unserviceable",
    "uav_distance",
    "ugv_distance",
    "mission_time",
    "rendezvous",
    "site_updates",
    "backtracks",
    "deferred",
    "abandoned",
    "min_fuel",
    "fuel_depletions",
    "ticks",
    "rejected_commands",
    "faults_injected",
    "rejected",
];

impl Record {
    pub fn new(r: &RunSpec, area: f64, dt: f64, s: &Summary) -> Record {
        Record {
            run: r.index,
            targets: r.cell.targets,
            capacity: r.cell.capacity,
            ratio: r.cell.ratio,
            cost_scale: r.cell.cost_scale,
            area,
            dt,
            seed_index: r.seed_index,
            seed: r.seed,
            policy: r.policy,
            status: s.status.as_str().to_string(),
            reason: s.reason.clone(),
            processed: s.processed as u64,
            unserviceable: s.unserviceable as u64,
            uav_distance: s.uav_distance,
            ugv_distance: s.ugv_distance,
            mission_time: s.mission_time,
            rendezvous: s.rendezvous,
            site_updates: s.site_updates,
            backtracks: s.backtracks,
            deferred: s.deferred,
            abandoned: s.abandoned,
            min_fuel: s.min_fuel,
            fuel_depletions: s.fuel_depletions,
            ticks: s.ticks,
            rejected_commands: s.rejected_commands,
            faults_injected: s.faults_injected,
            rejected: 0,
        }
    }

    pub fn completed(&self) -> bool {
        self.status == "completed"
    }

    /// Target reassignments: deferrals plus abandonments.
    pub fn reassignments(&self) -> u64 {
        self.deferred + self.abandoned
    }

    pub fn to_csv(&self) -> String {
        let f = |x: f64| x.to_string();
        let fields = [
            self.run.to_string(),
            self.targets.to_string(),
            f(self.capacity),
            f(self.ratio),
            f(self.cost_scale),
            f(self.area),
            f(self.dt),
            self.seed_index.to_string(),
            self.seed.to_string(),
            self.policy.to_string(),
            self.status.clone(),
            quote(&self.reason),
            self.processed.to_string(),
            self.unserviceable.to_string(),
            f(self.uav_distance),
            f(self.ugv_distance),
            f(self.mission_time),
            self.rendezvous.to_string(),
            self.site_updates.to_string(),
            self.backtracks.to_string(),
            self.deferred.to_string(),
            self.abandoned.to_string(),
            f(self.min_fuel),
            self.fuel_depletions.to_string(),
            self.ticks.to_string(),
            self.rejected_commands.to_string(),
            self.faults_injected.to_string(),
            self.rejected.to_string(),
        ];
        fields.join(",")
    }

    /// Parses a data line (the error says which column is wrong).
    pub fn from_csv(line: &str) -> Result<Record, String> {
        let f = split(line)?;
        if f.len() != COLUMNS.len() {
            return Err(format!(
                "{} fields where runs.csv has {}",
                f.len(),
                COLUMNS.len()
            ));
        }
        let mut i = 0;
        let mut next = || {
            i += 1;
            (COLUMNS[i - 1], f[i - 1].as_str())
        };
        fn p<T: std::str::FromStr>((name, v): (&str, &str)) -> Result<T, String> {
            v.parse()
                .map_err(|_| format!("column {name}: cannot read {v:?}"))
        }
        Ok(Record {
            run: p(next())?,
            targets: p(next())?,
            capacity: p(next())?,
            ratio: p(next())?,
            cost_scale: p(next())?,
            area: p(next())?,
            dt: p(next())?,
            seed_index: p(next())?,
            seed: p(next())?,
            policy: p(next())?,
            status: next().1.to_string(),
            reason: next().1.to_string(),
            processed: p(next())?,
            unserviceable: p(next())?,
            uav_distance: p(next())?,
            ugv_distance: p(next())?,
            mission_time: p(next())?,
            rendezvous: p(next())?,
            site_updates: p(next())?,
            backtracks: p(next())?,
            deferred: p(next())?,
            abandoned: p(next())?,
            min_fuel: p(next())?,
            fuel_depletions: p(next())?,
            ticks: p(next())?,
            rejected_commands: p(next())?,
            faults_injected: p(next())?,
            rejected: p(next())?,
        })
    }
}

/// CSV quoting: fields with a comma, a quote or a line break are quoted, quotes doubled.
pub fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Splits one CSV line (quoted fields as [`quote`] writes them).
pub fn split(line: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut field = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut at_start = true;
    while let Some(c) = chars.next() {
        if quoted {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    chars.next();
                    field.push('"');
                } else {
                    quoted = false;
                }
            } else {
                field.push(c);
            }
        } else if c == '"' && at_start {
            quoted = true;
            at_start = false;
        } else if c == ',' {
            out.push(std::mem::take(&mut field));
            at_start = true;
        } else {
            field.push(c);
            at_start = false;
        }
    }
    if quoted {
        return Err("a quoted field is not closed".into());
    }
    out.push(field);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_round_trips() {
        for s in ["plain", "a, b", "say \"hi\", then", ""] {
            let line = format!("x,{},y", quote(s));
            assert_eq!(split(&line).unwrap(), vec!["x", s, "y"]);
        }
        assert!(split("\"open").is_err());
    }
}
