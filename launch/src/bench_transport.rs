//! `tether bench transport`: what the network costs a tick. A raw Zenoh round trip between two
//! processes on loopback with the bus's own configuration (Block, RealTime, express, multicast
//! off), then lockstep `tether run` on the 100-target scenario, its ticks/s against the bound one
//! round trip per tick allows, and every process's peak RSS.

use crate::bench_online::HUNDRED;
use crate::cli::{BenchTransportArgs, PongArgs};
use crate::exit::CliError;
use protocol::Role;
use protocol::bus::{Bus, NetOptions};
use protocol::shell::{wait_for_tokens, wait_matched};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Body bytes of a ping; with the header the frame is [`ping_frame_len`] bytes.
const PING_BODY: usize = 40;

/// The encoded size of one ping frame (header included), as sent.
fn ping_frame_len(mission: &str) -> usize {
    let h = protocol::codec::Header {
        version: protocol::codec::PROTOCOL_VERSION,
        mission: mission.to_string(),
        sender: Role::World,
        instance: 1,
        seq: 1000,
        tick: 1000,
        sim_time: 0.0,
        part: None,
    };
    protocol::codec::encode(&h, &vec![0xA5u8; PING_BODY]).len()
}

fn infra(e: impl std::fmt::Display) -> CliError {
    CliError::Input(format!("benchmark transport: {e}"))
}

pub fn run(args: &BenchTransportArgs, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    let exe = std::env::current_exe().map_err(infra)?;
    let port = || protocol::loopback::free_port().map_err(infra);
    let (pa, pb) = (port()?, port()?);
    let mission = format!("bench-{}", std::process::id());
    let mut pong = Command::new(&exe)
        .args([
            "bench",
            "pong",
            "--mission",
            &mission,
            "--listen",
            &format!("tcp/127.0.0.1:{pb}"),
            "--connect",
            &format!("tcp/127.0.0.1:{pa}"),
        ])
        .args(["--count", &args.pings.to_string()])
        .env("TETHER_REPORT_RSS", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(infra)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(infra)?;
    let opts = NetOptions {
        mission: mission.clone(),
        listen: vec![format!("tcp/127.0.0.1:{pa}")],
        connect: vec![],
        zenoh_config: None,
    };
    let rtts = rt.block_on(ping(&opts, args.pings));
    let pong_err = {
        use std::io::Read;
        let mut s = String::new();
        let _ = pong.stderr.take().map(|mut e| e.read_to_string(&mut s));
        let _ = pong.wait();
        s
    };
    let p50 = report_round_trips(rtts?, &mission, out)?;
    let run = lockstep_run(&exe, p50, out)?;
    writeln!(out)?;
    writeln!(out, "peak RSS (goal <= 30 MB):")?;
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned() + &pong_err;
    for line in stderr
        .lines()
        .filter_map(|l| l.strip_prefix("peak_rss_kb "))
    {
        let mut it = line.split_whitespace();
        if let (Some(role), Some(kb)) = (it.next(), it.next().and_then(|k| k.parse::<f64>().ok())) {
            writeln!(out, "  {role:<12} {:.1} MB", kb / 1024.0)?;
        }
    }
    Ok(crate::exit::EXIT_OK)
}

/// Prints the round trips' percentiles; returns the median (s).
fn report_round_trips(
    mut rtts: Vec<f64>,
    mission: &str,
    out: &mut dyn std::io::Write,
) -> Result<f64, CliError> {
    rtts.sort_by(f64::total_cmp);
    let q = |p: f64| rtts[((rtts.len() - 1) as f64 * p) as usize];
    let (p50, p99) = (q(0.5), q(0.99));
    writeln!(
        out,
        "raw Zenoh round trip, two processes on loopback, {} pings of {} B frames:",
        rtts.len(),
        ping_frame_len(mission)
    )?;
    writeln!(
        out,
        "  p50 {:.1} us   p99 {:.1} us   (one tick needs one round trip: bound {:.0} ticks/s)",
        p50 * 1e6,
        p99 * 1e6,
        1.0 / p50
    )?;
    writeln!(out)?;
    Ok(p50)
}

/// Lockstep ticks/s of the full three-process run, against the round-trip bound `p50` (s).
fn lockstep_run(
    exe: &std::path::Path,
    p50: f64,
    out: &mut dyn std::io::Write,
) -> Result<std::process::Output, CliError> {
    let dir = std::env::temp_dir().join(format!("tether-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(infra)?;
    let scenario = dir.join("bench-100.toml");
    std::fs::write(&scenario, HUNDRED).map_err(infra)?;
    let start = Instant::now();
    let run = Command::new(exe)
        .arg("run")
        .arg(&scenario)
        .env("TETHER_REPORT_RSS", "1")
        .stdin(Stdio::null())
        .output()
        .map_err(infra)?;
    let _ = std::fs::remove_dir_all(&dir);
    let text = String::from_utf8_lossy(&run.stdout);
    let summary: serde_json::Value = serde_json::from_str(text.lines().last().unwrap_or("{}"))
        .map_err(|_| {
            infra(format!(
                "tether run gave no summary: {}",
                String::from_utf8_lossy(&run.stderr)
            ))
        })?;
    let ticks = summary["ticks"].as_f64().unwrap_or(0.0);
    let wall_ms = summary["wall_ms"].as_f64().unwrap_or(f64::NAN);
    let rate = ticks / (wall_ms / 1e3);
    writeln!(
        out,
        "lockstep tether run, 100 targets: {} ticks in {:.0} ms ({:.1} s with start-up): {:.0} ticks/s",
        ticks,
        wall_ms,
        start.elapsed().as_secs_f64(),
        rate
    )?;
    writeln!(
        out,
        "  ratio to the round-trip bound: {:.0} % (goal >= 50 %)",
        100.0 * rate * p50
    )?;
    Ok(run)
}

async fn ping(opts: &NetOptions, count: u64) -> Result<Vec<f64>, CliError> {
    let bus = Bus::open(opts, Role::World).await.map_err(infra)?;
    let k = bus.keys.clone();
    let mut pongs = bus
        .subscribe::<Vec<u8>>(k.bench_pong(), Role::Uav)
        .await
        .map_err(infra)?;
    let mut peers = protocol::shell::peers(&bus).await.map_err(infra)?;
    let mut pub_ = bus.publisher(k.bench_ping()).await.map_err(infra)?;
    bus.announce().await.map_err(infra)?;
    wait_for_tokens(&mut peers, &[Role::Uav], Duration::from_secs(20), &bus)
        .await
        .map_err(infra)?;
    wait_matched(&[&pub_], Duration::from_secs(20))
        .await
        .map_err(infra)?;
    let mut rtts = Vec::with_capacity(count as usize);
    let body = vec![0xA5u8; PING_BODY];
    for i in 0..count + 100 {
        let t0 = Instant::now();
        pub_.send(i, 0.0, &body).await.map_err(infra)?;
        match tokio::time::timeout(Duration::from_secs(5), pongs.recv_any()).await {
            Ok(Some(_)) => {}
            _ => return Err(infra("a pong did not come back within 5 s")),
        }
        if i >= 100 {
            rtts.push(t0.elapsed().as_secs_f64()); // the first 100 warm up
        }
    }
    bus.close().await;
    Ok(rtts)
}

/// The other end of the ping: echoes `count + 100` pings.
pub fn pong(args: &PongArgs) -> u8 {
    protocol::cli::run_process(async {
        let opts = args.net.options();
        let Ok(bus) = Bus::open(&opts, Role::Uav).await else {
            return protocol::exit::INFRA;
        };
        let k = bus.keys.clone();
        let (Ok(mut pings), Ok(mut peers), Ok(mut pub_)) = (
            bus.subscribe::<Vec<u8>>(k.bench_ping(), Role::World).await,
            protocol::shell::peers(&bus).await,
            bus.publisher(k.bench_pong()).await,
        ) else {
            return protocol::exit::INFRA;
        };
        if bus.announce().await.is_err()
            || wait_for_tokens(&mut peers, &[Role::World], Duration::from_secs(20), &bus)
                .await
                .is_err()
            || wait_matched(&[&pub_], Duration::from_secs(20))
                .await
                .is_err()
        {
            return protocol::exit::INFRA;
        }
        for _ in 0..args.count + 100 {
            match tokio::time::timeout(Duration::from_secs(5), pings.recv_any()).await {
                Ok(Some((h, body))) => {
                    if pub_.send(h.tick, 0.0, &body).await.is_err() {
                        return protocol::exit::INFRA;
                    }
                }
                _ => return protocol::exit::INFRA,
            }
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
        bus.close().await;
        protocol::shell::report_rss("pong");
        protocol::exit::OK
    })
}
