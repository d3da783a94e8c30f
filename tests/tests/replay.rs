//! The replay page in a real browser: headless Chromium loads the page `tether replay` writes,
//! from file://, with the page's self-test hook (#selftest): no script errors, play advances
//! the clock, scrubbing to the end shows every target done, clicking an event jumps there. A
//! screenshot goes to the test's output folder. Without Chromium the tests say SKIPPED, unless
//! `TETHER_REQUIRE_CHROMIUM=1` (set by .ci/run, which installs Debian's chromium).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use tests::{out_dir, stderr, stdout, tether};

/// The browser: $TETHER_CHROMIUM, or the first of the usual names on PATH.
fn chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("TETHER_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for name in ["chromium", "chromium-browser", "google-chrome", "chrome"] {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    if std::env::var("TETHER_REQUIRE_CHROMIUM").as_deref() == Ok("1") {
        panic!("Chromium is required (TETHER_REQUIRE_CHROMIUM=1) but not found on PATH");
    }
    eprintln!("SKIPPED: no Chromium found (set TETHER_CHROMIUM or install chromium)");
    None
}

/// Headless Chromium with the flags a closed network needs (no background connections) and a
/// fresh profile, on `url`.
fn browse(bin: &Path, profile: &str, extra: &[&str], url: &str) -> std::process::Output {
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = out_dir!("replay").join(format!("profile-{profile}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = Command::new(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", dir.display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs");
    let _ = std::fs::remove_dir_all(&dir);
    o
}

fn url(page: &Path, fragment: &str) -> String {
    format!(
        "file://{}#{fragment}",
        page.canonicalize().unwrap().display()
    )
}

/// Loads `page` with #selftest and returns the report the page wrote.
fn selftest(bin: &Path, page: &Path) -> Value {
    let o = browse(
        bin,
        "selftest",
        &["--virtual-time-budget=20000", "--dump-dom"],
        &url(page, "selftest&speed=100"),
    );
    let dom = stdout(&o);
    let start = dom
        .find("<pre id=\"selftest\">")
        .unwrap_or_else(|| panic!("no self-test in the DOM; chromium said: {}", stderr(&o)))
        + "<pre id=\"selftest\">".len();
    let end = dom[start..].find("</pre>").unwrap() + start;
    let text = dom[start..end]
        .replace("&amp;", "&")
        .replace("&lt;", "<")
        .replace("&gt;", ">");
    serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("the page did not finish its self-test ({e}): {text:?}"))
}

#[test]
fn the_paper_mission_replays_in_a_browser() {
    let Some(bin) = chromium() else { return };
    let page = out_dir!("replay").join("paper.html");
    let log = out_dir!("replay").join("paper.jsonl");
    let o = tether!(&[
        "sim",
        "scenarios/paper.toml",
        "--events",
        log.to_str().unwrap(),
        "--html",
        page.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // `tether replay` writes the same page from the log.
    let again = out_dir!("replay").join("paper-again.html");
    let o = tether!(&[
        "replay",
        log.to_str().unwrap(),
        "-o",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&page).unwrap(),
        std::fs::read(&again).unwrap()
    );

    let html = std::fs::read_to_string(&page).unwrap();
    // Self-contained: nothing to fetch (the SVG namespace is a name, not a request).
    for needle in ["src=", "href=", "https://", "@import", "fetch("] {
        assert!(!html.contains(needle), "the page refers to {needle}");
    }

    let r = selftest(&bin, &page);
    assert_eq!(r["errors"], serde_json::json!([]), "{r}");
    assert_eq!(r["advanced"], true, "play did not advance the clock: {r}");
    assert_eq!(r["at_end"], r["end"], "{r}");
    assert_eq!(r["states"]["done"], 10, "every target done at the end: {r}");
    assert_eq!(r["targets"], 10);
    assert_eq!(
        r["jumped"], r["jump_to"],
        "clicking an event jumps to it: {r}"
    );
    assert_eq!(r["listed"], r["events"], "every event listed: {r}");
    // Every event of the log but the vehicle samples is in the page.
    let kept = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .filter(|l| !l.contains("\"kind\":\"uav\"") && !l.contains("\"kind\":\"ugv\""))
        .count()
        - 1; // mission_start is the page's header
    assert_eq!(r["events"], kept);

    let shot = out_dir!("replay").join("replay.png");
    let _ = std::fs::remove_file(&shot);
    let o = browse(
        &bin,
        "shot",
        &[
            "--virtual-time-budget=5000",
            "--window-size=1400,900",
            &format!("--screenshot={}", shot.display()),
        ],
        &url(&page, "t=150"),
    );
    let png =
        std::fs::read(&shot).unwrap_or_else(|e| panic!("no screenshot ({e}): {}", stderr(&o)));
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 20_000,
        "{} bytes",
        png.len()
    );
    eprintln!("screenshot: {}", shot.display());
}

#[test]
fn a_hundred_target_log_stays_small_and_keeps_every_event() {
    let Some(bin) = chromium() else { return };
    let scen = tests::hundred_target_scenario(&out_dir!("replay"));
    let page = out_dir!("replay").join("hundred.html");
    let o = tether!(&[
        "sim",
        scen.to_str().unwrap(),
        "--html",
        page.to_str().unwrap(),
    ]);
    let s: Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    // The paper policy on 100 targets: tens of thousands of ticks, thousands of events.
    assert!(s["ticks"].as_u64().unwrap() > 30_000, "{s}");
    let size = std::fs::metadata(&page).unwrap().len();
    assert!(size < 4_000_000, "{size} bytes");
    let r = selftest(&bin, &page);
    assert_eq!(r["errors"], serde_json::json!([]), "{r}");
    assert_eq!(r["advanced"], true, "{r}");
    assert_eq!(r["states"]["done"], 100, "{r}");
    assert_eq!(r["listed"], r["events"]);
    assert!(r["events"].as_u64().unwrap() > 3000, "{r}");
}

#[test]
fn replay_refuses_what_is_not_a_mission_log() {
    let bad = out_dir!("replay").join("bad.jsonl");
    std::fs::write(&bad, "{\"t\":0.0,\"kind\":\"refuel_done\"}\n").unwrap();
    let html = out_dir!("replay").join("never.html");
    let o = tether!(&[
        "replay",
        bad.to_str().unwrap(),
        "-o",
        html.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("mission_start"), "{}", stderr(&o));
    assert!(!html.exists());
}
