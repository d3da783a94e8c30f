//! Command-line overrides of a scenario's `[comms]` and `[faults]` (docs/faults.md), shared by
//! `tether sim`, `tether run`, `tether faults` and the world process, so the same flags mean
//! the same everywhere. `tether run` hands them on to the world, which gives the agents the
//! resulting fault model with the mission spec.

use crate::scenario::Scenario;
use clap::Args;
use protocol::faults::{FaultProfile, Link, Outage};

#[derive(Debug, Clone, Default, Args)]
pub struct FaultArgs {
    /// s: the radio's declared worst delivery time (overrides comms.max_delay).
    #[arg(long, value_name = "S")]
    pub max_delay: Option<f64>,
    /// s between re-sends of an unacknowledged refuel site (overrides comms.resend_period).
    #[arg(long, value_name = "S")]
    pub resend_period: Option<f64>,
    /// Ignore the scenario's [faults]; other --fault-* flags then start from no faults.
    #[arg(long)]
    pub no_faults: bool,
    /// Links the random faults apply to: comma-separated names or groups (radio, all, ...).
    #[arg(long, value_name = "LIST")]
    pub fault_links: Option<String>,
    /// s of extra delay: fixed (0.3) or a uniform range (0.1..0.5).
    #[arg(long, value_name = "S|A..B")]
    pub fault_delay: Option<String>,
    /// Probability that a message is lost.
    #[arg(long, value_name = "P")]
    pub fault_drop: Option<f64>,
    /// Most consecutive losses per link.
    #[arg(long, value_name = "N")]
    pub fault_burst: Option<u32>,
    /// Probability that a message is delivered twice.
    #[arg(long, value_name = "P")]
    pub fault_duplicate: Option<f64>,
    /// Probability that a message is held back --fault-reorder-delay so later ones overtake it.
    #[arg(long, value_name = "P")]
    pub fault_reorder: Option<f64>,
    /// s a reordered message is held back.
    #[arg(long, value_name = "S")]
    pub fault_reorder_delay: Option<f64>,
    /// A scheduled outage, LINK@FROM..TO (sim seconds); repeat for more.
    #[arg(long, value_name = "LINK@A..B")]
    pub fault_outage: Vec<String>,
    /// Seed of the fault draws (default: the scenario's seed).
    #[arg(long, value_name = "N")]
    pub fault_seed: Option<u64>,
}

fn range(flag: &str, v: &str) -> Result<(f64, f64), String> {
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| format!("{flag}: {s:?} is not a number of seconds"))
    };
    match v.split_once("..") {
        Some((a, b)) => Ok((num(a)?, num(b)?)),
        None => {
            let x = num(v)?;
            Ok((x, x))
        }
    }
}

impl FaultArgs {
    /// Applies the overrides to `scenario`; the error names the flag.
    pub fn apply(&self, scenario: &mut Scenario) -> Result<(), String> {
        let comms = &mut scenario.params.comms;
        if let Some(d) = self.max_delay {
            if !(d.is_finite() && d >= 0.0) {
                return Err(format!(
                    "--max-delay must be a non-negative number of seconds, got {d}"
                ));
            }
            comms.max_delay = d;
        }
        if let Some(r) = self.resend_period {
            if !(r.is_finite() && r > 0.0) {
                return Err(format!(
                    "--resend-period must be a positive number of seconds, got {r}"
                ));
            }
            comms.resend_period = r;
        }
        let f = &mut scenario.faults;
        if self.no_faults {
            *f = FaultProfile::default();
        }
        if let Some(list) = &self.fault_links {
            f.links.clear();
            for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                for l in Link::parse_group(name).map_err(|e| format!("--fault-links: {e}"))? {
                    if !f.links.contains(&l) {
                        f.links.push(l);
                    }
                }
            }
        }
        if let Some(d) = &self.fault_delay {
            (f.delay_min, f.delay_max) = range("--fault-delay", d)?;
        }
        if let Some(p) = self.fault_drop {
            f.drop = p;
        }
        if let Some(b) = self.fault_burst {
            f.burst = Some(b);
        }
        if let Some(p) = self.fault_duplicate {
            f.duplicate = p;
        }
        if let Some(p) = self.fault_reorder {
            f.reorder = p;
        }
        if let Some(d) = self.fault_reorder_delay {
            f.reorder_delay = d;
        }
        for o in &self.fault_outage {
            let (link, span) = o
                .split_once('@')
                .ok_or_else(|| format!("--fault-outage {o:?}: expected LINK@FROM..TO"))?;
            let links = Link::parse_group(link).map_err(|e| format!("--fault-outage: {e}"))?;
            if !span.contains("..") {
                return Err(format!(
                    "--fault-outage {o:?}: expected LINK@FROM..TO (sim seconds)"
                ));
            }
            let (from, to) = range("--fault-outage", span)?;
            for link in links {
                f.outages.push(Outage { link, from, to });
            }
        }
        if let Some(s) = self.fault_seed {
            f.seed = Some(s);
        }
        f.check().map_err(|e| e.for_flags())
    }

    /// The same flags as arguments, to hand to a child process.
    pub fn to_args(&self) -> Vec<String> {
        let mut v = Vec::new();
        let mut put = |flag: &str, val: Option<String>| {
            if let Some(x) = val {
                v.push(flag.to_string());
                v.push(x);
            }
        };
        put("--max-delay", self.max_delay.map(|x| x.to_string()));
        put("--resend-period", self.resend_period.map(|x| x.to_string()));
        put("--fault-links", self.fault_links.clone());
        put("--fault-delay", self.fault_delay.clone());
        put("--fault-drop", self.fault_drop.map(|x| x.to_string()));
        put("--fault-burst", self.fault_burst.map(|x| x.to_string()));
        put(
            "--fault-duplicate",
            self.fault_duplicate.map(|x| x.to_string()),
        );
        put("--fault-reorder", self.fault_reorder.map(|x| x.to_string()));
        put(
            "--fault-reorder-delay",
            self.fault_reorder_delay.map(|x| x.to_string()),
        );
        for o in &self.fault_outage {
            put("--fault-outage", Some(o.clone()));
        }
        put("--fault-seed", self.fault_seed.map(|x| x.to_string()));
        if self.no_faults {
            v.push("--no-faults".into());
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct T {
        #[command(flatten)]
        f: FaultArgs,
    }

    fn scenario() -> Scenario {
        Scenario::from_toml_str(crate::scenario::tests::EXAMPLE, "s.toml").unwrap()
    }

    #[test]
    fn flags_round_trip_through_to_args() {
        let argv = [
            "t",
            "--max-delay",
            "1",
            "--fault-links",
            "radio,world_to_uav",
            "--fault-delay",
            "0.1..0.3",
            "--fault-drop",
            "0.2",
            "--fault-burst",
            "2",
            "--fault-outage",
            "uav_to_ugv@10..12",
            "--no-faults",
        ];
        let t = T::parse_from(argv);
        let mut a = scenario();
        t.f.apply(&mut a).unwrap();
        let again = T::parse_from(std::iter::once("t".to_string()).chain(t.f.to_args()));
        let mut b = scenario();
        again.f.apply(&mut b).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.params.comms.max_delay, 1.0);
        assert_eq!(a.faults.links.len(), 3);
        assert_eq!((a.faults.delay_min, a.faults.delay_max), (0.1, 0.3));
        assert_eq!(a.faults.outages.len(), 1);
    }

    #[test]
    fn bad_values_name_the_flag() {
        let bad = [
            (vec!["--fault-drop", "1.5"], "--fault-drop"),
            (vec!["--fault-delay", "x"], "--fault-delay"),
            (vec!["--fault-links", "radi0"], "--fault-links"),
            (vec!["--fault-outage", "uav_to_ugv"], "--fault-outage"),
            (vec!["--max-delay=-1"], "--max-delay"),
            (vec!["--fault-reorder", "0.1"], "--fault-reorder-delay"),
        ];
        for (args, needle) in bad {
            let t = T::parse_from(std::iter::once("t").chain(args.iter().copied()));
            let err = t.f.apply(&mut scenario()).unwrap_err();
            assert!(err.contains(needle), "{args:?}: {err}");
        }
    }
}
