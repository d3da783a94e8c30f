//! Scenario files: TOML in, a validated [`Scenario`] out, or an error that names the field and
//! the line it is on.
//!
//! Parsing goes through a "raw" mirror of the format whose values carry their byte spans, so a
//! value that is well-typed but wrong (a negative speed, a target outside the area) is reported
//! at its own line, like toml's syntax and type errors are.

use crate::rng::{Stream, stream_rng, unit_f64};
use nalgebra::Point2;
use planner_core::{CommsParams, MissionParams, PlannerParams, Policy, UavParams, UgvParams};
use protocol::faults::{FaultProfile, Link, Outage};
use serde::Deserialize;
use std::fmt;
use std::ops::Range;
use toml::Spanned;

/// The flat rectangle the mission happens in: `[0, width] x [0, height]`, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Area {
    pub width: f64,
    pub height: f64,
}

/// The hidden cost model: fuel units a target takes to process. Only the world draws from it.
#[derive(Debug, Clone, PartialEq)]
pub enum ProcessingModel {
    /// Uniform in [min, max].
    Uniform { min: f64, max: f64 },
    /// Exponential with this mean.
    Exponential { mean: f64 },
    /// Log-normal with this mean (fuel units) and `sigma`, the standard deviation of the cost's
    /// logarithm: a long right tail, most costs below the mean.
    Lognormal { mean: f64, sigma: f64 },
    /// `high` with probability `p_high`, else `low`: two kinds of target, told apart only when
    /// processed.
    Bimodal { low: f64, high: f64, p_high: f64 },
    /// Exactly these, one per target in the scenario's order.
    Fixed { values: Vec<f64> },
}

/// What an abandoned target needs on its next visit (public: the planner knows it).
pub use planner_core::AbandonRule as OnAbandon;

/// The simulation clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimParams {
    /// s per tick.
    pub dt: f64,
    /// s; a mission still running then has failed.
    pub max_time: f64,
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    /// Seeds random targets and the hidden processing costs.
    pub seed: u64,
    pub area: Area,
    /// The public part: what the agents may know.
    pub params: MissionParams,
    pub processing: ProcessingModel,
    pub sim: SimParams,
    /// The faults injected into the messages (none by default; docs/faults.md).
    pub faults: FaultProfile,
}

/// A scenario that cannot be used, with where the problem is.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// What the text came from (a file name), for the message.
    pub origin: String,
    /// 1-based line and column, when the problem has a place.
    pub line: Option<(usize, usize)>,
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some((l, c)) => write!(f, "{}:{l}:{c}: {}", self.origin, self.message),
            None => write!(f, "{}: {}", self.origin, self.message),
        }
    }
}

impl std::error::Error for ScenarioError {}

/// Default landing radius, m.
pub const DEFAULT_RENDEZVOUS_RADIUS: f64 = 0.5;
/// Default seed when the file gives none.
pub const DEFAULT_SEED: u64 = 1;
/// Most random targets a scenario may ask for (a guard against typos like 1e9, not a planner
/// limit).
pub const MAX_RANDOM_TARGETS: u64 = 100_000;

/// A point `[x, y]`, m: exactly two numbers (a third, such as an altitude, is refused rather
/// than dropped).
#[derive(Clone, Copy)]
struct Xy([f64; 2]);

impl<'de> Deserialize<'de> for Xy {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        match v[..] {
            [x, y] => Ok(Xy([x, y])),
            _ => Err(serde::de::Error::custom(format!(
                "a point is [x, y] in metres, two numbers; got {}",
                v.len()
            ))),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: Spanned<String>,
    seed: Option<u64>,
    depot: Spanned<Xy>,
    area: RawArea,
    uav: RawUav,
    ugv: RawUgv,
    targets: Spanned<RawTargets>,
    processing: Spanned<RawProcessing>,
    sim: RawSim,
    comms: Option<RawComms>,
    faults: Option<Spanned<RawFaults>>,
    planner: Option<RawPlanner>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlanner {
    policy: Option<Spanned<String>>,
    expected_cost: Option<Spanned<f64>>,
    reserve_per_target: Option<Spanned<f64>>,
    tether_margin: Option<Spanned<f64>>,
    tether_extend: Option<Spanned<f64>>,
    tether_shorten: Option<Spanned<f64>>,
    tether_patience: Option<Spanned<f64>>,
    tether_lookahead: Option<Spanned<f64>>,
    tether_prior_weight: Option<Spanned<f64>>,
    tether_inline_retries: Option<Spanned<f64>>,
    tether_bound_after: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawComms {
    max_delay: Option<Spanned<f64>>,
    resend_period: Option<Spanned<f64>>,
}

/// A delay: fixed seconds, or a uniform `[min, max]`.
#[derive(Deserialize)]
#[serde(untagged)]
enum RawDelay {
    Fixed(f64),
    Range([f64; 2]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFaults {
    links: Option<Spanned<Vec<Spanned<String>>>>,
    delay: Option<Spanned<RawDelay>>,
    drop: Option<Spanned<f64>>,
    burst: Option<Spanned<u32>>,
    duplicate: Option<Spanned<f64>>,
    reorder: Option<Spanned<f64>>,
    reorder_delay: Option<Spanned<f64>>,
    seed: Option<u64>,
    outage: Option<Vec<Spanned<RawOutage>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutage {
    link: Spanned<String>,
    from: Spanned<f64>,
    to: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArea {
    width: Spanned<f64>,
    height: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUav {
    speed: Spanned<f64>,
    fuel_capacity: Spanned<f64>,
    fuel_per_metre: Spanned<f64>,
    refuel_time: Spanned<f64>,
    reserve: Option<Spanned<f64>>,
    rendezvous_radius: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUgv {
    speed: Spanned<f64>,
    turn_rate: Spanned<f64>,
    heading: Option<Spanned<f64>>,
    accel: Option<Spanned<f64>>,
    pose_noise: Option<Spanned<f64>>,
    lag: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTargets {
    points: Option<Spanned<Vec<Spanned<Xy>>>>,
    random: Option<Spanned<u64>>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum ModelKind {
    Uniform,
    Exponential,
    Lognormal,
    Bimodal,
    Fixed,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProcessing {
    model: Spanned<ModelKind>,
    min: Option<Spanned<f64>>,
    max: Option<Spanned<f64>>,
    mean: Option<Spanned<f64>>,
    sigma: Option<Spanned<f64>>,
    low: Option<Spanned<f64>>,
    high: Option<Spanned<f64>>,
    p_high: Option<Spanned<f64>>,
    values: Option<Spanned<Vec<Spanned<f64>>>>,
    on_abandon: Option<Spanned<OnAbandon>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSim {
    dt: Spanned<f64>,
    max_time: Spanned<f64>,
}

/// Turns byte spans into positions for messages.
struct Ctx<'a> {
    origin: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: Option<Range<usize>>, message: impl Into<String>) -> ScenarioError {
        let line = span.map(|s| {
            let before = &self.text[..s.start.min(self.text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            (line, col)
        });
        ScenarioError {
            origin: self.origin.to_string(),
            line,
            message: message.into(),
        }
    }

    fn finite(&self, field: &str, v: &Spanned<f64>) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(
                Some(v.span()),
                format!("{field} must be a finite number, got {x}"),
            ))
        }
    }

    fn positive(&self, field: &str, v: &Spanned<f64>) -> Result<f64, ScenarioError> {
        let x = self.finite(field, v)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(Some(v.span()), format!("{field} must be positive, got {x}")))
        }
    }

    fn non_negative(&self, field: &str, v: &Spanned<f64>) -> Result<f64, ScenarioError> {
        let x = self.finite(field, v)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                Some(v.span()),
                format!("{field} must not be negative, got {x}"),
            ))
        }
    }

    fn point_in(
        &self,
        field: &str,
        v: &Spanned<Xy>,
        area: Area,
    ) -> Result<Point2<f64>, ScenarioError> {
        let Xy([x, y]) = *v.get_ref();
        if !(x.is_finite() && y.is_finite()) {
            return Err(self.err(
                Some(v.span()),
                format!("{field} must have finite coordinates, got [{x}, {y}]"),
            ));
        }
        if !(0.0..=area.width).contains(&x) || !(0.0..=area.height).contains(&y) {
            return Err(self.err(
                Some(v.span()),
                format!(
                    "{field} = [{x}, {y}] is outside the area [0, {}] x [0, {}] m",
                    area.width, area.height
                ),
            ));
        }
        Ok(Point2::new(x, y))
    }

    fn unused(
        &self,
        model: &str,
        field: &str,
        v: Option<Range<usize>>,
    ) -> Result<(), ScenarioError> {
        match v {
            Some(span) => Err(self.err(
                Some(span),
                format!("processing.{field} is not used by model \"{model}\"; remove it"),
            )),
            None => Ok(()),
        }
    }
}

impl Scenario {
    /// Parses and validates a scenario. `origin` names the text in messages (its file name).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        Self::from_toml_str_seeded(text, origin, None)
    }

    /// As [`Scenario::from_toml_str`], with the file's `seed` replaced by `seed` when given. The
    /// seed draws random targets, so it must be known while parsing.
    pub fn from_toml_str_seeded(
        text: &str,
        origin: &str,
        seed: Option<u64>,
    ) -> Result<Scenario, ScenarioError> {
        let cx = Ctx { origin, text };
        let raw: Raw =
            toml::from_str(text).map_err(|e| cx.err(e.span(), e.message().trim().to_string()))?;

        let name = raw.name.get_ref().trim().to_string();
        if name.is_empty() {
            return Err(cx.err(Some(raw.name.span()), "name must not be empty"));
        }
        let area = Area {
            width: cx.positive("area.width", &raw.area.width)?,
            height: cx.positive("area.height", &raw.area.height)?,
        };
        let depot = cx.point_in("depot", &raw.depot, area)?;

        let u = &raw.uav;
        let fuel_capacity = cx.positive("uav.fuel_capacity", &u.fuel_capacity)?;
        let reserve = match &u.reserve {
            Some(r) => {
                let x = cx.non_negative("uav.reserve", r)?;
                if x >= fuel_capacity {
                    return Err(cx.err(
                        Some(r.span()),
                        format!("uav.reserve ({x}) must be smaller than uav.fuel_capacity ({fuel_capacity})"),
                    ));
                }
                x
            }
            None => 0.0,
        };
        let uav = UavParams {
            speed: cx.positive("uav.speed", &u.speed)?,
            fuel_capacity,
            fuel_per_metre: cx.positive("uav.fuel_per_metre", &u.fuel_per_metre)?,
            refuel_time: cx.non_negative("uav.refuel_time", &u.refuel_time)?,
            reserve,
        };
        let rendezvous_radius = match &u.rendezvous_radius {
            Some(r) => cx.positive("uav.rendezvous_radius", r)?,
            None => DEFAULT_RENDEZVOUS_RADIUS,
        };
        let ugv = read_ugv(&cx, &raw.ugv)?;

        let seed = seed.or(raw.seed).unwrap_or(DEFAULT_SEED);
        let targets = read_targets(&cx, &raw.targets, area, seed)?;

        let (processing, on_abandon) = read_processing(&cx, &raw.processing, targets.len())?;

        let dt = cx.positive("sim.dt", &raw.sim.dt)?;
        let max_time = cx.positive("sim.max_time", &raw.sim.max_time)?;
        if dt > max_time {
            return Err(cx.err(
                Some(raw.sim.dt.span()),
                format!("sim.dt ({dt} s) is longer than sim.max_time ({max_time} s)"),
            ));
        }

        let comms = read_comms(&cx, raw.comms.as_ref())?;
        let planner = read_planner(&cx, raw.planner.as_ref())?;
        let faults = match &raw.faults {
            Some(f) => read_faults(&cx, f)?,
            None => FaultProfile::default(),
        };

        Ok(Scenario {
            name,
            seed,
            area,
            params: MissionParams {
                depot,
                targets,
                uav,
                ugv,
                rendezvous_radius,
                on_abandon,
                comms,
                planner,
            },
            processing,
            sim: SimParams { dt, max_time },
            faults,
        })
    }

    /// One warning per link on which the scenario's faults go beyond its declared radio bound
    /// (`comms.max_delay`, counted in ticks): the planner's guarantee does not cover them.
    pub fn bound_warnings(&self) -> Vec<String> {
        let comms = &self.params.comms;
        self.faults
            .beyond_bound(comms, self.sim.dt)
            .iter()
            .map(|b| b.warning(comms, self.sim.dt))
            .collect()
    }

    /// The hidden processing cost (fuel units) of every target, drawn from the model with the
    /// scenario's seed. Only the world may call this.
    pub fn draw_costs(&self) -> Vec<f64> {
        let n = self.params.targets.len();
        let mut rng = stream_rng(self.seed, Stream::Costs);
        match &self.processing {
            ProcessingModel::Uniform { min, max } => (0..n)
                .map(|_| min + (max - min) * unit_f64(&mut rng))
                .collect(),
            ProcessingModel::Exponential { mean } => (0..n)
                .map(|_| -mean * (1.0 - unit_f64(&mut rng)).ln())
                .collect(),
            ProcessingModel::Lognormal { mean, sigma } => {
                // ln(cost) ~ N(mu, sigma) with mu set so that the cost's mean is `mean`; the
                // normal by Box-Muller, two uniforms per target.
                let mu = mean.ln() - sigma * sigma / 2.0;
                (0..n)
                    .map(|_| {
                        let (u1, u2) = (1.0 - unit_f64(&mut rng), unit_f64(&mut rng));
                        let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                        (mu + sigma * z).exp()
                    })
                    .collect()
            }
            ProcessingModel::Bimodal { low, high, p_high } => (0..n)
                .map(|_| {
                    if unit_f64(&mut rng) < *p_high {
                        *high
                    } else {
                        *low
                    }
                })
                .collect(),
            ProcessingModel::Fixed { values } => values.clone(),
        }
    }
}

/// `[ugv]`: the limits, and what a real robot declares of itself (acceleration, pose noise,
/// response lag), each optional.
fn read_ugv(cx: &Ctx, g: &RawUgv) -> Result<UgvParams, ScenarioError> {
    let optional = |field: &str, v: &Option<Spanned<f64>>, positive: bool| {
        v.as_ref()
            .map(|x| match positive {
                true => cx.positive(field, x),
                false => cx.non_negative(field, x),
            })
            .transpose()
    };
    Ok(UgvParams {
        speed: cx.positive("ugv.speed", &g.speed)?,
        turn_rate: cx.positive("ugv.turn_rate", &g.turn_rate)?,
        heading: match &g.heading {
            Some(h) => cx.finite("ugv.heading", h)?,
            None => 0.0,
        },
        accel: optional("ugv.accel", &g.accel, true)?,
        pose_noise: optional("ugv.pose_noise", &g.pose_noise, false)?,
        lag: optional("ugv.lag", &g.lag, false)?,
    })
}

fn read_comms(cx: &Ctx<'_>, raw: Option<&RawComms>) -> Result<CommsParams, ScenarioError> {
    let mut c = CommsParams::default();
    let Some(raw) = raw else {
        return Ok(c);
    };
    if let Some(v) = &raw.max_delay {
        c.max_delay = cx.non_negative("comms.max_delay", v)?;
    }
    if let Some(v) = &raw.resend_period {
        c.resend_period = cx.positive("comms.resend_period", v)?;
    }
    Ok(c)
}

fn read_planner(cx: &Ctx<'_>, raw: Option<&RawPlanner>) -> Result<PlannerParams, ScenarioError> {
    let mut p = PlannerParams::default();
    let Some(raw) = raw else {
        return Ok(p);
    };
    if let Some(v) = &raw.policy {
        p.policy = v
            .get_ref()
            .parse::<Policy>()
            .map_err(|e| cx.err(Some(v.span()), format!("planner.policy: {e}")))?;
    }
    if let Some(v) = &raw.expected_cost {
        p.expected_cost = Some(cx.non_negative("planner.expected_cost", v)?);
    }
    if let Some(v) = &raw.reserve_per_target {
        p.reserve_per_target = Some(cx.non_negative("planner.reserve_per_target", v)?);
    }
    if let Some(v) = &raw.tether_margin {
        p.tether_margin = Some(cx.non_negative("planner.tether_margin", v)?);
    }
    if let Some(v) = &raw.tether_extend {
        p.tether_extend = Some(cx.non_negative("planner.tether_extend", v)?);
    }
    if let Some(v) = &raw.tether_shorten {
        p.tether_shorten = Some(cx.non_negative("planner.tether_shorten", v)?);
    }
    if let Some(v) = &raw.tether_patience {
        p.tether_patience = Some(cx.non_negative("planner.tether_patience", v)?);
    }
    if let Some(v) = &raw.tether_lookahead {
        p.tether_lookahead = Some(cx.non_negative("planner.tether_lookahead", v)?);
    }
    if let Some(v) = &raw.tether_prior_weight {
        p.tether_prior_weight = Some(cx.non_negative("planner.tether_prior_weight", v)?);
    }
    for (field, raw, slot) in [
        (
            "tether_inline_retries",
            &raw.tether_inline_retries,
            &mut p.tether_inline_retries,
        ),
        (
            "tether_bound_after",
            &raw.tether_bound_after,
            &mut p.tether_bound_after,
        ),
    ] {
        if let Some(v) = raw {
            let n = cx.non_negative(&format!("planner.{field}"), v)?;
            PlannerParams::check_knob(field, n)
                .map_err(|e| cx.err(Some(v.span()), e.to_string()))?;
            *slot = Some(n);
        }
    }
    Ok(p)
}

fn probability(cx: &Ctx<'_>, field: &str, v: &Spanned<f64>) -> Result<f64, ScenarioError> {
    let p = cx.finite(field, v)?;
    if (0.0..=1.0).contains(&p) {
        Ok(p)
    } else {
        Err(cx.err(
            Some(v.span()),
            format!("{field} must be a probability in [0, 1], got {p}"),
        ))
    }
}

fn read_faults(cx: &Ctx<'_>, raw: &Spanned<RawFaults>) -> Result<FaultProfile, ScenarioError> {
    let f = raw.get_ref();
    let mut p = FaultProfile::default();
    if let Some(links) = &f.links {
        p.links.clear();
        for l in links.get_ref() {
            let group = Link::parse_group(l.get_ref())
                .map_err(|e| cx.err(Some(l.span()), format!("faults.links: {e}")))?;
            for g in group {
                if !p.links.contains(&g) {
                    p.links.push(g);
                }
            }
        }
    }
    if let Some(d) = &f.delay {
        let (lo, hi) = match d.get_ref() {
            RawDelay::Fixed(x) => (*x, *x),
            RawDelay::Range([a, b]) => (*a, *b),
        };
        (p.delay_min, p.delay_max) = (lo, hi);
        p.check().map_err(|e| cx.err(Some(d.span()), e.0))?;
    }
    if let Some(v) = &f.drop {
        p.drop = probability(cx, "faults.drop", v)?;
    }
    p.burst = f.burst.as_ref().map(|b| *b.get_ref());
    if let Some(v) = &f.duplicate {
        p.duplicate = probability(cx, "faults.duplicate", v)?;
    }
    if let Some(v) = &f.reorder {
        p.reorder = probability(cx, "faults.reorder", v)?;
    }
    if let Some(v) = &f.reorder_delay {
        p.reorder_delay = cx.non_negative("faults.reorder_delay", v)?;
    }
    p.seed = f.seed;
    for o in f.outage.iter().flatten() {
        let r = o.get_ref();
        let link = match Link::parse_group(r.link.get_ref()) {
            Ok(v) if v.len() == 1 => v[0],
            Ok(_) => {
                return Err(cx.err(
                    Some(r.link.span()),
                    "faults.outage.link must name one link, not a group",
                ));
            }
            Err(e) => return Err(cx.err(Some(r.link.span()), format!("faults.outage: {e}"))),
        };
        let from = cx.finite("faults.outage.from", &r.from)?;
        let to = cx.finite("faults.outage.to", &r.to)?;
        p.outages.push(Outage { link, from, to });
        p.check().map_err(|e| cx.err(Some(o.span()), e.0))?;
    }
    p.check().map_err(|e| cx.err(Some(raw.span()), e.0))?;
    Ok(p)
}

fn read_targets(
    cx: &Ctx<'_>,
    raw: &Spanned<RawTargets>,
    area: Area,
    seed: u64,
) -> Result<Vec<Point2<f64>>, ScenarioError> {
    let t = raw.get_ref();
    match (&t.points, &t.random) {
        (Some(_), Some(r)) => Err(cx.err(
            Some(r.span()),
            "targets: give either `points` or `random`, not both",
        )),
        (None, None) => Err(cx.err(
            Some(raw.span()),
            "targets: give `points = [[x, y], ...]` or `random = N`",
        )),
        (Some(points), None) => {
            if points.get_ref().is_empty() {
                return Err(cx.err(
                    Some(points.span()),
                    "targets.points is empty: a mission needs at least one target",
                ));
            }
            points
                .get_ref()
                .iter()
                .enumerate()
                .map(|(i, p)| cx.point_in(&format!("targets.points[{i}]"), p, area))
                .collect()
        }
        (None, Some(r)) => {
            let n = *r.get_ref();
            if n == 0 || n > MAX_RANDOM_TARGETS {
                return Err(cx.err(
                    Some(r.span()),
                    format!("targets.random must be between 1 and {MAX_RANDOM_TARGETS}, got {n}"),
                ));
            }
            let mut rng = stream_rng(seed, Stream::Targets);
            Ok((0..n)
                .map(|_| {
                    let x = unit_f64(&mut rng) * area.width;
                    let y = unit_f64(&mut rng) * area.height;
                    Point2::new(x, y)
                })
                .collect())
        }
    }
}

fn read_processing(
    cx: &Ctx<'_>,
    raw: &Spanned<RawProcessing>,
    n_targets: usize,
) -> Result<(ProcessingModel, OnAbandon), ScenarioError> {
    let p = raw.get_ref();
    let model = match p.model.get_ref() {
        ModelKind::Uniform => {
            only(cx, p, "uniform", &["min", "max"])?;
            let min_v = field(cx, raw, "min", &p.min, "uniform")?;
            let max_v = field(cx, raw, "max", &p.max, "uniform")?;
            let min = cx.non_negative("processing.min", min_v)?;
            let max = cx.non_negative("processing.max", max_v)?;
            if max < min {
                return Err(cx.err(
                    Some(max_v.span()),
                    format!("processing.max ({max}) is smaller than processing.min ({min})"),
                ));
            }
            ProcessingModel::Uniform { min, max }
        }
        ModelKind::Exponential => {
            only(cx, p, "exponential", &["mean"])?;
            let mean = field(cx, raw, "mean", &p.mean, "exponential")?;
            ProcessingModel::Exponential {
                mean: cx.positive("processing.mean", mean)?,
            }
        }
        ModelKind::Lognormal => lognormal(cx, raw)?,
        ModelKind::Bimodal => bimodal(cx, raw)?,
        ModelKind::Fixed => fixed(cx, raw, n_targets)?,
    };
    let on_abandon = p
        .on_abandon
        .as_ref()
        .map_or(OnAbandon::Restart, |s| *s.get_ref());
    Ok((model, on_abandon))
}

/// Refuses the fields of other models that `model` does not take (its own are `own`).
fn only(cx: &Ctx<'_>, p: &RawProcessing, model: &str, own: &[&str]) -> Result<(), ScenarioError> {
    let span = |v: &Option<Spanned<f64>>| v.as_ref().map(|s| s.span());
    let fields = [
        ("mean", span(&p.mean)),
        ("sigma", span(&p.sigma)),
        ("low", span(&p.low)),
        ("high", span(&p.high)),
        ("p_high", span(&p.p_high)),
        ("min", span(&p.min)),
        ("max", span(&p.max)),
        ("values", p.values.as_ref().map(|v| v.span())),
    ];
    for (name, at) in fields {
        if !own.contains(&name) {
            cx.unused(model, name, at)?;
        }
    }
    Ok(())
}

/// A required field of `model`.
fn field<'v>(
    cx: &Ctx<'_>,
    raw: &Spanned<RawProcessing>,
    name: &str,
    v: &'v Option<Spanned<f64>>,
    model: &str,
) -> Result<&'v Spanned<f64>, ScenarioError> {
    v.as_ref().ok_or_else(|| {
        cx.err(
            Some(raw.span()),
            format!("processing.{name} is required by model \"{model}\""),
        )
    })
}

fn lognormal(cx: &Ctx<'_>, raw: &Spanned<RawProcessing>) -> Result<ProcessingModel, ScenarioError> {
    let p = raw.get_ref();
    only(cx, p, "lognormal", &["mean", "sigma"])?;
    let mean = cx.positive(
        "processing.mean",
        field(cx, raw, "mean", &p.mean, "lognormal")?,
    )?;
    let sigma_v = field(cx, raw, "sigma", &p.sigma, "lognormal")?;
    let sigma = cx.non_negative("processing.sigma", sigma_v)?;
    if sigma > MAX_SIGMA {
        return Err(cx.err(
            Some(sigma_v.span()),
            format!("processing.sigma must be at most {MAX_SIGMA} (the log's standard deviation), got {sigma}"),
        ));
    }
    Ok(ProcessingModel::Lognormal { mean, sigma })
}

/// Beyond this a log-normal's costs overflow to infinity for some draws.
const MAX_SIGMA: f64 = 10.0;

fn bimodal(cx: &Ctx<'_>, raw: &Spanned<RawProcessing>) -> Result<ProcessingModel, ScenarioError> {
    let p = raw.get_ref();
    only(cx, p, "bimodal", &["low", "high", "p_high"])?;
    let low = cx.non_negative("processing.low", field(cx, raw, "low", &p.low, "bimodal")?)?;
    let high_v = field(cx, raw, "high", &p.high, "bimodal")?;
    let high = cx.non_negative("processing.high", high_v)?;
    if high < low {
        return Err(cx.err(
            Some(high_v.span()),
            format!("processing.high ({high}) is smaller than processing.low ({low})"),
        ));
    }
    let p_v = field(cx, raw, "p_high", &p.p_high, "bimodal")?;
    let p_high = *p_v.get_ref();
    if !(0.0..=1.0).contains(&p_high) {
        return Err(cx.err(
            Some(p_v.span()),
            format!("processing.p_high must be a probability from 0 to 1, got {p_high}"),
        ));
    }
    Ok(ProcessingModel::Bimodal { low, high, p_high })
}

fn fixed(
    cx: &Ctx<'_>,
    raw: &Spanned<RawProcessing>,
    n_targets: usize,
) -> Result<ProcessingModel, ScenarioError> {
    let p = raw.get_ref();
    only(cx, p, "fixed", &["values"])?;
    let values = p.values.as_ref().ok_or_else(|| {
        cx.err(
            Some(raw.span()),
            "processing.values is required by model \"fixed\"",
        )
    })?;
    if values.get_ref().len() != n_targets {
        return Err(cx.err(
            Some(values.span()),
            format!(
                "processing.values has {} entries but the scenario has {n_targets} targets: give one per target",
                values.get_ref().len()
            ),
        ));
    }
    let values = values
        .get_ref()
        .iter()
        .enumerate()
        .map(|(i, v)| cx.non_negative(&format!("processing.values[{i}]"), v))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ProcessingModel::Fixed { values })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub const EXAMPLE: &str = r#"
name = "paper"
seed = 1
depot = [25.0, 25.0]

[area]
width = 50.0
height = 50.0

[uav]
speed = 2.0
fuel_capacity = 50.0
fuel_per_metre = 1.0
refuel_time = 10.0

[ugv]
speed = 1.0
turn_rate = 0.4
heading = 0.0

[targets]
points = [[5.0, 40.0], [12.0, 8.0]]

[processing]
model = "uniform"
min = 0.0
max = 12.0
on_abandon = "restart"

[sim]
dt = 0.05
max_time = 3600.0
"#;

    fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml_str(text, "s.toml")
    }

    fn fails(text: &str, line: usize, needle: &str) {
        let e = parse(text).expect_err("must be rejected");
        assert_eq!(e.line.map(|l| l.0), Some(line), "{e}");
        assert!(e.message.contains(needle), "{e}");
    }

    fn line_of(text: &str, needle: &str) -> usize {
        text.lines()
            .position(|l| l.contains(needle))
            .expect("needle present")
            + 1
    }

    #[test]
    fn the_documented_example_parses() {
        let s = parse(EXAMPLE).unwrap();
        assert_eq!(s.name, "paper");
        assert_eq!(s.params.targets.len(), 2);
        assert_eq!(s.params.uav.reserve, 0.0);
        assert_eq!(s.params.rendezvous_radius, DEFAULT_RENDEZVOUS_RADIUS);
        assert_eq!(s.params.on_abandon, OnAbandon::Restart);
        assert_eq!(
            s.processing,
            ProcessingModel::Uniform {
                min: 0.0,
                max: 12.0
            }
        );
        s.params.check().unwrap();
    }

    #[test]
    fn bad_numbers_name_field_and_line() {
        let t = EXAMPLE.replace("speed = 2.0", "speed = -2.0");
        fails(
            &t,
            line_of(&t, "speed = -2.0"),
            "uav.speed must be positive",
        );
        let t = EXAMPLE.replace("fuel_capacity = 50.0", "fuel_capacity = nan");
        fails(
            &t,
            line_of(&t, "nan"),
            "uav.fuel_capacity must be a finite number",
        );
        let t = EXAMPLE.replace("turn_rate = 0.4", "turn_rate = inf");
        fails(
            &t,
            line_of(&t, "inf"),
            "ugv.turn_rate must be a finite number",
        );
        let t = EXAMPLE.replace("dt = 0.05", "dt = 0.0");
        fails(&t, line_of(&t, "dt = 0.0"), "sim.dt must be positive");
    }

    #[test]
    fn targets_outside_or_missing() {
        let t = EXAMPLE.replace("[12.0, 8.0]", "[12.0, 80.0]");
        fails(
            &t,
            line_of(&t, "points"),
            "targets.points[1] = [12, 80] is outside",
        );
        let t = EXAMPLE.replace("points = [[5.0, 40.0], [12.0, 8.0]]", "points = []");
        fails(&t, line_of(&t, "points"), "at least one target");
        let t = EXAMPLE.replace("points = [[5.0, 40.0], [12.0, 8.0]]", "");
        let e = parse(&t).unwrap_err();
        assert!(e.message.contains("`random = N`"), "{e}");
        let t = EXAMPLE.replace("depot = [25.0, 25.0]", "depot = [-1.0, 25.0]");
        fails(&t, line_of(&t, "depot"), "depot = [-1, 25] is outside");
    }

    #[test]
    fn unknown_keys_and_wrong_types() {
        let t = EXAMPLE.replace("refuel_time = 10.0", "refuel_time = 10.0\ncolour = \"red\"");
        fails(&t, line_of(&t, "colour"), "unknown field `colour`");
        let t = EXAMPLE.replace("speed = 1.0", "speed = \"fast\"");
        fails(&t, line_of(&t, "\"fast\""), "invalid type");
        let t = EXAMPLE.replace("model = \"uniform\"", "model = \"gaussian\"");
        fails(&t, line_of(&t, "gaussian"), "unknown variant");
        let t = EXAMPLE.replace("[sim]\ndt = 0.05\n", "[sim]\n");
        let e = parse(&t).unwrap_err();
        assert!(e.message.contains("missing field `dt`"), "{e}");
        let e = parse("name = \"x\"\ndepot = [1.0,").unwrap_err();
        assert!(e.line.is_some(), "{e}");
    }

    #[test]
    fn processing_models() {
        let fixed = EXAMPLE
            .replace("min = 0.0\nmax = 12.0", "values = [1.0, 2.0]")
            .replace("\"uniform\"", "\"fixed\"");
        assert_eq!(parse(&fixed).unwrap().draw_costs(), vec![1.0, 2.0]);
        let short = fixed.replace("[1.0, 2.0]", "[1.0]");
        fails(&short, line_of(&short, "values"), "one per target");
        let neg = fixed.replace("[1.0, 2.0]", "[1.0, -2.0]");
        fails(
            &neg,
            line_of(&neg, "values"),
            "processing.values[1] must not be negative",
        );
        let mixed = EXAMPLE.replace("max = 12.0", "max = 12.0\nmean = 3.0");
        fails(
            &mixed,
            line_of(&mixed, "mean"),
            "not used by model \"uniform\"",
        );
        let inverted = EXAMPLE
            .replace("max = 12.0", "max = -0.0")
            .replace("min = 0.0", "min = 5.0");
        fails(
            &inverted,
            line_of(&inverted, "max = -0.0"),
            "smaller than processing.min",
        );
        let exp = EXAMPLE
            .replace("min = 0.0\nmax = 12.0", "mean = 4.0")
            .replace("\"uniform\"", "\"exponential\"");
        let costs = parse(&exp).unwrap().draw_costs();
        assert!(costs.iter().all(|&c| c >= 0.0 && c.is_finite()));
        let resume = EXAMPLE.replace("\"restart\"", "\"resume\"");
        assert_eq!(parse(&resume).unwrap().params.on_abandon, OnAbandon::Resume);
    }

    /// The log-normal and bimodal models: parsed, checked field by field, and drawn with the
    /// mean they declare.
    #[test]
    fn lognormal_and_bimodal_costs() {
        let model = |m: &str| {
            EXAMPLE
                .replace("points = [[5.0, 40.0], [12.0, 8.0]]", "random = 20000")
                .replace("model = \"uniform\"\nmin = 0.0\nmax = 12.0", m)
        };
        let mean = |costs: &[f64]| costs.iter().sum::<f64>() / costs.len() as f64;
        let ln = parse(&model("model = \"lognormal\"\nmean = 6.0\nsigma = 0.8")).unwrap();
        assert_eq!(
            ln.processing,
            ProcessingModel::Lognormal {
                mean: 6.0,
                sigma: 0.8
            }
        );
        let c = ln.draw_costs();
        assert!(c.iter().all(|&x| x > 0.0 && x.is_finite()));
        assert!((mean(&c) - 6.0).abs() < 0.2, "mean {}", mean(&c));
        let bi = parse(&model(
            "model = \"bimodal\"\nlow = 2.0\nhigh = 20.0\np_high = 0.25",
        ))
        .unwrap();
        let c = bi.draw_costs();
        assert!(c.iter().all(|&x| x == 2.0 || x == 20.0));
        assert!((mean(&c) - 6.5).abs() < 0.3, "mean {}", mean(&c));
        for (m, needle) in [
            (
                "model = \"lognormal\"\nmean = 6.0",
                "processing.sigma is required",
            ),
            (
                "model = \"lognormal\"\nmean = 6.0\nsigma = 11.0",
                "at most 10",
            ),
            (
                "model = \"lognormal\"\nmean = 6.0\nsigma = 1.0\nmin = 1.0",
                "processing.min is not used",
            ),
            (
                "model = \"bimodal\"\nlow = 2.0\nhigh = 1.0\np_high = 0.5",
                "smaller than processing.low",
            ),
            (
                "model = \"bimodal\"\nlow = 2.0\nhigh = 3.0\np_high = 1.5",
                "probability",
            ),
            (
                "model = \"bimodal\"\nlow = 2.0\nhigh = 3.0",
                "processing.p_high is required",
            ),
            (
                "model = \"uniform\"\nmin = 0.0\nmax = 12.0\nsigma = 1.0",
                "processing.sigma is not used",
            ),
        ] {
            let e = parse(&model(m)).unwrap_err();
            assert!(e.message.contains(needle), "{m}: {e}");
        }
    }

    #[test]
    fn random_targets_are_seeded_and_inside() {
        let t = EXAMPLE.replace("points = [[5.0, 40.0], [12.0, 8.0]]", "random = 30");
        let a = parse(&t).unwrap();
        let b = parse(&t).unwrap();
        assert_eq!(a.params.targets, b.params.targets);
        assert_eq!(a.params.targets.len(), 30);
        assert!(
            a.params
                .targets
                .iter()
                .all(|p| (0.0..=50.0).contains(&p.x) && (0.0..=50.0).contains(&p.y))
        );
        let c = parse(&t.replace("seed = 1", "seed = 2")).unwrap();
        assert_ne!(a.params.targets, c.params.targets);
        let both = EXAMPLE.replace("points =", "random = 3\npoints =");
        fails(&both, line_of(&both, "random"), "not both");
        let zero = t.replace("random = 30", "random = 0");
        fails(&zero, line_of(&zero, "random"), "between 1 and");
    }

    #[test]
    fn seed_override_draws_other_targets_and_keeps_line_numbers() {
        let t = EXAMPLE.replace("points = [[5.0, 40.0], [12.0, 8.0]]", "random = 5");
        let a = Scenario::from_toml_str_seeded(&t, "s.toml", Some(9)).unwrap();
        let b = parse(&t.replace("seed = 1", "seed = 9")).unwrap();
        assert_eq!(a, b);
        let bad = t.replace("speed = 2.0", "speed = 0.0");
        let e = Scenario::from_toml_str_seeded(&bad, "s.toml", Some(9)).unwrap_err();
        assert_eq!(e.line.map(|l| l.0), Some(line_of(&bad, "speed = 0.0")));
    }

    #[test]
    fn uniform_costs_stay_in_range_and_repeat() {
        let s =
            parse(&EXAMPLE.replace("points = [[5.0, 40.0], [12.0, 8.0]]", "random = 50")).unwrap();
        let c = s.draw_costs();
        assert_eq!(c, s.draw_costs());
        assert!(c.iter().all(|&x| (0.0..=12.0).contains(&x)));
    }

    #[test]
    fn reserve_and_radius() {
        let t = EXAMPLE.replace("refuel_time = 10.0", "refuel_time = 10.0\nreserve = 50.0");
        fails(&t, line_of(&t, "reserve"), "smaller than uav.fuel_capacity");
        let t = EXAMPLE.replace(
            "refuel_time = 10.0",
            "refuel_time = 10.0\nrendezvous_radius = 0.0",
        );
        fails(&t, line_of(&t, "rendezvous_radius"), "must be positive");
    }
}
