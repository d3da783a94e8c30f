//! A mission over QUIC with mutual TLS, configured through `--zenoh-config` with the files of
//! `examples/tls/` (their certificate paths pointed at certificates made at test time). A
//! process without valid credentials — no client certificate, one from another CA, or plain
//! TCP — can neither join nor inject: it hears nothing, nothing it sends is even counted as
//! rejected, and the mission's log is unchanged (docs/security.md).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tests::{Host, Mission, bin, free_port, run_cli, stdout};

fn dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("tls");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A CA, and a certificate for `names` signed by it: (ca.pem, [(cert.pem, key.pem)]).
fn pki(tag: &str, nodes: &[&str]) -> (PathBuf, Vec<(PathBuf, PathBuf)>) {
    use rcgen::{BasicConstraints, CertificateParams, DnType, IsCa, KeyPair};
    let ca_key = KeyPair::generate().unwrap();
    let mut ca_params = CertificateParams::new(Vec::<String>::new()).unwrap();
    ca_params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    ca_params
        .distinguished_name
        .push(DnType::CommonName, format!("tether test CA {tag}"));
    let ca = ca_params.self_signed(&ca_key).unwrap();
    let ca_path = dir().join(format!("{tag}-ca.pem"));
    std::fs::write(&ca_path, ca.pem()).unwrap();
    let mut out = Vec::new();
    for n in nodes {
        let key = KeyPair::generate().unwrap();
        let mut p =
            CertificateParams::new(vec!["127.0.0.1".to_string(), "localhost".to_string()]).unwrap();
        p.distinguished_name.push(DnType::CommonName, n.to_string());
        let cert = p.signed_by(&key, &ca, &ca_key).unwrap();
        let (c, k) = (
            dir().join(format!("{tag}-{n}.pem")),
            dir().join(format!("{tag}-{n}-key.pem")),
        );
        std::fs::write(&c, cert.pem()).unwrap();
        std::fs::write(&k, key.serialize_pem()).unwrap();
        out.push((c, k));
    }
    (ca_path, out)
}

/// `examples/tls/<role>.json5` with its certificates at `ca` and `cert`.
fn example_config(role: &str, ca: &Path, cert: &(PathBuf, PathBuf)) -> PathBuf {
    let text =
        std::fs::read_to_string(tests::workspace_root().join(format!("examples/tls/{role}.json5")))
            .unwrap()
            .replace(
                "\"certs/ca.pem\"",
                &format!("{:?}", ca.display().to_string()),
            )
            .replace(
                &format!("\"certs/{role}.pem\""),
                &format!("{:?}", cert.0.display().to_string()),
            )
            .replace(
                &format!("\"certs/{role}-key.pem\""),
                &format!("{:?}", cert.1.display().to_string()),
            );
    assert!(!text.contains("certs/"), "every path replaced: {text}");
    let p = dir().join(format!("{role}.json5"));
    std::fs::write(&p, text).unwrap();
    p
}

/// A peer configuration with mutual TLS (for the intruders).
fn tls_config(name: &str, ca: &Path, cert: Option<&(PathBuf, PathBuf)>) -> PathBuf {
    let mine = cert
        .map(|(c, k)| {
            format!(
                "listen_certificate: {c:?}, listen_private_key: {k:?}, connect_certificate: {c:?}, connect_private_key: {k:?},"
            )
        })
        .unwrap_or_default();
    let text = format!(
        "{{ mode: \"peer\", scouting: {{ multicast: {{ enabled: false }} }},\n  transport: {{ link: {{ tls: {{ root_ca_certificate: {ca:?}, {mine} enable_mtls: true, verify_name_on_connect: true }} }} }} }}\n"
    );
    let p = dir().join(format!("{name}.json5"));
    std::fs::write(&p, text).unwrap();
    p
}

fn tls_host() -> Host {
    Host {
        wrap: Vec::new(),
        endpoint: format!("quic/127.0.0.1:{}", free_port()),
    }
}

fn s(x: &str) -> String {
    x.to_string()
}

/// What an intruder heard of the mission: (telemetry samples, samples on its other keys). It
/// puts forged frames on the keys of `forge` (suffixes under `tether/<mission>/`) meanwhile.
async fn intrude(
    config: Option<&Path>,
    connect: &str,
    mission: &str,
    forge: &[&str],
    until: impl Fn() -> bool,
) -> (usize, usize) {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let mut c = match config {
        Some(p) => zenoh::Config::from_file(p).unwrap(),
        None => {
            let mut c = zenoh::Config::default();
            c.insert_json5("mode", "\"peer\"").unwrap();
            c.insert_json5("scouting/multicast/enabled", "false")
                .unwrap();
            c
        }
    };
    c.insert_json5("connect/endpoints", &format!("[{connect:?}]"))
        .unwrap();
    let session = zenoh::open(c).await.unwrap();
    // A frame the key's receivers would decode if it arrived.
    let forged = |key: &str| {
        let sender = match key.split('/').next() {
            Some("uav") => protocol::Role::Uav,
            Some("ugv") => protocol::Role::Ugv,
            _ => protocol::Role::World,
        };
        protocol::codec::encode(&tests::forged_header(mission, sender), &b"forged".to_vec())
    };
    let frames: Vec<(String, Vec<u8>)> = forge
        .iter()
        .map(|k| (format!("tether/{mission}/{k}"), forged(k)))
        .collect();
    // What it hears (its own puts come back to it locally: not counted). Under access control
    // a subscription wider than telemetry is refused whole, so telemetry has its own.
    let (tele, other) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
    let own: Vec<Vec<u8>> = frames.iter().map(|(_, b)| b.clone()).collect();
    let o = other.clone();
    let _all = session
        .declare_subscriber(format!("tether/{mission}/**"))
        .callback(move |sample| {
            let bytes = sample.payload().to_bytes();
            let key = sample.key_expr().as_str();
            if !key.contains("/telemetry/") && !own.iter().any(|b| b.as_slice() == bytes.as_ref()) {
                o.fetch_add(1, Ordering::Relaxed);
            }
        })
        .await
        .unwrap();
    let t = tele.clone();
    let _tele = session
        .declare_subscriber(format!("tether/{mission}/telemetry/**"))
        .callback(move |_| {
            t.fetch_add(1, Ordering::Relaxed);
        })
        .await
        .unwrap();
    let start = Instant::now();
    while !until() && start.elapsed() < Duration::from_secs(120) {
        for (key, bytes) in &frames {
            let _ = session.put(key, bytes.clone()).await;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let got = (tele.load(Ordering::Relaxed), other.load(Ordering::Relaxed));
    let _ = session.close().await;
    got
}

/// Every key a mission process decodes.
const MISSION_KEYS: [&str; 9] = [
    "uav/cmd",
    "ugv/cmd",
    "uav/site",
    "ugv/status",
    "uav/join",
    "world/obs/uav",
    "world/spec",
    "world/end",
    "world/taken",
];

#[test]
fn a_mission_over_mutual_tls_completes_and_intruders_get_nothing_in() {
    let (ca, certs) = pki("good", &["world", "uav", "ugv", "observer"]);
    let (rogue_ca, rogue) = pki("rogue", &["intruder"]);
    let cfg: Vec<PathBuf> = ["world", "uav", "ugv"]
        .iter()
        .zip(&certs)
        .map(|(n, c)| example_config(n, &ca, c))
        .collect();
    let hosts = [tls_host(), tls_host(), tls_host()];
    let mission = format!("tls-{}", std::process::id());
    let log = dir().join("tls.jsonl");
    let sc = dir().join("tls60.toml");
    let paper =
        std::fs::read_to_string(tests::workspace_root().join("scenarios/paper.toml")).unwrap();
    let (a, b) = (
        paper.find("points = [").unwrap(),
        paper.find("]\n\n[processing]").unwrap() + 2,
    );
    std::fs::write(&sc, format!("{}random = 60{}", &paper[..a], &paper[b..])).unwrap();

    // Each process gets its own config (its own certificate).
    let spawn = |i: usize, args: Vec<String>| {
        let mut c = std::process::Command::new(bin!());
        c.args(args)
            .args([
                "--mission",
                &mission,
                "--zenoh-config",
                cfg[i].to_str().unwrap(),
            ])
            .current_dir(tests::workspace_root())
            .stdout(if i == 0 {
                std::process::Stdio::piped()
            } else {
                std::process::Stdio::null()
            })
            .stderr(std::process::Stdio::piped());
        c.spawn().unwrap()
    };
    let ep = |i: usize| hosts[i].endpoint.clone();
    let m = Mission {
        world: spawn(
            0,
            vec![
                s("world"),
                s(sc.to_str().unwrap()),
                s("--listen"),
                ep(0),
                s("--events"),
                s(log.to_str().unwrap()),
            ],
        ),
        uav: spawn(
            1,
            vec![
                s("agent"),
                s("uav"),
                s("--listen"),
                ep(1),
                s("--connect"),
                ep(0),
            ],
        ),
        ugv: spawn(
            2,
            vec![
                s("agent"),
                s("ugv"),
                s("--listen"),
                ep(2),
                s("--connect"),
                ep(0),
                s("--connect"),
                ep(1),
            ],
        ),
    };
    let Mission {
        mut world,
        uav,
        ugv,
    } = m;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    // Intruders at once, while the mission runs: no certificate, another CA's, plain TCP (on
    // the TLS port); the observer's certificate, and the uav's, forging what is not theirs.
    let no_cert = tls_config("nocert", &ca, None);
    let observer = example_config("observer", &ca, &certs[3]);
    let other_ca = tls_config("rogue", &rogue_ca, Some(&rogue[0]));
    let uav_thief = tls_config("uav-thief", &ca, Some(&certs[1]));
    let not_uavs: Vec<&str> = MISSION_KEYS
        .iter()
        .copied()
        .filter(|k| !k.starts_with("uav/"))
        .collect();
    let tcp = ep(0).replace("quic/", "tcp/");
    let world_done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let heard = rt.block_on(async {
        let wd = world_done.clone();
        let watcher = tokio::spawn(async move {
            while world.try_wait().unwrap().is_none() {
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            wd.store(true, std::sync::atomic::Ordering::Relaxed);
            world
        });
        let done = || world_done.load(std::sync::atomic::Ordering::Relaxed);
        let tls = ep(0);
        let (a, b, c, d, e) = tokio::join!(
            intrude(Some(&no_cert), &tls, &mission, &MISSION_KEYS, done),
            intrude(Some(&other_ca), &tls, &mission, &MISSION_KEYS, done),
            intrude(None, &tcp, &mission, &MISSION_KEYS, done),
            intrude(Some(&observer), &tls, &mission, &MISSION_KEYS, done),
            intrude(Some(&uav_thief), &tls, &mission, &not_uavs, done),
        );
        (a, b, c, d, e, watcher.await.unwrap())
    });
    let (h1, h2, h3, obs, thief, world) = heard;
    let outs = Mission { world, uav, ugv }.finish(Duration::from_secs(30));
    tests::assert_all_completed(&outs);
    let wo = &outs[0];
    assert_eq!(
        (h1, h2, h3),
        ((0, 0), (0, 0), (0, 0)),
        "intruders heard nothing"
    );
    // The observer's certificate reads telemetry and nothing else, so its setup works.
    assert!(obs.0 > 100, "the observer hears the telemetry ({obs:?})");
    assert_eq!(obs.1, 0, "and nothing but the telemetry");
    assert!(
        thief.0 + thief.1 > 0,
        "the uav certificate is in the mission ({thief:?})"
    );
    let sum: serde_json::Value = serde_json::from_str(stdout(wo).lines().last().unwrap()).unwrap();
    assert_eq!(
        sum["rejected"],
        serde_json::json!({"oversized":0,"garbage":0,"version":0,"mission":0,"role":0,"replay":0,"instance":0}),
        "nothing an intruder or another role's certificate sent even reached a decoder"
    );
    let sim = dir().join("tls-sim.jsonl");
    let o = run_cli(
        bin!(),
        &[
            "sim",
            sc.to_str().unwrap(),
            "--events",
            sim.to_str().unwrap(),
        ],
    );
    assert!(o.status.code().is_some_and(|c| c <= 1));
    assert!(
        std::fs::read(&log).unwrap() == std::fs::read(&sim).unwrap(),
        "the TLS mission's log equals tether sim's"
    );
}

/// The access control of the three example configurations is one block, the same in each.
#[test]
fn the_example_configurations_share_one_access_control() {
    let block = |role: &str| {
        let text = std::fs::read_to_string(
            tests::workspace_root().join(format!("examples/tls/{role}.json5")),
        )
        .unwrap();
        let at = text
            .find("  // Roles bound to certificates")
            .expect("the block");
        text[at..].to_string()
    };
    assert_eq!(block("world"), block("uav"));
    assert_eq!(block("world"), block("ugv"));
    for role in ["world", "uav", "ugv", "observer"] {
        let p = tests::workspace_root().join(format!("examples/tls/{role}.json5"));
        zenoh::Config::from_file(&p).unwrap_or_else(|e| panic!("{role}.json5: {e}"));
    }
}
