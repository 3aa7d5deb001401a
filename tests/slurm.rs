//! A sharded sweep on a real Slurm: a single-node cluster (munged, slurmctld, slurmd from
//! Debian's slurm-wlm and munge, which scripts/test installs) configured under a temporary
//! folder on loopback ports, the shipped job-array and merge scripts submitted with sbatch,
//! and the merged CSV compared byte for byte with the single-process sweep. Every daemon the
//! test starts is stopped by its process id, on success and on failure. Under CI a missing
//! Slurm is a failure, not a skip.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The daemons started, stopped by pid when dropped (whatever the test's outcome).
struct Cluster {
    dir: tempfile::TempDir,
    pid_files: Vec<PathBuf>,
}

impl Cluster {
    fn conf(&self) -> PathBuf {
        self.dir.path().join("slurm.conf")
    }
    fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }
    fn run(&self, cmd: &str, args: &[&str]) -> (bool, String, String) {
        let o = Command::new(cmd)
            .args(args)
            .env("SLURM_CONF", self.conf())
            .output()
            .unwrap_or_else(|e| panic!("{cmd}: {e}"));
        (
            o.status.success(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    }
    fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.path(name)).unwrap_or_default()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let pids: Vec<i32> = self
            .pid_files
            .iter()
            .filter_map(|f| std::fs::read_to_string(f).ok())
            .filter_map(|s| s.trim().parse().ok())
            .collect();
        for &pid in &pids {
            unsafe {
                libc::kill(pid, libc::SIGTERM);
            }
        }
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(10)
            && pids.iter().any(|&p| unsafe { libc::kill(p, 0) } == 0)
        {
            std::thread::sleep(Duration::from_millis(100));
        }
        for &pid in &pids {
            if unsafe { libc::kill(pid, 0) } == 0 {
                unsafe {
                    libc::kill(pid, libc::SIGKILL);
                }
            }
        }
    }
}

/// A port nothing listens on now (bound and released).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn wait_for(what: &str, secs: u64, mut ok: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(secs) {
        if ok() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(250));
    }
    eprintln!("timed out after {secs} s waiting for {what}");
    false
}

fn start_cluster() -> Cluster {
    let dir = tempfile::Builder::new()
        .prefix("wb-slurm")
        .tempdir()
        .unwrap();
    let d = dir.path().to_path_buf();
    // The folder must be reachable by the munge user.
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o755)).unwrap();
    let mut cluster = Cluster {
        dir,
        pid_files: Vec::new(),
    };
    let munge = d.join("munge");
    for sub in ["munge", "state", "spool"] {
        std::fs::create_dir_all(d.join(sub)).unwrap();
    }
    let key: Vec<u8> = {
        let mut f = std::fs::File::open("/dev/urandom").unwrap();
        let mut k = vec![0u8; 1024];
        std::io::Read::read_exact(&mut f, &mut k).unwrap();
        k
    };
    std::fs::write(munge.join("munge.key"), key).unwrap();
    let ok = Command::new("chown")
        .args(["-R", "munge:munge", munge.to_str().unwrap()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "chown munge");
    std::fs::set_permissions(
        munge.join("munge.key"),
        std::fs::Permissions::from_mode(0o400),
    )
    .unwrap();
    std::fs::set_permissions(&munge, std::fs::Permissions::from_mode(0o700)).unwrap();
    let socket = munge.join("munge.socket");
    cluster.pid_files.push(munge.join("munged.pid"));
    let st = Command::new("runuser")
        .args(["-u", "munge", "--", "/usr/sbin/munged", "--force"])
        .arg(format!("--key-file={}", munge.join("munge.key").display()))
        .arg(format!("--socket={}", socket.display()))
        .arg(format!("--pid-file={}", munge.join("munged.pid").display()))
        .arg(format!("--log-file={}", munge.join("munged.log").display()))
        .arg(format!(
            "--seed-file={}",
            munge.join("munged.seed").display()
        ))
        .status()
        .unwrap();
    assert!(st.success(), "munged did not start");
    let host = String::from_utf8(Command::new("hostname").arg("-s").output().unwrap().stdout)
        .unwrap()
        .trim()
        .to_string();
    let p = |s: &str| d.join(s).display().to_string();
    let conf = format!(
        "ClusterName=wbtest\nSlurmctldHost={host}\nSlurmctldPort={}\nSlurmdPort={}\n\
         SlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\nCredType=cred/munge\n\
         AuthInfo=socket={}\nStateSaveLocation={}\nSlurmdSpoolDir={}\n\
         SlurmctldPidFile={}\nSlurmdPidFile={}\nSlurmctldLogFile={}\nSlurmdLogFile={}\n\
         ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSelectType=select/cons_tres\n\
         AccountingStorageType=accounting_storage/none\nJobAcctGatherType=jobacct_gather/none\n\
         MpiDefault=none\nReturnToService=2\n\
         NodeName={host} CPUs={} RealMemory=2000 State=UNKNOWN\n\
         PartitionName=wb Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
        free_port(),
        free_port(),
        socket.display(),
        p("state"),
        p("spool"),
        p("slurmctld.pid"),
        p("slurmd.pid"),
        p("slurmctld.log"),
        p("slurmd.log"),
        std::thread::available_parallelism().map_or(2, |n| n.get()),
    );
    std::fs::write(cluster.conf(), conf).unwrap();
    for (daemon, pid) in [("slurmctld", "slurmctld.pid"), ("slurmd", "slurmd.pid")] {
        cluster.pid_files.push(d.join(pid));
        let (ok, _, err) = cluster.run(daemon, &["-f", cluster.conf().to_str().unwrap()]);
        assert!(
            ok,
            "{daemon} did not start: {err}\n{}",
            cluster.log(&format!("{daemon}.log"))
        );
    }
    let up = wait_for("the node to be idle", 60, || {
        let (_, out, _) = cluster.run("sinfo", &["-h", "-o", "%t"]);
        out.trim() == "idle"
    });
    assert!(
        up,
        "the node never came up:\n{}\n{}",
        cluster.log("slurmctld.log"),
        cluster.log("slurmd.log")
    );
    cluster
}

#[test]
fn a_sharded_sweep_on_slurm_merges_to_the_single_process_run() {
    let tools = [
        "sbatch",
        "squeue",
        "sinfo",
        "slurmctld",
        "slurmd",
        "munged",
        "runuser",
    ];
    if let Some(t) = tools.iter().find(|t| !have(t)) {
        assert!(
            std::env::var("CI").is_err(),
            "{t} is missing under CI: scripts/test installs slurm-wlm and munge"
        );
        eprintln!("{t} not installed: skipped outside CI (run scripts/test)");
        return;
    }
    let cluster = start_cluster();
    let work = cluster.path("work");
    std::fs::create_dir_all(&work).unwrap();
    let scene = root().join("scenes/seed002_sweep.toml");
    // The single-process run, for the comparison (and the time).
    let t0 = Instant::now();
    let (code, _, err) = wishbone(
        &["sweep", scene.to_str().unwrap(), "--csv", "single.csv"],
        &work,
    );
    let single_s = t0.elapsed().as_secs_f64();
    assert_eq!(code, 0, "{err}");
    let submit = root().join("scripts/slurm/submit.sh");
    let t0 = Instant::now();
    let o = Command::new(&submit)
        .args([scene.to_str().unwrap(), "2"])
        .current_dir(&work)
        .env("SLURM_CONF", cluster.conf())
        .env("WISHBONE", env!("CARGO_BIN_EXE_wishbone"))
        .env("PARTS", work.join("parts"))
        .env("OUT", work.join("merged.csv"))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "submit.sh: {said}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    eprintln!("{}", said.trim());
    let done = wait_for("the array and the merge to finish", 300, || {
        let (_, out, _) = cluster.run("squeue", &["-h"]);
        out.trim().is_empty() && work.join("merged.csv").exists()
    });
    let slurm_s = t0.elapsed().as_secs_f64();
    let logs: String = std::fs::read_dir(&work)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "out"))
        .map(|p| {
            format!(
                "--- {}\n{}",
                p.display(),
                std::fs::read_to_string(&p).unwrap_or_default()
            )
        })
        .collect();
    assert!(
        done,
        "the jobs did not finish:\n{logs}\n{}",
        cluster.log("slurmctld.log")
    );
    // Each array task ran its shard and said which points.
    assert!(logs.contains("shard 0/2: points 0, 2, 4"), "{logs}");
    assert!(logs.contains("shard 1/2: points 1, 3, 5"), "{logs}");
    assert_eq!(
        std::fs::read(work.join("single.csv")).unwrap(),
        std::fs::read(work.join("merged.csv")).unwrap(),
        "the merged CSV differs from the single-process run"
    );
    eprintln!(
        "seed 002 sweep: one process {single_s:.2} s; two Slurm shards and the merge, submit to done {slurm_s:.2} s"
    );
    check_parts(&work.join("parts"));
    drop(cluster);
}

/// The parts are the two shards' and each has its manifest.
fn check_parts(parts: &Path) {
    for i in 0..2 {
        let m = parts.join(format!("part-{i}.csv.manifest.json"));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
        assert_eq!(v["shard"]["index"], i);
        assert_eq!(v["shard"]["count"], 2);
        assert_eq!(v["total_points"], 16);
    }
}
