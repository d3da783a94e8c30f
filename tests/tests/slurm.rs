//! The study on a real Slurm: a one-node cluster started inside the test (munged, slurmctld,
//! slurmd), a 3-task array of a small study from examples/slurm/sweep.sbatch, the merge job
//! after it (examples/slurm/merge.sbatch), and the merged files byte-identical to the same
//! study flown on one machine. Runs when `TETHER_REQUIRE_SLURM=1` (set by .ci/run, which
//! installs Slurm and munge); skipped with a message otherwise. Every daemon it starts is
//! stopped when the test ends, pass or fail.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};
use tests::{bin, free_port, out_dir, stderr, stdout, workspace_root};

/// The grid of the study the array flies.
const GRID: [&str; 10] = [
    "--targets",
    "10,20",
    "--capacity",
    "100",
    "--ratio",
    "0.5,1",
    "--seeds",
    "3",
    "--policy",
    "paper,tether",
];

fn required() -> bool {
    if std::env::var("TETHER_REQUIRE_SLURM").as_deref() == Ok("1") {
        return true;
    }
    eprintln!(
        "SKIPPED: the Slurm test runs with TETHER_REQUIRE_SLURM=1 (as root, with slurmctld, slurmd, slurm-client and munge installed; .ci/run does it)"
    );
    false
}

/// The daemons this test started, stopped on drop by the pids it holds: SIGTERM, then SIGKILL
/// for any still there after 5 s; munged (a forking daemon) by `munged --stop`.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
    munged: bool,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for (_, c) in &self.daemons {
            let _ = Command::new("kill")
                .args(["-TERM", &c.id().to_string()])
                .status();
        }
        let deadline = Instant::now() + Duration::from_secs(5);
        for (name, c) in &mut self.daemons {
            while c.try_wait().ok().flatten().is_none() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(50));
            }
            if c.try_wait().ok().flatten().is_none() {
                eprintln!("{name} did not stop on SIGTERM; killing it");
                let _ = c.kill();
                let _ = c.wait();
            }
        }
        if self.munged {
            let _ = Command::new("runuser")
                .args(["-u", "munge", "--", "munged", "--stop"])
                .status();
        }
    }
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("the command runs")
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        for sub in ["state", "spool", "log"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        let conf = dir.join("slurm.conf");
        let mut cluster = Cluster {
            dir: dir.to_path_buf(),
            conf: conf.clone(),
            daemons: Vec::new(),
            munged: false,
        };
        cluster.start_munge();
        std::fs::write(&conf, slurm_conf(dir)).unwrap();
        for (name, exe) in [("slurmctld", "slurmctld"), ("slurmd", "slurmd")] {
            let child = Command::new(exe)
                .arg("-D")
                .env("SLURM_CONF", &conf)
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(std::fs::File::create(dir.join(format!("log/{name}.out"))).unwrap())
                .spawn()
                .unwrap_or_else(|e| panic!("{exe} starts: {e}"));
            cluster.daemons.push((name, child));
        }
        cluster.wait_idle();
        cluster
    }

    /// Starts munged unless one already answers (then it is not ours to stop).
    fn start_munge(&mut self) {
        let answers = || {
            Command::new("sh")
                .args(["-c", "munge -n | unmunge"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        };
        if answers() {
            return;
        }
        std::fs::create_dir_all("/run/munge").unwrap();
        assert!(
            run(Command::new("chown").args(["munge:munge", "/run/munge"]))
                .status
                .success()
        );
        let o = run(Command::new("runuser").args(["-u", "munge", "--", "munged"]));
        assert!(o.status.success(), "munged starts: {}", stderr(&o));
        self.munged = true;
        let deadline = Instant::now() + Duration::from_secs(10);
        while !answers() {
            assert!(Instant::now() < deadline, "munged did not answer in 10 s");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn slurm(&self, exe: &str) -> Command {
        let mut c = Command::new(exe);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Polls sinfo until the node is idle (30 s at most), showing the logs if it never is.
    fn wait_idle(&self) {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let o = run(self.slurm("sinfo").args(["-h", "-o", "%T"]));
            if stdout(&o).trim() == "idle" {
                return;
            }
            if Instant::now() >= deadline {
                panic!(
                    "the node is not idle after 30 s (sinfo: {:?} {:?}); slurmctld log:\n{}\nslurmd log:\n{}",
                    stdout(&o),
                    stderr(&o),
                    self.log("slurmctld"),
                    self.log("slurmd")
                );
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.dir.join(format!("log/{name}.log"))).unwrap_or_default()
    }

    /// Submits `script` with `args`; returns the job id.
    fn sbatch(
        &self,
        flags: &[&str],
        script: &Path,
        args: &[&str],
        env: &[(&str, &Path)],
    ) -> String {
        let mut c = self.slurm("sbatch");
        c.arg("--parsable").args(flags).arg(script).args(args);
        for (k, v) in env {
            c.env(k, v);
        }
        let o = run(&mut c);
        assert!(o.status.success(), "sbatch: {}", stderr(&o));
        stdout(&o).trim().split(';').next().unwrap().to_string()
    }

    /// Waits until none of `jobs` is queued or running (120 s at most).
    fn wait_done(&self, jobs: &[&str]) {
        let deadline = Instant::now() + Duration::from_secs(120);
        loop {
            let o = run(self.slurm("squeue").args(["-h", "-j", &jobs.join(",")]));
            if o.status.success() && stdout(&o).trim().is_empty() {
                return;
            }
            assert!(
                Instant::now() < deadline,
                "jobs {jobs:?} still queued after 120 s: {}\n{}",
                stdout(&o),
                self.log("slurmctld")
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

fn slurm_conf(dir: &Path) -> String {
    let node = run(Command::new("slurmd").arg("-C"));
    let node = stdout(&node).lines().next().unwrap_or_default().to_string();
    assert!(node.starts_with("NodeName="), "slurmd -C: {node:?}");
    let host = node
        .split_whitespace()
        .next()
        .and_then(|n| n.strip_prefix("NodeName="))
        .unwrap()
        .to_string();
    let d = dir.display();
    format!(
        "ClusterName=tethertest
SlurmctldHost={host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/pgid
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MailProg=/bin/true
ReturnToService=2
SlurmctldPort={}
SlurmdPort={}
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={d}/log/slurmctld.log
SlurmdLogFile={d}/log/slurmd.log
{node} NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=tether Nodes=ALL Default=YES MaxTime=INFINITE State=UP
",
        free_port(),
        free_port()
    )
}

#[test]
fn a_job_array_and_its_merge_give_the_files_of_one_machine() {
    if !required() {
        return;
    }
    let root = out_dir!("slurm");
    let _ = std::fs::remove_dir_all(&root);
    let root = out_dir!("slurm");
    let started = Instant::now();
    let cluster = Cluster::start(&root.join("cluster"));
    let jobs = root.join("jobs");
    std::fs::create_dir_all(&jobs).unwrap();
    let study = root.join("study");
    let tether = PathBuf::from(bin!());
    let env = [("TETHER", tether.as_path()), ("OUT", study.as_path())];
    let chdir = jobs.to_str().unwrap();
    let examples = workspace_root().join("examples/slurm");
    let array = cluster.sbatch(
        &["--array=0-2", "--cpus-per-task=1", "-D", chdir],
        &examples.join("sweep.sbatch"),
        &GRID,
        &env,
    );
    let after = format!("--dependency=afterok:{array}");
    let merge = cluster.sbatch(
        &[&after, "-D", chdir],
        &examples.join("merge.sbatch"),
        &[],
        &env,
    );
    cluster.wait_done(&[&array, &merge]);
    eprintln!(
        "cluster up, 3-task array and merge done in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    let job_logs = || {
        std::fs::read_dir(&jobs)
            .map(|d| {
                d.flatten()
                    .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
                    .collect::<Vec<_>>()
                    .join("\n")
            })
            .unwrap_or_default()
    };
    let merged = study.join("merged");
    assert!(
        merged.join("runs.csv").exists(),
        "no merged study; job output:\n{}",
        job_logs()
    );
    let single = root.join("single");
    let mut args: Vec<&str> = vec!["sweep"];
    args.extend(GRID);
    args.extend(["--out", single.to_str().unwrap()]);
    let o = tests::tether!(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for f in ["study.json", "runs.csv", "summary.csv", "paired.csv"] {
        assert_eq!(
            std::fs::read(merged.join(f)).unwrap(),
            std::fs::read(single.join(f)).unwrap(),
            "{f}: the merged array differs from one machine's study"
        );
    }
    for k in 0..3 {
        let s = std::fs::read_to_string(study.join(format!("task-{k}/study.json"))).unwrap();
        assert!(s.contains(&format!("\"shard\": \"{}/3\"", k + 1)), "{s}");
    }
    drop(cluster);
}
