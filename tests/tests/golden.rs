//! Reference event logs, pinned by their SHA-256: the paper mission, the paper mission over a
//! faulty radio, and the paper mission under `tether` with its declared prior. A change that
//! moves any byte of these logs changes what a user's logs say; one that means to (a policy's
//! decisions, a new log line) re-pins the affected hash in the same commit and says why.

use sha2::{Digest, Sha256};
use tests::{out_dir, stderr, tether};

/// (name, `tether sim` arguments before `--events`, SHA-256 of the log).
const GOLDENS: [(&str, &[&str], &str); 3] = [
    (
        "paper",
        &["sim", "scenarios/paper.toml"],
        "3386cf1211a34d515f40e050bbd95d9045856f4091968b8a6e27072a9269a113",
    ),
    (
        "paper-radio",
        &["sim", "scenarios/paper-radio.toml"],
        "cd624eb47c481fee869b91aa540a3267ef27b6964e34efec6d8e67af30f2c4b3",
    ),
    (
        "paper-tether",
        &[
            "sim",
            "scenarios/paper.toml",
            "--policy",
            "tether",
            "--expected-cost",
            "7",
        ],
        "242509263c33fbf5cf23d60116d1699a0d2546b04230cf4a4523d5f4c1af1adf",
    ),
];

fn log_hash(args: &[&str], log: &std::path::Path) -> String {
    let mut argv = args.to_vec();
    argv.extend(["--events", log.to_str().expect("a UTF-8 path")]);
    let o = tether!(&argv);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    let bytes = std::fs::read(log).expect("the log was written");
    format!("{:x}", Sha256::digest(&bytes))
}

#[test]
fn the_reference_logs_are_byte_identical_to_their_goldens() {
    let dir = out_dir!("golden");
    let mut wrong = Vec::new();
    for (name, args, want) in GOLDENS {
        let got = log_hash(args, &dir.join(format!("{name}.jsonl")));
        if got != want {
            wrong.push(format!("{name}: {got} (pinned {want})"));
        }
    }
    assert!(
        wrong.is_empty(),
        "reference logs changed (kept in {}):\n{}",
        dir.display(),
        wrong.join("\n")
    );
}

#[test]
fn three_processes_in_lockstep_write_the_faulty_radio_golden() {
    let dir = out_dir!("golden");
    let (_, args, want) = GOLDENS[1];
    let run: Vec<&str> = std::iter::once("run")
        .chain(args[1..].iter().copied())
        .collect();
    assert_eq!(log_hash(&run, &dir.join("run-paper-radio.jsonl")), want);
}
