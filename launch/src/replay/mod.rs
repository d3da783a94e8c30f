//! `tether replay EVENTS.jsonl -o mission.html` (and `--html` on sim and run): one
//! self-contained HTML page that plays a mission back from its event log (docs/replay.md).
//!
//! The page is a template (page.html, page.css, replay.js, compiled in) with the mission
//! inlined as JSON: no network, no CDN, works from file://. Vehicle samples are thinned for
//! drawing (at most [`MAX_FRAMES`], every change of the UAV's mode kept); every other event is
//! kept.

use crate::exit::{CliError, EXIT_OK};
use crate::trace::Trace;
use protocol::UavMode;
use serde_json::{Value, json};
use std::path::Path;

/// Most vehicle samples drawn: enough for smooth motion at any speed, few enough that a
/// 50,000-tick log stays a page of a megabyte or two.
pub const MAX_FRAMES: usize = 6000;

const PAGE: &str = include_str!("page.html");
const CSS: &str = include_str!("page.css");
const JS: &str = include_str!("replay.js");

pub fn run(args: &crate::cli::ReplayArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    replay_file(&args.events, &args.out)?;
    writeln!(out, "wrote {}", args.out.display())?;
    Ok(EXIT_OK)
}

/// Reads a log file and writes its replay page.
pub fn replay_file(log: &Path, html: &Path) -> Result<(), CliError> {
    let trace = crate::trace::load(log)?;
    std::fs::write(html, page(&trace))
        .map_err(|e| CliError::Input(format!("cannot write {}: {e}", html.display())))
}

/// mm and ms are plenty for drawing.
fn r3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Which samples to draw: every `stride`-th, each one where the UAV's mode changes (and the one
/// before it), and the last.
fn frames(tr: &Trace) -> Vec<usize> {
    let n = tr.uav.len().min(tr.ugv.len());
    let stride = n.div_ceil(MAX_FRAMES).max(1);
    let mut keep = Vec::with_capacity(n / stride + 64);
    for i in 0..n {
        let change = i > 0 && tr.uav[i].mode != tr.uav[i - 1].mode;
        let before_change = i + 1 < n && tr.uav[i + 1].mode != tr.uav[i].mode;
        if i % stride == 0 || change || before_change || i + 1 == n {
            keep.push(i);
        }
    }
    keep
}

/// The mission as the page reads it (docs/replay.md).
pub fn mission_json(tr: &Trace) -> Value {
    let keep = frames(tr);
    let col = |f: &dyn Fn(usize) -> f64| -> Vec<f64> { keep.iter().map(|&i| r3(f(i))).collect() };
    let mode: Vec<u8> = keep
        .iter()
        .map(|&i| match tr.uav[i].mode {
            UavMode::Flying => 0,
            UavMode::Processing => 1,
            UavMode::Landed => 2,
        })
        .collect();
    let events: Vec<Value> = tr
        .events
        .iter()
        .map(|l| {
            let mut v = serde_json::to_value(&l.event).expect("an event serializes");
            let kind = v
                .as_object_mut()
                .and_then(|m| m.remove("kind"))
                .unwrap_or(Value::Null);
            json!([l.t, kind, v])
        })
        .collect();
    json!({
        "scenario": tr.scenario,
        "policy": tr.policy,
        "dt": tr.dt,
        "ticks": tr.uav.len(),
        "end": tr.end,
        "status": tr.status,
        "reason": tr.reason,
        "depot": tr.depot,
        "targets": tr.targets,
        "uav_speed": tr.uav_speed,
        "ugv_speed": tr.ugv_speed,
        "fuel_capacity": tr.fuel_capacity,
        "fuel_per_metre": tr.fuel_per_metre,
        "reserve": tr.reserve,
        "frames": {
            "t": col(&|i| tr.uav[i].t),
            "ux": col(&|i| tr.uav[i].x),
            "uy": col(&|i| tr.uav[i].y),
            "fuel": col(&|i| tr.uav[i].fuel),
            "mode": mode,
            "gx": col(&|i| tr.ugv[i].x),
            "gy": col(&|i| tr.ugv[i].y),
            "gh": col(&|i| tr.ugv[i].heading),
        },
        "events": events,
    })
}

/// Text that cannot end the `<script>` element it sits in, or open a comment.
fn script_safe(json: &str) -> String {
    // Both escapes are JSON's own (`\/`, `\u0021`): `<` only occurs inside strings.
    json.replace("</", "<\\/").replace("<!--", "<\\u0021--")
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Fills each marker of `template` (each there once) with its value in one pass, so a value
/// that happens to contain a marker (a scenario named `__JS__`) stays as it is.
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut at: Vec<(usize, &str, &str)> = values
        .iter()
        .filter_map(|&(m, v)| template.find(m).map(|i| (i, m, v)))
        .collect();
    at.sort_by_key(|a| a.0);
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut from = 0;
    for (i, m, v) in at {
        out.push_str(&template[from..i]);
        out.push_str(v);
        from = i + m.len();
    }
    out.push_str(&template[from..]);
    out
}

/// The page.
pub fn page(tr: &Trace) -> String {
    let data = script_safe(&mission_json(tr).to_string());
    fill(
        PAGE,
        &[
            ("__TITLE__", &html_escape(&tr.scenario)),
            ("__CSS__", CSS),
            ("__JS__", JS),
            ("__DATA__", &data),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_in_values_stay_put() {
        let t = "a __X__ b __Y__ c";
        assert_eq!(
            fill(t, &[("__Y__", "__X__"), ("__X__", "1")]),
            "a 1 b __X__ c"
        );
    }

    #[test]
    fn data_cannot_close_its_script() {
        let s = script_safe(r#"{"name":"</script><script>alert(1)</script><!--"}"#);
        assert!(!s.contains("</") && !s.contains("<!--"));
        let back: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back["name"], "</script><script>alert(1)</script><!--");
    }
}
