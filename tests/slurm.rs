//! A single-node Slurm cluster (munged, slurmctld, slurmd started and stopped by the test)
//! running the shipped `scripts/slurm/` job chain: its sharded mesh and render give the
//! single run's bytes.
//!
//! It needs slurm-wlm and munge (`scripts/setup.sh` installs them; a missing one fails the
//! test with the command that installs it), and is skipped, with a message, when not run
//! as root (the daemons need root).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{ok, tool_ok};

/// Whether this process runs as root (the effective uid in /proc/self/status).
fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("Uid:")).and_then(|l| l.split_whitespace().nth(2).map(|u| u == "0")))
        .unwrap_or(false)
}

const SLURM: &str = "install Slurm and munge: scripts/setup.sh (or apt-get install slurm-wlm munge)";

/// A one-node Slurm cluster in a temporary folder: munged, slurmctld and slurmd with their
/// own key, sockets, ports, state and logs, stopped (by process id) when dropped.
struct Cluster {
    dir: tempfile::TempDir,
}

impl Cluster {
    fn start() -> Self {
        let dir = tempfile::tempdir().unwrap();
        let d = &dir.path().to_path_buf();
        for sub in ["state", "spool", "log"] {
            std::fs::create_dir(d.join(sub)).unwrap();
        }
        let mut key = vec![0u8; 1024];
        std::io::Read::read_exact(&mut std::fs::File::open("/dev/urandom").unwrap(), &mut key).unwrap();
        let key_path = d.join("munge.key");
        std::fs::write(&key_path, key).unwrap();
        std::fs::set_permissions(&key_path, std::os::unix::fs::PermissionsExt::from_mode(0o600)).unwrap();
        let cluster = Cluster { dir };
        let p = |name: &str| d.join(name).to_str().unwrap().to_string();
        let sock = p("munge.sock");
        tool_ok(
            "munged",
            &["--force", &format!("--socket={sock}"), &format!("--key-file={}", p("munge.key")), &format!("--pid-file={}", p("munged.pid")), &format!("--log-file={}", p("log/munged.log")), &format!("--seed-file={}", p("munge.seed"))],
            SLURM,
        );
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap().trim().split('.').next().unwrap().to_string();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        // Ports of our own, away from a system Slurm's 6817 and 6818.
        let port = 20000 + (std::process::id() % 20000) as u16;
        let conf = format!(
            "ClusterName=pipelinetest\nSlurmctldHost={host}(127.0.0.1)\nSlurmctldPort={port}\nSlurmdPort={}\n\
             SlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\nAuthInfo=socket={sock}\nCredType=cred/munge\n\
             StateSaveLocation={}\nSlurmdSpoolDir={}\nSlurmctldPidFile={}\nSlurmdPidFile={}\n\
             SlurmctldLogFile={}\nSlurmdLogFile={}\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nMpiDefault=none\n\
             ReturnToService=2\nSchedulerType=sched/backfill\nMinJobAge=600\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
             PartitionName=test Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            port + 1,
            p("state"),
            p("spool"),
            p("slurmctld.pid"),
            p("slurmd.pid"),
            p("log/slurmctld.log"),
            p("log/slurmd.log"),
        );
        std::fs::write(d.join("slurm.conf"), conf).unwrap();
        cluster.run_ok("slurmctld", &["-c", "-i"]);
        cluster.run_ok("slurmd", &["-c"]);
        // Wait for the node to come up idle.
        let t0 = Instant::now();
        loop {
            let state = cluster.run_ok("sinfo", &["-h", "-o", "%T"]);
            if state.trim() == "idle" {
                break;
            }
            assert!(t0.elapsed() < Duration::from_secs(60), "the Slurm node is `{}` after 60 s, not idle; logs:\n{}", state.trim(), cluster.logs());
            std::thread::sleep(Duration::from_millis(500));
        }
        cluster
    }

    fn conf(&self) -> PathBuf {
        self.dir.path().join("slurm.conf")
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", self.conf()).stdin(Stdio::null());
        c
    }

    fn run_ok(&self, program: &str, args: &[&str]) -> String {
        let o = self.command(program).args(args).output().unwrap_or_else(|e| panic!("cannot run `{program}` ({e}): {SLURM}"));
        assert!(o.status.success(), "{program} {args:?} failed:\n{}\n{}", String::from_utf8_lossy(&o.stderr), self.logs());
        String::from_utf8_lossy(&o.stdout).to_string()
    }

    fn logs(&self) -> String {
        let mut s = String::new();
        for name in ["munged", "slurmctld", "slurmd"] {
            let text = std::fs::read_to_string(self.dir.path().join(format!("log/{name}.log"))).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            s += &format!("--- {name}.log (last lines)\n{}\n", tail.into_iter().rev().collect::<Vec<_>>().join("\n"));
        }
        s
    }

    /// The state of job `id` (every task of an array): e.g. ["COMPLETED", "COMPLETED"].
    fn states(&self, id: &str) -> Vec<String> {
        let o = self.command("scontrol").args(["show", "job", "-o", id]).output().unwrap();
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter_map(|l| l.split_whitespace().find_map(|w| w.strip_prefix("JobState=")).map(str::to_string))
            .collect()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for name in ["slurmd", "slurmctld", "munged"] {
            let Ok(pid) = std::fs::read_to_string(self.dir.path().join(format!("{name}.pid"))) else { continue };
            let pid = pid.trim().to_string();
            let _ = Command::new("kill").arg(&pid).status();
            let t0 = Instant::now();
            while Path::new(&format!("/proc/{pid}")).exists() && t0.elapsed() < Duration::from_secs(10) {
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
}

/// Every file under `dir`, by path relative to it, with its bytes.
fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, v: &mut Vec<(PathBuf, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, v);
            } else {
                v.push((p.strip_prefix(root).unwrap().to_path_buf(), std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

#[test]
fn slurm_job_chain_shards_mesh_and_render_into_the_single_run_s_bytes() {
    if !is_root() {
        eprintln!("skipped: the Slurm test starts munged, slurmctld and slurmd, which needs root; run it as root (CI does)");
        return;
    }
    // The shipped dam_break scene to 0.1 s (6 frames at 50 1/s), drawn small.
    let shipped = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml")).unwrap();
    let mut config = shipped.clone();
    for (from, to) in [
        ("width = 512 ", "width = 96 "),
        ("height = 384 ", "height = 72 "),
        ("spp = 6 ", "spp = 2 "),
    ] {
        assert!(
            config.contains(from),
            "pipeline.toml has no `{from}` line in [render] any more: update this test"
        );
        config = config.replacen(from, to, 1);
    }
    config += "\n[scenes.dam_break_ci]\ninherits = \"dam_break\"\nend_time = 0.1\n";
    let cluster = Cluster::start();
    let work = tempfile::tempdir().unwrap();
    let w = work.path();
    std::fs::write(w.join("ci.toml"), &config).unwrap();
    let common = ["--config", "ci.toml", "--scene", "dam_break_ci"];

    // sim -> mesh (4 tasks) -> render (3 tasks: shards of 2 frames, to one image a task
    // beyond the mesh's), one CPU each so that two tasks run at once.
    let submit = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/slurm/submit.sh");
    let o = cluster
        .command(submit)
        .current_dir(w)
        .env("PIPELINE", env!("CARGO_BIN_EXE_pipeline"))
        .args(["--mesh-tasks", "4", "--render-tasks", "3", "--sbatch", "--cpus-per-task=1", "--out", "sharded"])
        .args(common)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "submit.sh failed:\n{said}\n{}\n{}", String::from_utf8_lossy(&o.stderr), cluster.logs());
    let jobs: Vec<(String, String)> = said.lines().filter_map(|l| l.split_once(' ').map(|(a, b)| (a.to_string(), b.trim().to_string()))).collect();
    assert_eq!(jobs.iter().map(|j| j.0.as_str()).collect::<Vec<_>>(), ["sim", "mesh", "render"], "{said}");
    let (sim, mesh, render) = (&jobs[0].1, &jobs[1].1, &jobs[2].1);
    // The chain: mesh waits for sim, render for mesh.
    let deps = cluster.run_ok("scontrol", &["show", "job", "-o", render]);
    assert!(deps.contains(&format!("Dependency=afterok:{mesh}")) || cluster.states(mesh).iter().all(|s| s == "COMPLETED"), "{deps}");

    let t0 = Instant::now();
    let logs = || {
        let mut s = String::new();
        if let Ok(rd) = std::fs::read_dir(w.join("sharded/slurm-logs")) {
            for e in rd {
                let p = e.unwrap().path();
                s += &format!("--- {}\n{}\n", p.display(), std::fs::read_to_string(&p).unwrap_or_default());
            }
        }
        s + &cluster.logs()
    };
    loop {
        let states: Vec<String> = [sim, mesh, render].iter().flat_map(|j| cluster.states(j)).collect();
        if states.iter().all(|s| s == "COMPLETED") && states.len() == 1 + 4 + 3 {
            break;
        }
        assert!(!states.iter().any(|s| ["FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY"].contains(&s.as_str())), "a job failed: {states:?}\n{}", logs());
        assert!(!states.iter().any(|s| s == "PENDING") || t0.elapsed() < Duration::from_secs(240), "jobs still pending after 240 s: {states:?}\n{}", logs());
        assert!(t0.elapsed() < Duration::from_secs(300), "the jobs did not finish in 300 s: {states:?}\n{}", logs());
        std::thread::sleep(Duration::from_millis(500));
    }
    // Each array task did its own share.
    let log = logs();
    for (stage, count) in [("mesh", 4), ("render", 3)] {
        for i in 0..count {
            assert!(log.contains(&format!("--shard {i}/{count}")), "{stage} task {i}: {log}");
        }
    }

    // The same frames meshed and rendered by one process, in one go.
    let single = w.join("single/dam_break_ci");
    std::fs::create_dir_all(&single).unwrap();
    let sharded = w.join("sharded/dam_break_ci");
    tool_ok("cp", &["-r", sharded.join("frames").to_str().unwrap(), single.to_str().unwrap()], "cp is in coreutils");
    ok(w, &["mesh", "--out", "single", "--config", "ci.toml", "--scene", "dam_break_ci"]);
    ok(w, &["render", "--out", "single", "--config", "ci.toml", "--scene", "dam_break_ci"]);
    for sub in ["meshes", "png"] {
        let (a, b) = (files(&sharded.join(sub)), files(&single.join(sub)));
        let names = |v: &[(PathBuf, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
        assert_eq!(names(&a), names(&b), "{sub}: the sharded run wrote other files than the single one");
        assert_eq!(a.len(), if sub == "meshes" { 6 } else { 6 * 2 }, "{sub}: {:?}", names(&a));
        for ((name, x), (_, y)) in a.iter().zip(&b) {
            assert!(x == y, "{sub}/{}: the sharded file differs from the single run's", name.display());
        }
    }
    // No lock is left behind.
    let left: Vec<_> = std::fs::read_dir(&sharded).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).filter(|n| n.starts_with(".lock")).collect();
    assert!(left.is_empty(), "locks left: {left:?}");
}
