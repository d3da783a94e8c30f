//! `tether check` judges a log's physics by inequalities over each interval, so a log written by
//! another implementation of the same rules passes; `--strict` adds tether's own tick model.
//! The other implementation here is a small continuous-time simulator of its own, sharing no
//! code with the engine: the UAV lands partway through a sampling interval, starts processing
//! mid-interval, and the UGV drives home after the UAV has landed at the depot.

use serde_json::{Value, json};
use tests::{out_dir, stdout, tether};

type P = (f64, f64);

const DT: f64 = 0.1;
const SPEED: f64 = 2.0;
const CAPACITY: f64 = 60.0;
const BURN: f64 = SPEED; // fuel units per second: 1 per metre at 2 m/s
const REFUEL: f64 = 4.0;
const UGV_SPEED: f64 = 1.0;
const TURN: f64 = 0.4;
const DEPOT: P = (25.0, 25.0);
const TARGETS: [P; 3] = [(30.0, 40.0), (40.0, 30.0), (15.0, 15.0)];
const COSTS: [f64; 3] = [5.0, 7.3, 3.1];
const SITE: P = (35.0, 20.0);

fn dist(a: P, b: P) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

fn lerp(a: P, b: P, f: f64) -> P {
    (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f)
}

#[derive(Clone, Copy)]
enum Uav {
    Fly(P, P),
    Process(P),
    Landed(P),
}

#[derive(Clone, Copy)]
enum Ugv {
    Turn(P, f64, f64),
    Drive(P, P, f64),
    Wait(P, f64),
}

/// Piecewise motions over time: (from, to, what).
struct Track<T> {
    spans: Vec<(f64, f64, T)>,
    now: f64,
}

impl<T: Copy> Track<T> {
    fn push(&mut self, dur: f64, what: T) {
        self.spans.push((self.now, self.now + dur, what));
        self.now += dur;
    }
    fn at(&self, t: f64) -> (f64, T, f64) {
        let &(a, b, w) = self
            .spans
            .iter()
            .find(|(a, b, _)| t >= *a && t < *b)
            .unwrap_or_else(|| self.spans.last().unwrap());
        let f = if b > a {
            ((t - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        (a, w, f)
    }
}

/// The mission, flown in continuous time: (events, UAV track, UGV track, refuel_done times, end).
struct Flown {
    events: Vec<(f64, Value)>,
    uav: Track<Uav>,
    ugv: Track<Ugv>,
    refuelled: Vec<f64>,
    end: f64,
}

fn fly() -> Flown {
    let mut uav = Track {
        spans: Vec::new(),
        now: 0.0,
    };
    let mut events = Vec::new();
    let mut refuelled = Vec::new();
    let mut at = DEPOT;
    let go = |uav: &mut Track<Uav>, at: &mut P, to: P| {
        uav.push(dist(*at, to) / SPEED, Uav::Fly(*at, to));
        *at = to;
    };
    for (i, &tg) in TARGETS[..2].iter().enumerate() {
        go(&mut uav, &mut at, tg);
        events.push((uav.now, json!({"kind": "processing_start", "target": i})));
        uav.push(COSTS[i] / BURN, Uav::Process(tg));
        events.push((
            uav.now,
            json!({"kind": "processing_done", "target": i, "cost": COSTS[i]}),
        ));
    }
    go(&mut uav, &mut at, SITE);
    events.push((
        uav.now,
        json!({"kind": "refuel_start", "x": SITE.0, "y": SITE.1}),
    ));
    uav.push(REFUEL, Uav::Landed(SITE));
    refuelled.push(uav.now);
    events.push((uav.now, json!({"kind": "refuel_done"})));
    go(&mut uav, &mut at, TARGETS[2]);
    events.push((uav.now, json!({"kind": "processing_start", "target": 2})));
    uav.push(COSTS[2] / BURN, Uav::Process(TARGETS[2]));
    events.push((
        uav.now,
        json!({"kind": "processing_done", "target": 2, "cost": COSTS[2]}),
    ));
    go(&mut uav, &mut at, DEPOT);
    let home = uav.now;
    // The UGV: to the site at once (rotate, then drive), waits there, and leaves for the depot
    // only once the UAV has landed there.
    let mut ugv = Track {
        spans: Vec::new(),
        now: 0.0,
    };
    let mut heading = 0.0f64;
    let mut pos = DEPOT;
    let drive = |ugv: &mut Track<Ugv>, pos: &mut P, heading: &mut f64, to: P| {
        let want = (to.1 - pos.1).atan2(to.0 - pos.0);
        let turn = (want - *heading + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        ugv.push(
            turn.abs() / TURN,
            Ugv::Turn(*pos, *heading, *heading + turn),
        );
        ugv.push(dist(*pos, to) / UGV_SPEED, Ugv::Drive(*pos, to, want));
        *heading = want;
        *pos = to;
    };
    drive(&mut ugv, &mut pos, &mut heading, SITE);
    ugv.push(home - ugv.now, Ugv::Wait(SITE, heading));
    drive(&mut ugv, &mut pos, &mut heading, DEPOT);
    let end = ugv.now;
    uav.push(end - home, Uav::Landed(DEPOT));
    Flown {
        events,
        uav,
        ugv,
        refuelled,
        end,
    }
}

impl Flown {
    fn uav_line(&self, t: f64) -> Value {
        let (_, what, f) = self.uav.at(t);
        let (p, mode) = match what {
            Uav::Fly(a, b) => (lerp(a, b, f), "flying"),
            Uav::Process(p) => (p, "processing"),
            Uav::Landed(p) => (p, "landed"),
        };
        // Fuel: full at the start and at each refuel, burnt at the rate while airborne.
        let from = self
            .refuelled
            .iter()
            .copied()
            .filter(|&r| r <= t)
            .fold(0.0, f64::max);
        let airborne: f64 = self
            .uav
            .spans
            .iter()
            .filter(|(_, _, w)| !matches!(w, Uav::Landed(_)))
            .map(|&(a, b, _)| (b.min(t) - a.max(from)).max(0.0))
            .sum();
        let fuel = CAPACITY - BURN * airborne;
        json!({"t": t, "kind": "uav", "x": p.0, "y": p.1, "fuel": fuel, "mode": mode})
    }

    fn ugv_line(&self, t: f64) -> Value {
        let (_, what, f) = self.ugv.at(t);
        let (p, h) = match what {
            Ugv::Turn(p, a, b) => (p, a + (b - a) * f),
            Ugv::Drive(a, b, h) => (lerp(a, b, f), h),
            Ugv::Wait(p, h) => (p, h),
        };
        json!({"t": t, "kind": "ugv", "x": p.0, "y": p.1, "heading": h})
    }

    /// The log: mission_start, state lines every DT (and at the end), the events at their own
    /// times (after the state lines of the same time), mission_end.
    fn log(&self) -> Vec<Value> {
        let start = json!({
            "t": 0.0, "kind": "mission_start", "version": "other-sim", "scenario": "continuous",
            "seed": 0, "dt": DT, "max_time": 1000.0, "depot": [DEPOT.0, DEPOT.1],
            "targets": TARGETS.iter().map(|p| vec![p.0, p.1]).collect::<Vec<_>>(),
            "uav": {"speed": SPEED, "fuel_capacity": CAPACITY, "fuel_per_metre": 1.0,
                    "reserve": 0.0, "refuel_time": REFUEL},
            "ugv": {"speed": UGV_SPEED, "turn_rate": TURN, "heading": 0.0},
            "rendezvous_radius": 0.5, "on_abandon": "restart"
        });
        let mut timed: Vec<(f64, u8, Value)> = Vec::new();
        let mut k = 0u64;
        loop {
            let t = (k as f64 * DT).min(self.end);
            timed.push((t, 0, self.uav_line(t)));
            timed.push((t, 1, self.ugv_line(t)));
            if t >= self.end {
                break;
            }
            k += 1;
        }
        for (t, e) in &self.events {
            let mut e = e.clone();
            e["t"] = json!(t);
            timed.push((*t, 2, e));
        }
        timed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut out = vec![start];
        out.extend(timed.into_iter().map(|(_, _, v)| v));
        out.push(
            json!({"t": self.end, "kind": "mission_end", "status": "completed",
            "reason": "every target processed; both vehicles at the depot", "costs": COSTS}),
        );
        out
    }
}

fn write(name: &str, lines: &[Value]) -> std::path::PathBuf {
    let p = out_dir!("check_continuous").join(name);
    let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    std::fs::write(&p, text).unwrap();
    p
}

fn check(path: &std::path::Path, strict: bool) -> (Option<i32>, String) {
    let mut args = vec!["check", path.to_str().unwrap()];
    if strict {
        args.push("--strict");
    }
    let o = tether!(&args);
    (o.status.code(), stdout(&o))
}

#[test]
fn a_continuous_time_log_passes_and_only_strict_holds_it_to_ticks() {
    let flown = fly();
    let log = flown.log();
    // Landing, processing and refuelling happen between state lines.
    let off_grid = |t: f64| ((t / DT) - (t / DT).round()).abs() > 1e-6;
    let events: Vec<&Value> = log
        .iter()
        .filter(|l| l["kind"] == "refuel_start" || l["kind"] == "processing_start")
        .collect();
    assert!(events.iter().all(|e| off_grid(e["t"].as_f64().unwrap())));
    let p = write("continuous.jsonl", &log);
    let (code, out) = check(&p, false);
    assert_eq!(code, Some(0), "{out}");
    let (code, out) = check(&p, true);
    assert_eq!(code, Some(1), "{out}");
    for rule in ["ticks", "processing", "ugv_speed"] {
        assert!(out.contains(rule), "strict names {rule}: {out}");
    }
}

/// Breaks one rule in a log.
type Breaker<'a> = Box<dyn Fn(&mut Vec<Value>) + 'a>;

/// The same log with one physical rule broken: the inequalities catch each.
#[test]
fn the_inequalities_still_catch_what_breaks_the_physics() {
    let log = fly().log();
    let uav_at = |t: f64| {
        log.iter()
            .position(|l| l["kind"] == "uav" && (l["t"].as_f64().unwrap() - t).abs() < 1e-9)
            .unwrap()
    };
    let cases: Vec<(&str, Breaker<'_>)> = vec![
        (
            "uav_speed",
            Box::new(|l: &mut Vec<Value>| {
                let i = uav_at(3.0);
                l[i]["x"] = json!(l[i]["x"].as_f64().unwrap() + 0.5);
            }),
        ),
        (
            "fuel_burn",
            Box::new(|l: &mut Vec<Value>| {
                // Burning less than the rate while surely airborne.
                for v in l.iter_mut().filter(|v| v["kind"] == "uav") {
                    if v["t"].as_f64().unwrap() > 5.0 && v["t"].as_f64().unwrap() < 7.0 {
                        v["fuel"] = json!(v["fuel"].as_f64().unwrap() + 0.05);
                    }
                }
            }),
        ),
        (
            "processing",
            Box::new(|l: &mut Vec<Value>| {
                // Target 1 reported done half a second early.
                let i = l
                    .iter()
                    .position(|v| v["kind"] == "processing_done" && v["target"] == 1)
                    .unwrap();
                l[i]["t"] = json!(l[i]["t"].as_f64().unwrap() - 0.5);
                l.sort_by(|a, b| {
                    a["t"]
                        .as_f64()
                        .unwrap()
                        .total_cmp(&b["t"].as_f64().unwrap())
                });
            }),
        ),
        (
            "ugv_speed",
            Box::new(|l: &mut Vec<Value>| {
                let i = uav_at(5.0) + 1;
                l[i]["y"] = json!(l[i]["y"].as_f64().unwrap() - 0.3);
            }),
        ),
        (
            "refuel",
            Box::new(|l: &mut Vec<Value>| {
                l.retain(|v| v["kind"] != "refuel_start" && v["kind"] != "refuel_done");
            }),
        ),
    ];
    for (rule, break_it) in cases {
        let mut bad = log.clone();
        break_it(&mut bad);
        let p = write(&format!("broken-{rule}.jsonl"), &bad);
        let (code, out) = check(&p, false);
        assert_eq!(code, Some(1), "{rule}: {out}");
        assert!(out.contains(rule), "{rule}: {out}");
    }
}
