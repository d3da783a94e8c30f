//! runs.csv: one record per run, written and read back by the same code, so a merge of
//! shards computes everything from exactly the numbers a single run computed them from (Rust
//! prints floats shortest-round-trip, so parsing a printed float gives the same bits).

use super::grid::{CostModel, RunSpec};
use planner_core::Policy;
use world_sim::Summary;

/// A runs.csv cell: how a field is written and read back.
trait Cell: Sized {
    fn write(&self) -> String;
    fn read(s: &str) -> Option<Self>;
}

macro_rules! plain_cell {
    ($($t:ty),*) => {$(
        impl Cell for $t {
            fn write(&self) -> String {
                self.to_string()
            }
            fn read(s: &str) -> Option<Self> {
                s.parse().ok()
            }
        }
    )*};
}
plain_cell!(u32, u64, usize, f64, Policy, CostModel);

impl Cell for String {
    fn write(&self) -> String {
        quote(self)
    }
    fn read(s: &str) -> Option<Self> {
        Some(s.to_string())
    }
}

/// The record, its columns (in this order: docs/sweep.md) and its CSV form, from one list.
macro_rules! record {
    ($($(#[$doc:meta])* $name:ident: $t:ty,)*) => {
        /// One run's parameters and outcome.
        #[derive(Debug, Clone, PartialEq)]
        pub struct Record {
            $($(#[$doc])* pub $name: $t,)*
        }

        /// The columns of runs.csv. `wall_ms` is left out: it is not reproducible.
        pub const COLUMNS: &[&str] = &[$(stringify!($name)),*];

        impl Record {
            pub fn to_csv(&self) -> String {
                [$(self.$name.write()),*].join(",")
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
                let mut fields = f.iter();
                Ok(Record {
                    $($name: {
                        let v = fields.next().expect("counted");
                        <$t as Cell>::read(v).ok_or_else(|| {
                            format!("column {}: cannot read {v:?}", stringify!($name))
                        })?
                    },)*
                })
            }
        }
    };
}

record! {
    /// Place in the study's order.
    run: usize,
    targets: u32,
    capacity: f64,
    ratio: f64,
    cost_scale: f64,
    area: f64,
    dt: f64,
    seed_index: u32,
    /// The scenario seed.
    seed: u64,
    policy: Policy,
    status: String,
    reason: String,
    processed: u64,
    unserviceable: u64,
    uav_distance: f64,
    ugv_distance: f64,
    mission_time: f64,
    rendezvous: u64,
    site_updates: u64,
    backtracks: u64,
    deferred: u64,
    abandoned: u64,
    min_fuel: f64,
    fuel_depletions: u64,
    ticks: u64,
    rejected_commands: u64,
    faults_injected: u64,
    /// Frames dropped off the network (always 0 in-process).
    rejected: u64,
    /// Case 4 at arrival: attempts ended before their first tick.
    skipped: u64,
    /// s, the best mission time on this mission's tour with its true costs
    /// (`tether optimum`; NaN when no choice of sites flies it).
    optimum: f64,
    /// s, the physical lower bound (`tether optimum`).
    lower_bound: f64,
    /// The hidden cost model (`file`: a `--scenario` study's own).
    cost_model: CostModel,
}

impl Record {
    /// `reference`: the mission's optimum and lower bound, s.
    pub fn new(r: &RunSpec, area: f64, dt: f64, s: &Summary, reference: (f64, f64)) -> Record {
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
            skipped: s.skipped,
            optimum: reference.0,
            lower_bound: reference.1,
            cost_model: r.cell.cost_model,
        }
    }

    pub fn completed(&self) -> bool {
        self.status == "completed"
    }

    /// Percent above the mission's optimum (None: not completed, or no optimum).
    pub fn optimum_gap_pct(&self) -> Option<f64> {
        (self.completed() && self.optimum.is_finite() && self.optimum > 0.0)
            .then(|| 100.0 * (self.mission_time - self.optimum) / self.optimum)
    }

    /// Target reassignments: deferrals plus abandonments.
    pub fn reassignments(&self) -> u64 {
        self.deferred + self.abandoned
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
    fn a_record_round_trips_through_its_line() {
        let line = format!(
            "{},paper,completed,ok,{},uniform",
            ["0"; 9].join(","),
            ["0"; 19].join(",")
        );
        let mut r = Record::from_csv(&line).unwrap();
        r.reason = "say \"why\", twice".into();
        r.mission_time = 435.90000000000003;
        assert_eq!(Record::from_csv(&r.to_csv()).unwrap(), r);
        assert!(Record::from_csv("1,2").is_err());
    }

    #[test]
    fn quoting_round_trips() {
        for s in ["plain", "a, b", "say \"hi\", then", ""] {
            let line = format!("x,{},y", quote(s));
            assert_eq!(split(&line).unwrap(), vec!["x", s, "y"]);
        }
        assert!(split("\"open").is_err());
    }
}
