//! `corridor campaign submit --engine slurm` on a real Slurm cluster: a single-node cluster on
//! localhost (its own munged, slurmctld and slurmd, every path and port in a temporary
//! directory, nothing of /etc/slurm or /run/munge used) runs a campaign of 20 runs as a job
//! array of 4 shards and a dependent merge job; the merged report equals a single-process
//! `corridor campaign` of the same seed and runs (wall-clock `timing` aside). Then one shard's
//! report is removed and another's cut short, `status` says so, and the same submission
//! resumes: only those two shards run again, and the merged report is the same.
//!
//! Needs `sbatch`, `slurmctld`, `slurmd` and `munged` (Debian: `slurmctld slurmd slurm-client
//! munge`, installed by `scripts/install-deps`). Without them the test tries to install them
//! when it runs as root with apt-get; otherwise it prints `skipped: …` and passes. Every wait
//! has a timeout, and every daemon it started is killed on drop, also when it fails.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const RUNS: &str = "20";
const SHARDS: &str = "4";
const SEED: &str = "21";
const CAP: &str = "1";
const BACKEND: &str = "sqp-rti";
/// The longest the cluster may take to come up, and a campaign to finish.
const START_TIMEOUT: Duration = Duration::from_secs(60);
const RUN_TIMEOUT: Duration = Duration::from_secs(240);

/// The programs the test needs, with the directories Debian installs them in.
const PROGRAMS: [&str; 6] = ["sbatch", "squeue", "sinfo", "slurmctld", "slurmd", "munged"];

fn find(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin", "/usr/bin"].map(PathBuf::from))
        .map(|d| d.join(program))
        .find(|p| p.is_file())
}

/// Installs Slurm and munge when running as root with apt-get; `Err` says why not.
fn install() -> Result<(), String> {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    if !root {
        return Err("not root, cannot install slurm".into());
    }
    let apt = find("apt-get").ok_or("no apt-get to install slurm with")?;
    let install = || {
        Command::new(&apt)
            .args(["install", "-y", "--no-install-recommends"])
            .args(["slurmctld", "slurmd", "slurm-client", "munge"])
            .env("DEBIAN_FRONTEND", "noninteractive")
            .stdout(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    let ok = install()
        || (Command::new(&apt)
            .arg("update")
            .stdout(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
            && install());
    if ok {
        Ok(())
    } else {
        Err("apt-get install slurmctld slurmd slurm-client munge failed".into())
    }
}

/// Waits until `done` holds, polling every 250 ms; `false` after `timeout`.
fn wait_for(timeout: Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if done() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(250));
    }
    done()
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

/// A single-node Slurm cluster in a directory; its daemons are killed on drop.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // The node daemon first, so that no job is started while the controller goes.
        for (_, child) in self.daemons.iter_mut().rev() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let mut cluster = Cluster {
            dir: dir.to_path_buf(),
            conf: dir.join("slurm.conf"),
            daemons: Vec::new(),
        };
        let munge = dir.join("munge");
        std::fs::create_dir_all(&munge).unwrap();
        let key = random_key();
        let key_file = munge.join("munge.key");
        std::fs::write(&key_file, key).unwrap();
        set_mode(&key_file, 0o600);
        set_mode(&munge, 0o755);
        let socket = munge.join("munge.socket");
        let mut munged = Command::new(find("munged").unwrap());
        munged
            .arg("--foreground")
            .arg("--force")
            .arg(format!("--socket={}", socket.display()))
            .arg(format!("--key-file={}", key_file.display()))
            .arg(format!("--pid-file={}", munge.join("munged.pid").display()))
            .arg(format!("--log-file={}", munge.join("munged.log").display()))
            .arg(format!(
                "--seed-file={}",
                munge.join("munged.seed").display()
            ));
        cluster.spawn("munged", munged);
        assert!(
            wait_for(START_TIMEOUT, || socket.exists()),
            "munged did not create its socket: {}",
            cluster.logs()
        );
        std::fs::write(&cluster.conf, slurm_conf(dir, &socket)).unwrap();
        for dir in ["state", "spool"] {
            std::fs::create_dir_all(cluster.dir.join(dir)).unwrap();
        }
        let mut ctld = Command::new(find("slurmctld").unwrap());
        ctld.arg("-D").arg("-f").arg(&cluster.conf);
        cluster.spawn("slurmctld", ctld);
        let mut slurmd = Command::new(find("slurmd").unwrap());
        slurmd
            .arg("-D")
            .arg("-N")
            .arg("localhost")
            .arg("-f")
            .arg(&cluster.conf);
        cluster.spawn("slurmd", slurmd);
        let up = wait_for(START_TIMEOUT, || {
            let out = cluster.run("sinfo", &["-h", "-o", "%T"]);
            out.status.success() && String::from_utf8_lossy(&out.stdout).trim() == "idle"
        });
        assert!(up, "the node did not come up: {}", cluster.logs());
        cluster
    }

    fn spawn(&mut self, name: &'static str, mut cmd: Command) {
        let log = |what: &str| std::fs::File::create(self.dir.join(format!("{name}.{what}")));
        cmd.env("SLURM_CONF", &self.conf)
            .stdin(Stdio::null())
            .stdout(log("out").unwrap())
            .stderr(log("err").unwrap());
        let child = cmd
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        self.daemons.push((name, child));
    }

    /// Runs a Slurm client (`sinfo`, `squeue`) against this cluster.
    fn run(&self, program: &str, args: &[&str]) -> Output {
        Command::new(find(program).unwrap())
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .output()
            .unwrap()
    }

    /// Runs `corridor` with this cluster's configuration (what `sbatch` reads).
    fn corridor(&self, args: &[&str]) -> Output {
        let path = std::env::var_os("PATH").unwrap_or_default();
        let mut dirs: Vec<PathBuf> = std::env::split_paths(&path).collect();
        dirs.extend(find("sbatch").and_then(|p| p.parent().map(Path::to_path_buf)));
        Command::new(env!("CARGO_BIN_EXE_corridor"))
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .env("PATH", std::env::join_paths(dirs).unwrap())
            .output()
            .unwrap()
    }

    /// The daemons' logs, for a failure message.
    fn logs(&self) -> String {
        let mut text = String::new();
        for name in [
            "munged.err",
            "slurmctld.err",
            "slurmd.err",
            "slurmctld.log",
            "slurmd.log",
        ] {
            let body = std::fs::read_to_string(self.dir.join(name)).unwrap_or_default();
            let tail: Vec<&str> = body.lines().rev().take(15).collect();
            text += &format!("\n--- {name}\n");
            for line in tail.into_iter().rev() {
                text += line;
                text += "\n";
            }
        }
        text
    }
}

/// A munge key: 1024 random bytes (what `mungekey` makes).
fn random_key() -> Vec<u8> {
    use std::io::Read as _;
    let mut key = vec![0; 1024];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut key))
        .expect("random bytes for the munge key");
    key
}

fn set_mode(path: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).unwrap();
}

/// `slurm.conf` of a single node on localhost: free ports, no cgroups, no accounting, every
/// file in `dir`.
fn slurm_conf(dir: &Path, socket: &Path) -> String {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let d = dir.display();
    format!(
        "ClusterName=corridortest\n\
         SlurmctldHost=localhost\n\
         SlurmctldPort={}\n\
         SlurmdPort={}\n\
         SlurmUser=root\n\
         SlurmdUser=root\n\
         AuthType=auth/munge\n\
         AuthInfo=socket={}\n\
         CredType=cred/munge\n\
         MailProg=/bin/true\n\
         StateSaveLocation={d}/state\n\
         SlurmdSpoolDir={d}/spool\n\
         SlurmctldPidFile={d}/slurmctld.pid\n\
         SlurmdPidFile={d}/slurmd.pid\n\
         SlurmctldLogFile={d}/slurmctld.log\n\
         SlurmdLogFile={d}/slurmd.log\n\
         ProctrackType=proctrack/linuxproc\n\
         TaskPlugin=task/none\n\
         JobAcctGatherType=jobacct_gather/none\n\
         AccountingStorageType=accounting_storage/none\n\
         SchedulerType=sched/builtin\n\
         SelectType=select/cons_tres\n\
         SelectTypeParameters=CR_CPU\n\
         MpiDefault=none\n\
         ReturnToService=2\n\
         NodeName=localhost NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
         PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n",
        free_port(),
        free_port(),
        socket.display()
    )
}

/// The id after `label: ` in `corridor campaign submit`'s output.
fn job_id(stdout: &str, label: &str) -> Option<String> {
    stdout
        .lines()
        .find_map(|l| l.strip_prefix(label))
        .map(|id| id.trim().to_string())
}

/// Submits the campaign into `out` and waits for its merge job to finish.
fn submit_and_wait(cluster: &Cluster, out: &Path) -> String {
    let out_s = out.to_string_lossy();
    let output = cluster.corridor(&[
        "campaign",
        "submit",
        "--engine",
        "slurm",
        "--partition",
        "test",
        "--time-limit",
        "10",
        "--shards",
        SHARDS,
        "--runs",
        RUNS,
        "--seed",
        SEED,
        "--max-duration",
        CAP,
        "--backend",
        BACKEND,
        "--out",
        &out_s,
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(0), "{stdout}\n{stderr}");
    let merge = job_id(&stdout, "merge job:").expect("a merge job id");
    let finished = wait_for(RUN_TIMEOUT, || {
        let q = cluster.run("squeue", &["-h", "-o", "%i"]);
        q.status.success() && String::from_utf8_lossy(&q.stdout).trim().is_empty()
    });
    let logs = || {
        let mut text = cluster.logs();
        if let Ok(entries) = std::fs::read_dir(out.join("slurm-logs")) {
            for e in entries.flatten() {
                text += &format!(
                    "\n--- {}\n{}",
                    e.path().display(),
                    std::fs::read_to_string(e.path()).unwrap_or_default()
                );
            }
        }
        text
    };
    assert!(finished, "the jobs did not finish in time: {}", logs());
    assert!(
        out.join("campaign.json").is_file(),
        "merge job {merge} wrote no report: {}",
        logs()
    );
    stdout
}

#[test]
fn a_slurm_campaign_equals_the_single_process_one_and_resumes() {
    if PROGRAMS.iter().any(|p| find(p).is_none()) {
        if let Err(why) = install() {
            println!("skipped: no Slurm ({}; {why})", PROGRAMS.join(", "));
            return;
        }
    }
    if let Some(missing) = PROGRAMS.iter().find(|p| find(p).is_none()) {
        println!("skipped: {missing} is missing after installing Slurm");
        return;
    }
    let dir = scratch("slurm");
    let cluster = Cluster::start(&dir.join("cluster"));

    let whole = dir.join("whole");
    let whole_s = whole.to_string_lossy();
    let single = corridor(&[
        "campaign",
        "--runs",
        RUNS,
        "--seed",
        SEED,
        "--max-duration",
        CAP,
        "--backend",
        BACKEND,
        "--out",
        &whole_s,
    ]);
    assert!(
        matches!(single.status.code(), Some(0 | 3)),
        "{:?}",
        text(&single)
    );
    let expected = without_timing(&campaign_report(&whole));

    let out = dir.join("campaign");
    let stdout = submit_and_wait(&cluster, &out);
    assert!(job_id(&stdout, "array job:").is_some(), "{stdout}");
    assert!(stdout.contains("4 of 4 shards to run"), "{stdout}");
    assert_eq!(without_timing(&campaign_report(&out)), expected);

    // Shard 2 never finished, shard 1's report was cut short: status says so, and the same
    // submission runs only those two.
    let shard = |k: u64| out.join(format!("shards/shard-{k}-of-4/campaign.json"));
    std::fs::remove_file(shard(2)).unwrap();
    let text1 = std::fs::read(shard(1)).unwrap();
    std::fs::write(shard(1), &text1[..text1.len() / 3]).unwrap();
    std::fs::remove_file(out.join("campaign.json")).unwrap();
    let kept = std::fs::read(shard(0)).unwrap();
    let status = cluster.corridor(&["campaign", "status", &out.to_string_lossy()]);
    let (status_out, status_err) = text(&status);
    assert_eq!(status.status.code(), Some(4), "{status_out}\n{status_err}");
    assert!(
        status_out.contains("done 2, missing 1, corrupt 1"),
        "{status_out}"
    );

    let stdout = submit_and_wait(&cluster, &out);
    assert!(stdout.contains("2 of 4 shards to run"), "{stdout}");
    let array = std::fs::read_to_string(out.join("campaign.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --array=1-2"), "{array}");
    assert_eq!(std::fs::read(shard(0)).unwrap(), kept, "shard 0 not rerun");
    assert_eq!(without_timing(&campaign_report(&out)), expected);
    let status = cluster.corridor(&["campaign", "status", &out.to_string_lossy()]);
    assert_eq!(status.status.code(), Some(0), "{:?}", text(&status));

    drop(cluster);
    std::fs::remove_dir_all(&dir).unwrap();
}
