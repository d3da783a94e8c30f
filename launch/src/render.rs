//! `tether render EVENTS.jsonl -o FILE.svg` (and `--svg` on sim and run): the mission picture
//! of the paper's Figure 1, drawn from the event log alone (docs/render.md).
//!
//! Targets are red disks numbered with their log index, refuel sites blue rhombi (hollow:
//! planned by Phase 1; filled: where the UAV landed), site moves dotted blue arrows, the UAV's
//! path orange dashed, the UGV's green dashed, and at the key moments of the string model (the
//! start of a backtracking episode, an abandonment) the UGV's reachable disk: where it can get
//! to while the UAV's fuel lasts.

use crate::cli::RenderArgs;
use crate::exit::{CliError, EXIT_OK};
use crate::trace::Trace;
use std::fmt::Write;
use std::path::Path;

/// px, the map's longer side.
const MAP_PX: f64 = 760.0;
/// px, the legend column.
const LEGEND_PX: f64 = 270.0;
/// px, above the map.
const HEADER_PX: f64 = 64.0;
/// Most reachable disks drawn (evenly chosen among the key moments).
const MAX_DISKS: usize = 6;

const ORANGE: &str = "#f07f0e";
const GREEN: &str = "#2a9d3a";
const RED: &str = "#d62728";
const BLUE: &str = "#1f5fbf";

pub fn run(args: &RenderArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    render_file(&args.events, &args.out)?;
    writeln!(out, "wrote {}", args.out.display())?;
    Ok(EXIT_OK)
}

/// Reads a log file and writes its picture.
pub fn render_file(log: &Path, svg: &Path) -> Result<(), CliError> {
    let trace = crate::trace::load(log)?;
    std::fs::write(svg, render_svg(&trace))
        .map_err(|e| CliError::Input(format!("cannot write {}: {e}", svg.display())))
}

/// World metres to picture pixels (y up in the world, down in SVG).
struct View {
    x0: f64,
    y1: f64,
    scale: f64,
    width: f64,
    height: f64,
}

impl View {
    fn new(extent: [f64; 4]) -> View {
        let (w, h) = (
            (extent[2] - extent[0]).max(1.0),
            (extent[3] - extent[1]).max(1.0),
        );
        let pad = 0.06 * w.max(h);
        let (w, h) = (w + 2.0 * pad, h + 2.0 * pad);
        let scale = MAP_PX / w.max(h);
        View {
            x0: extent[0] - pad,
            y1: extent[3] + pad,
            scale,
            width: w * scale,
            height: h * scale,
        }
    }

    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            (x - self.x0) * self.scale,
            HEADER_PX + (self.y1 - y) * self.scale,
        )
    }
}

fn rhombus(c: (f64, f64), r: f64, fill: &str, stroke: &str) -> String {
    format!(
        "<polygon points=\"{:.2},{:.2} {:.2},{:.2} {:.2},{:.2} {:.2},{:.2}\" fill=\"{fill}\" stroke=\"{stroke}\" stroke-width=\"1.6\"/>",
        c.0,
        c.1 - r,
        c.0 + r,
        c.1,
        c.0,
        c.1 + r,
        c.0 - r,
        c.1
    )
}

/// Keeps a polyline's points at least `min_px` apart (and always its last one).
fn thin(points: impl Iterator<Item = (f64, f64)>, min_px: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut last = None;
    for p in points {
        last = Some(p);
        if out
            .last()
            .is_none_or(|q| (p.0 - q.0).hypot(p.1 - q.1) >= min_px)
        {
            out.push(p);
        }
    }
    if let (Some(l), Some(q)) = (last, out.last())
        && l != *q
    {
        out.push(l);
    }
    out
}

fn polyline(points: &[(f64, f64)], colour: &str, dash: &str, width: f64) -> String {
    let mut s = String::with_capacity(points.len() * 16);
    for p in points {
        let _ = write!(s, "{:.1},{:.1} ", p.0, p.1);
    }
    format!(
        "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"{width}\" stroke-dasharray=\"{dash}\" stroke-linejoin=\"round\"/>",
        s.trim_end()
    )
}

/// A round length for the scale bar: 1, 2 or 5 times a power of ten, about a fifth of `span`.
fn nice_length(span: f64) -> f64 {
    let target = span / 5.0;
    let p = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&l| l <= target)
        .unwrap_or(p)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The picture as SVG text, layer by layer (later layers draw on top).
pub fn render_svg(tr: &Trace) -> String {
    let v = View::new(tr.extent());
    let n = tr.targets.len().max(1) as f64;
    let r_target = (110.0 / n.sqrt()).clamp(6.5, 12.0);
    let r_site = r_target * 0.8;
    let mut s = String::new();
    frame(&mut s, &v);
    header(&mut s, tr);
    // Everything on the map stays inside its frame.
    let _ = writeln!(
        s,
        "<clipPath id=\"map\"><rect x=\"0\" y=\"{HEADER_PX:.1}\" width=\"{:.1}\" height=\"{:.1}\"/></clipPath><g clip-path=\"url(#map)\">",
        v.width, v.height
    );
    reach_disks(&mut s, tr, &v);
    paths(&mut s, tr, &v);
    sites(&mut s, tr, &v, r_site);
    depot(&mut s, tr, &v);
    targets(&mut s, tr, &v, r_target);
    s.push_str("</g>\n");
    scale_bar(&mut s, &v);
    legend(&mut s, v.width + 16.0, HEADER_PX + 8.0, r_site);
    s.push_str("</svg>\n");
    s
}

/// The document, the arrowhead, the background and the map's frame.
fn frame(s: &mut String, v: &View) {
    let width = v.width + LEGEND_PX;
    let height = (HEADER_PX + v.height).max(HEADER_PX + 520.0);
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\" font-family=\"Helvetica, Arial, sans-serif\">"
    );
    let _ = writeln!(
        s,
        "<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" orient=\"auto-start-reverse\"><path d=\"M 0 0 L 10 5 L 0 10 z\" fill=\"{BLUE}\"/></marker></defs>"
    );
    let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let _ = writeln!(
        s,
        "<rect x=\"0.5\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#fbfbf8\" stroke=\"#bbb\"/>",
        HEADER_PX,
        v.width - 1.0,
        v.height - 0.5
    );
}

/// Header: what mission, and how it ended.
fn header(s: &mut String, tr: &Trace) {
    let status = tr.status.map_or("unfinished log", |s| s.as_str());
    let count = |kind: &str| tr.events.iter().filter(|l| l.event.kind() == kind).count();
    let backtracks = tr.moments.iter().filter(|m| !m.abandon).count();
    let _ = writeln!(
        s,
        "<text x=\"12\" y=\"26\" font-size=\"18\" font-weight=\"bold\">{} — policy {} — {} at t = {:.1} s</text>",
        esc(&tr.scenario),
        esc(&tr.policy),
        esc(status),
        tr.end
    );
    let _ = writeln!(
        s,
        "<text x=\"12\" y=\"48\" font-size=\"13\" fill=\"#444\">{} targets · {} rendezvous · {} backtracking episodes · {} deferrals · {} abandonments · {} unserviceable</text>",
        tr.targets.len(),
        tr.refuels.len(),
        backtracks,
        count("target_deferred"),
        count("processing_abandoned"),
        count("target_unserviceable"),
    );
}

/// The UGV's reachable disks at the key moments.
fn reach_disks(s: &mut String, tr: &Trace, v: &View) {
    let k = tr.moments.len();
    let chosen: Vec<usize> = if k <= MAX_DISKS {
        (0..k).collect()
    } else {
        (0..MAX_DISKS)
            .map(|i| i * (k - 1) / (MAX_DISKS - 1))
            .collect()
    };
    let mut labels: Vec<(f64, f64)> = Vec::new();
    for &i in &chosen {
        let m = tr.moments[i];
        let c = v.px(m.ugv.x, m.ugv.y);
        let r = tr.ugv_reach(m.uav.fuel) * v.scale;
        let _ = writeln!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{r:.1}\" fill=\"{GREEN}\" fill-opacity=\"0.06\" stroke=\"{GREEN}\" stroke-opacity=\"0.7\" stroke-width=\"1\" stroke-dasharray=\"2 3\"/>",
            c.0, c.1
        );
        let at = (c.0, (c.1 - r - 3.0).max(HEADER_PX + 12.0));
        // Nearby moments share a disk's place: label the first only.
        if labels
            .iter()
            .all(|l| (l.0 - at.0).abs() > 90.0 || (l.1 - at.1).abs() > 14.0)
        {
            labels.push(at);
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" fill=\"{GREEN}\" text-anchor=\"middle\">{} t = {:.0} s</text>",
                at.0,
                at.1,
                if m.abandon { "abandon," } else { "backtrack," },
                m.t
            );
        }
    }
}

/// Both vehicles' paths, thinned to what a pixel can show.
fn paths(s: &mut String, tr: &Trace, v: &View) {
    let ugv = thin(tr.ugv.iter().map(|p| v.px(p.x, p.y)), 0.7);
    let uav = thin(tr.uav.iter().map(|p| v.px(p.x, p.y)), 0.7);
    let w = if tr.targets.len() > 40 { 1.1 } else { 1.6 };
    let _ = writeln!(s, "{}", polyline(&ugv, GREEN, "7 4", w));
    let _ = writeln!(s, "{}", polyline(&uav, ORANGE, "5 3", w));
}

/// Site moves off the plan, the planned sites and the rendezvous.
fn sites(s: &mut String, tr: &Trace, v: &View, r_site: f64) {
    for m in &tr.moves {
        // A Case 5 move away from a planned return home says only "not home yet": not drawn.
        if m.reason == planner_core::online::SiteReason::Case5 && m.from == tr.depot {
            continue;
        }
        let (from, to) = (v.px(m.from[0], m.from[1]), v.px(m.to[0], m.to[1]));
        if (to.0 - from.0).hypot(to.1 - from.1) > 2.0 {
            let _ = writeln!(
                s,
                "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{BLUE}\" stroke-width=\"1.3\" stroke-dasharray=\"1.5 2.5\" marker-end=\"url(#arrow)\"/>",
                from.0, from.1, to.0, to.1
            );
        }
    }
    for p in &tr.planned {
        let _ = writeln!(s, "{}", rhombus(v.px(p[0], p[1]), r_site, "white", BLUE));
    }
    for &(_, x, y) in &tr.refuels {
        let _ = writeln!(s, "{}", rhombus(v.px(x, y), r_site * 0.75, BLUE, BLUE));
    }
}

/// The depot.
fn depot(s: &mut String, tr: &Trace, v: &View) {
    let d = v.px(tr.depot[0], tr.depot[1]);
    let _ = writeln!(
        s,
        "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#222\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\">depot</text>",
        d.0 - 6.0,
        d.1 - 6.0,
        12.0,
        12.0,
        d.0 + 9.0,
        d.1 - 8.0
    );
}

/// Targets, marked by what became of them.
fn targets(s: &mut String, tr: &Trace, v: &View, r_target: f64) {
    for (i, t) in tr.targets.iter().enumerate() {
        let c = v.px(t[0], t[1]);
        let f = tr.fates[i];
        if f.deferred > 0 {
            let _ = writeln!(
                s,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.1}\" fill=\"none\" stroke=\"#ff9f1c\" stroke-width=\"3\"/>",
                c.0,
                c.1,
                r_target + 2.5
            );
        }
        if f.abandoned > 0 {
            let _ = writeln!(
                s,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.1}\" fill=\"none\" stroke=\"#111\" stroke-width=\"1.4\" stroke-dasharray=\"3 2\"/>",
                c.0,
                c.1,
                r_target + 6.0
            );
        }
        let fill = if f.unserviceable {
            "#9a9a9a"
        } else if f.processed {
            RED
        } else {
            "#f4b6b6"
        };
        let _ = writeln!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{r_target:.1}\" fill=\"{fill}\" stroke=\"#7a1010\" stroke-width=\"1\"/>",
            c.0, c.1
        );
        if f.unserviceable {
            let a = r_target * 0.7;
            let _ = writeln!(
                s,
                "<path d=\"M {:.1} {:.1} L {:.1} {:.1} M {:.1} {:.1} L {:.1} {:.1}\" stroke=\"#111\" stroke-width=\"2\"/>",
                c.0 - a,
                c.1 - a,
                c.0 + a,
                c.1 + a,
                c.0 - a,
                c.1 + a,
                c.0 + a,
                c.1 - a
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"{:.1}\" fill=\"white\" font-weight=\"bold\" text-anchor=\"middle\">{i}</text>",
            c.0,
            c.1 + r_target * 0.38,
            r_target * if i >= 10 { 0.95 } else { 1.1 }
        );
    }
}

/// Scale bar, bottom left of the map.
fn scale_bar(s: &mut String, v: &View) {
    let span = v.width / v.scale;
    let len = nice_length(span);
    let (bx, by) = (16.0, HEADER_PX + v.height - 18.0);
    let lp = len * v.scale;
    let _ = writeln!(
        s,
        "<path d=\"M {bx:.1} {:.1} L {bx:.1} {by:.1} L {:.1} {by:.1} L {:.1} {:.1}\" fill=\"none\" stroke=\"#111\" stroke-width=\"2\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{} m</text>",
        by - 6.0,
        bx + lp,
        bx + lp,
        by - 6.0,
        bx + lp / 2.0,
        by - 6.0,
        len
    );
}

fn legend(s: &mut String, x: f64, y: f64, r_site: f64) {
    let row = 26.0;
    let _ = writeln!(
        s,
        "<text x=\"{x:.1}\" y=\"{:.1}\" font-size=\"14\" font-weight=\"bold\">Legend</text>",
        y + 10.0
    );
    let entries: [(&str, String); 11] = [
        (
            "target, processed (log index)",
            format!("<circle cx=\"10\" cy=\"0\" r=\"8\" fill=\"{RED}\" stroke=\"#7a1010\"/>"),
        ),
        (
            "target, not processed",
            "<circle cx=\"10\" cy=\"0\" r=\"8\" fill=\"#f4b6b6\" stroke=\"#7a1010\"/>".into(),
        ),
        (
            "deferred at least once",
            format!("<circle cx=\"10\" cy=\"0\" r=\"8\" fill=\"{RED}\"/><circle cx=\"10\" cy=\"0\" r=\"10.5\" fill=\"none\" stroke=\"#ff9f1c\" stroke-width=\"3\"/>"),
        ),
        (
            "abandoned at least once",
            format!("<circle cx=\"10\" cy=\"0\" r=\"7\" fill=\"{RED}\"/><circle cx=\"10\" cy=\"0\" r=\"11\" fill=\"none\" stroke=\"#111\" stroke-dasharray=\"3 2\"/>"),
        ),
        (
            "declared unserviceable",
            "<circle cx=\"10\" cy=\"0\" r=\"8\" fill=\"#9a9a9a\"/><path d=\"M 5 -5 L 15 5 M 5 5 L 15 -5\" stroke=\"#111\" stroke-width=\"2\"/>".into(),
        ),
        ("refuel site planned (Phase 1)", {
            let mut t = rhombus((10.0, 0.0), r_site.min(9.0), "white", BLUE);
            t.push(' ');
            t
        }),
        (
            "rendezvous (UAV landed)",
            rhombus((10.0, 0.0), (r_site * 0.75).min(7.0), BLUE, BLUE),
        ),
        (
            "site moved (backtrack, Case 5)",
            format!("<line x1=\"0\" y1=\"0\" x2=\"20\" y2=\"0\" stroke=\"{BLUE}\" stroke-width=\"1.3\" stroke-dasharray=\"1.5 2.5\" marker-end=\"url(#arrow)\"/>"),
        ),
        (
            "UAV path",
            format!("<line x1=\"0\" y1=\"0\" x2=\"22\" y2=\"0\" stroke=\"{ORANGE}\" stroke-width=\"2\" stroke-dasharray=\"5 3\"/>"),
        ),
        (
            "UGV path",
            format!("<line x1=\"0\" y1=\"0\" x2=\"22\" y2=\"0\" stroke=\"{GREEN}\" stroke-width=\"2\" stroke-dasharray=\"7 4\"/>"),
        ),
        (
            "UGV reach while the UAV's fuel lasts",
            format!("<circle cx=\"10\" cy=\"0\" r=\"9\" fill=\"{GREEN}\" fill-opacity=\"0.08\" stroke=\"{GREEN}\" stroke-dasharray=\"2 3\"/>"),
        ),
    ];
    for (i, (label, symbol)) in entries.iter().enumerate() {
        let yy = y + 36.0 + i as f64 * row;
        let _ = writeln!(
            s,
            "<g transform=\"translate({x:.1},{yy:.1})\">{symbol}<text x=\"30\" y=\"4\" font-size=\"12\">{label}</text></g>"
        );
    }
    let _ = writeln!(
        s,
        "<g transform=\"translate({x:.1},{:.1})\"><rect x=\"4\" y=\"-6\" width=\"12\" height=\"12\" fill=\"#222\"/><text x=\"30\" y=\"4\" font-size=\"12\">depot</text></g>",
        y + 36.0 + entries.len() as f64 * row
    );
}
