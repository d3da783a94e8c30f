//! The study's SVG plots (plotters, SVG backend): one line per policy, a legend, axis units,
//! and a footer with the version, dt and the command that made them.

use super::record::Record;
use planner_core::Policy;
use plotters::prelude::*;
use std::collections::BTreeMap;

/// A policy's line colour (the same in every plot).
fn colour(p: Policy) -> RGBColor {
    match p {
        Policy::Paper => RGBColor(31, 119, 180),
        Policy::Offline => RGBColor(214, 39, 40),
        Policy::Reserve => RGBColor(148, 103, 189),
        Policy::Clairvoyant => RGBColor(127, 127, 127),
        Policy::Tether => RGBColor(44, 160, 44),
    }
}

/// What a plot shows of a record: its x, and its y if it counts (None: leave it out).
pub struct PlotSpec {
    pub file: &'static str,
    pub title: &'static str,
    pub x_label: &'static str,
    pub y_label: &'static str,
    pub x: fn(&Record) -> f64,
    /// y of one record, averaged per x; `None` leaves the record out of the mean.
    pub y: fn(&Record) -> Option<f64>,
}

pub const PLOTS: [PlotSpec; 4] = [
    PlotSpec {
        file: "mission_time_vs_targets.svg",
        title: "Mission time vs number of targets (completed missions)",
        x_label: "targets",
        y_label: "mean mission time (s)",
        x: |r| r.targets as f64,
        y: |r| r.completed().then_some(r.mission_time),
    },
    PlotSpec {
        file: "replans_vs_capacity.svg",
        title: "Replanning episodes vs fuel capacity",
        x_label: "UAV fuel capacity (fuel units; range in m at 1 unit/m)",
        y_label: "mean backtracking episodes per mission",
        x: |r| r.capacity,
        y: |r| Some(r.backtracks as f64),
    },
    PlotSpec {
        file: "reassignments_vs_ratio.svg",
        title: "Target reassignments vs UGV/UAV speed ratio",
        x_label: "UGV speed / UAV speed (dimensionless)",
        y_label: "mean deferred + abandoned targets per mission",
        x: |r| r.ratio,
        y: |r| Some(r.reassignments() as f64),
    },
    PlotSpec {
        file: "success_rate_vs_targets.svg",
        title: "Success rate by policy vs number of targets",
        x_label: "targets",
        y_label: "missions completed (%)",
        x: |r| r.targets as f64,
        y: |r| Some(if r.completed() { 100.0 } else { 0.0 }),
    },
];

/// A tick label: no trailing zeros, at most three decimals.
fn short(v: f64) -> String {
    let r = (v * 1000.0).round() / 1000.0;
    if r == 0.0 { "0".into() } else { r.to_string() }
}

/// Mean y per x, per policy.
fn lines(
    records: &[Record],
    policies: &[Policy],
    spec: &PlotSpec,
) -> Vec<(Policy, Vec<(f64, f64)>)> {
    policies
        .iter()
        .map(|&p| {
            let mut acc: BTreeMap<u64, (f64, f64, usize)> = BTreeMap::new();
            for r in records.iter().filter(|r| r.policy == p) {
                if let Some(y) = (spec.y)(r) {
                    let x = (spec.x)(r);
                    let e = acc.entry(x.to_bits()).or_insert((x, 0.0, 0));
                    e.1 += y;
                    e.2 += 1;
                }
            }
            let mut pts: Vec<(f64, f64)> = acc
                .values()
                .map(|&(x, sum, n)| (x, sum / n as f64))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            (p, pts)
        })
        .collect()
}

fn bounds(values: impl Iterator<Item = f64>, from_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if from_zero {
        lo = lo.min(0.0);
    }
    let pad = ((hi - lo) * 0.05).max(if hi.abs() > 0.0 { hi.abs() * 0.05 } else { 1.0 });
    (
        if from_zero && lo >= 0.0 {
            0.0
        } else {
            lo - pad
        },
        hi + pad,
    )
}

/// Draws one plot as SVG text.
pub fn plot_svg(
    records: &[Record],
    policies: &[Policy],
    spec: &PlotSpec,
    footer: &str,
) -> Result<String, String> {
    let data = lines(records, policies, spec);
    let (x0, x1) = bounds(data.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)), false);
    let (y0, y1) = bounds(data.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)), true);
    // Headroom above the data for the legend.
    let y1 = y1 + 0.3 * (y1 - y0);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| format!("cannot draw {}: {e}", spec.file);
        root.fill(&WHITE).map_err(e)?;
        let (main, foot) = root.split_vertically(520);
        let mut chart = ChartBuilder::on(&main)
            .caption(spec.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(spec.x_label)
            .y_desc(spec.y_label)
            .axis_desc_style(("sans-serif", 15))
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(240, 240, 240))
            .x_max_light_lines(1)
            .y_max_light_lines(1)
            .x_label_formatter(&|x| short(*x))
            .y_label_formatter(&|y| short(*y))
            .draw()
            .map_err(e)?;
        // Earlier policies draw wider, so lines that coincide show as stacked bands.
        let count = data.len() as u32;
        for (i, (policy, pts)) in data.iter().enumerate() {
            let c = colour(*policy);
            let width = 2 + (count - 1 - i as u32);
            // A policy with nothing to show still gets its legend entry, saying so.
            let label = if pts.is_empty() {
                format!("{policy} (no completed runs)")
            } else {
                policy.to_string()
            };
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(width)))
                .map_err(e)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, width + 2, c.filled())))
                .map_err(e)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
        let style = ("sans-serif", 10).into_font().color(&RGBColor(90, 90, 90));
        for (i, line) in footer.lines().enumerate() {
            foot.draw_text(line, &style, (12, 4 + 13 * i as i32))
                .map_err(e)?;
        }
        root.present().map_err(e)?;
    }
    Ok(svg)
}
