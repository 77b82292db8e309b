//! A private single-node Slurm cluster for the tests: a munge key, a `slurm.conf` and the
//! daemons' state in a temporary folder, `munged` on its own socket, `slurmctld -D` and
//! `slurmd -D` as children of this test binary on free local ports, no accounting daemon
//! (`sacct` answers "Slurm accounting storage is disabled", as on many small clusters).
//!
//! One cluster per test binary, tests serialised on it ([`with_cluster`]). The daemons
//! are stopped when the binary exits (an `atexit` hook drops the [`Cluster`]: its jobs are
//! cancelled, then the three daemons it started are sent SIGTERM and reaped), and, should the
//! binary die without exiting, by the kernel (`PR_SET_PDEATHSIG` on a thread that lives as long
//! as the process).

use std::ffi::{c_int, c_ulong};
use std::io::Write;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

extern "C" {
    fn atexit(f: extern "C" fn()) -> c_int;
    fn prctl(option: c_int, a2: c_ulong, a3: c_ulong, a4: c_ulong, a5: c_ulong) -> c_int;
    fn geteuid() -> u32;
}
const PR_SET_PDEATHSIG: c_int = 1;
const SIGTERM: c_ulong = 15;

/// `shaker CMD [FLAGS...] WORKFLOW [TARGETS...]`: flags start with `-`, the rest are targets.
fn shaker_cmd(args: &[&str], wf: &Path) -> Command {
    let (flags, rest): (Vec<&str>, Vec<&str>) = args[1..].iter().partition(|a| a.starts_with('-'));
    let mut c = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"));
    c.arg(args[0]).args(flags).arg(wf).args(rest);
    c
}

/// `shaker ...` on this machine, outside the cluster.
pub fn local(args: &[&str], wf: &Path) -> Output {
    shaker_cmd(args, wf).output().expect("shaker")
}

/// The running cluster.
pub struct Cluster {
    pub dir: tempfile::TempDir,
    pub conf: PathBuf,
    children: Vec<(&'static str, Child)>,
}

impl Cluster {
    /// A Slurm client command pointed at this cluster.
    pub fn cmd(&self, prog: &str) -> Command {
        let mut c = shaker::spawn::command(prog);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Run a Slurm client; its stdout.
    pub fn run(&self, prog: &str, args: &[&str]) -> String {
        let o = self.cmd(prog).args(args).output().expect(prog);
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    /// `shaker CMD [FLAGS...] WORKFLOW [TARGETS...]` with the cluster's clients.
    pub fn shaker(&self, args: &[&str], wf: &Path) -> Output {
        shaker_cmd(args, wf)
            .env("SLURM_CONF", &self.conf)
            .output()
            .expect("shaker")
    }

    fn tail(&self, name: &str) -> String {
        let t = std::fs::read_to_string(self.dir.path().join(name)).unwrap_or_default();
        let lines: Vec<&str> = t.lines().collect();
        lines[lines.len().saturating_sub(8)..].join("\n")
    }

    fn start() -> Result<Cluster, String> {
        for bin in [
            "munged",
            "slurmctld",
            "slurmd",
            "sbatch",
            "squeue",
            "scontrol",
        ] {
            let found = std::env::var_os("PATH")
                .map(|p| std::env::split_paths(&p).any(|d| d.join(bin).is_file()))
                .unwrap_or(false)
                || Path::new("/usr/sbin").join(bin).is_file();
            if !found {
                return Err(format!("`{bin}` is not installed (apt-get install slurm-wlm munge, or `make deps-test`)"));
            }
        }
        if unsafe { geteuid() } != 0 {
            return Err("slurmd must run as root to start jobs".into());
        }
        let dir = tempfile::Builder::new()
            .prefix("shaker-slurm-")
            .tempdir()
            .map_err(|e| e.to_string())?;
        let d = &dir.path().to_path_buf();
        for sub in ["state", "spool", "log"] {
            std::fs::create_dir_all(d.join(sub)).map_err(|e| e.to_string())?;
        }
        use std::os::unix::fs::PermissionsExt;
        // munged refuses a key readable by others, and a socket directory writable by others
        std::fs::set_permissions(d, std::fs::Permissions::from_mode(0o755))
            .map_err(|e| e.to_string())?;
        let mut key = vec![0u8; 1024];
        std::fs::File::open("/dev/urandom")
            .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut key))
            .map_err(|e| e.to_string())?;
        let key_path = d.join("munge.key");
        std::fs::write(&key_path, key).map_err(|e| e.to_string())?;
        std::fs::set_permissions(&key_path, std::fs::Permissions::from_mode(0o600))
            .map_err(|e| e.to_string())?;
        let socket = d.join("munge.socket");
        let host = String::from_utf8_lossy(
            &shaker::spawn::command("hostname")
                .arg("-s")
                .output()
                .map_err(|e| e.to_string())?
                .stdout,
        )
        .trim()
        .to_string();
        let port = || {
            std::net::TcpListener::bind("127.0.0.1:0")
                .and_then(|l| l.local_addr())
                .map(|a| a.port())
                .map_err(|e| e.to_string())
        };
        let (p_ctld, p_d) = (port()?, port()?);
        let conf = d.join("slurm.conf");
        let p = |s: &str| d.join(s).display().to_string();
        let text = format!(
            "ClusterName=shakertest\n\
             SlurmctldHost={host}(127.0.0.1)\n\
             SlurmUser=root\nSlurmdUser=root\n\
             SlurmctldPort={p_ctld}\nSlurmdPort={p_d}\n\
             AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket={}\n\
             StateSaveLocation={}\nSlurmdSpoolDir={}\n\
             SlurmctldPidFile={}\nSlurmdPidFile={}\n\
             SlurmctldLogFile={}\nSlurmdLogFile={}\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_Core_Memory\n\
             AccountingStorageType=accounting_storage/none\nJobAcctGatherType=jobacct_gather/none\nJobCompType=jobcomp/none\n\
             MpiDefault=none\nSwitchType=switch/none\nReturnToService=2\n\
             MinJobAge=5\nKillWait=2\nDefMemPerCPU=100\nOverTimeLimit=0\nInactiveLimit=0\n\
             SchedulerType=sched/backfill\nSlurmctldTimeout=30\nSlurmdTimeout=30\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs=2 RealMemory=2000 State=UNKNOWN\n\
             PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            socket.display(),
            p("state"),
            p("spool"),
            p("slurmctld.pid"),
            p("slurmd.pid"),
            p("log/slurmctld.log"),
            p("log/slurmd.log"),
        );
        std::fs::write(&conf, text).map_err(|e| e.to_string())?;
        let spawn = |name: &'static str, args: Vec<String>| {
            let (tx, rx) = std::sync::mpsc::channel();
            let conf = conf.clone();
            let out = d.join("log").join(format!("{name}.out"));
            // the child dies with the thread that forked it: one that never exits
            std::thread::spawn(move || {
                let r = std::fs::File::create(&out).and_then(|f| {
                    let mut c = shaker::spawn::command(name);
                    c.args(&args)
                        .env("SLURM_CONF", &conf)
                        .stdin(Stdio::null())
                        .stdout(f.try_clone()?)
                        .stderr(f);
                    unsafe {
                        c.pre_exec(|| {
                            prctl(PR_SET_PDEATHSIG, SIGTERM, 0, 0, 0);
                            Ok(())
                        });
                    }
                    c.spawn()
                });
                let _ = tx.send(r);
                loop {
                    std::thread::park();
                }
            });
            rx.recv()
                .map_err(|e| e.to_string())?
                .map(|c| (name, c))
                .map_err(|e| format!("cannot start {name}: {e}"))
        };
        let mut cluster = Cluster {
            conf: conf.clone(),
            children: vec![],
            dir,
        };
        let s = |x: &Path| x.display().to_string();
        cluster.children.push(spawn(
            "munged",
            vec![
                "-F".into(),
                format!("--socket={}", s(&socket)),
                format!("--key-file={}", s(&key_path)),
                format!("--log-file={}", p("log/munged.log")),
                format!("--pid-file={}", p("munged.pid")),
                format!("--seed-file={}", p("munged.seed")),
            ],
        )?);
        let t0 = Instant::now();
        while !socket.exists() {
            if t0.elapsed() > Duration::from_secs(10) {
                return Err(format!(
                    "munged did not start:\n{}",
                    cluster.tail("log/munged.log")
                ));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        cluster.children.push(spawn(
            "slurmctld",
            vec!["-D".into(), "-c".into(), "-f".into(), s(&conf)],
        )?);
        cluster.children.push(spawn(
            "slurmd",
            vec![
                "-D".into(),
                "-N".into(),
                host.clone(),
                "-f".into(),
                s(&conf),
            ],
        )?);
        let t0 = Instant::now();
        loop {
            let ping = cluster.run("scontrol", &["ping"]);
            let node = cluster.run("sinfo", &["-h", "-o", "%T"]);
            if ping.contains("is UP") && node.trim() == "idle" {
                return Ok(cluster);
            }
            let exited = cluster
                .children
                .iter_mut()
                .find_map(|(name, c)| c.try_wait().ok().flatten().map(|st| (*name, st)));
            if let Some((name, st)) = exited {
                return Err(format!(
                    "{name} exited ({st}):\n{}\n{}",
                    cluster.tail(&format!("log/{name}.out")),
                    cluster.tail(&format!("log/{name}.log"))
                ));
            }
            if t0.elapsed() > Duration::from_secs(40) {
                return Err(format!(
                    "the cluster did not come up in 40 s (ping: {}, node: {}):\n{}\n{}",
                    ping.trim(),
                    node.trim(),
                    cluster.tail("log/slurmctld.log"),
                    cluster.tail("log/slurmd.log")
                ));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// Wait until `done(status)` holds for `shaker status --json`, at most `secs`; the last
    /// status.
    pub fn wait_status(
        &self,
        wf: &Path,
        secs: u64,
        done: impl Fn(&serde_json::Value) -> bool,
    ) -> serde_json::Value {
        let t0 = Instant::now();
        loop {
            let o = self.shaker(&["status", "--json"], wf);
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
                panic!("status --json: {e}: {}", String::from_utf8_lossy(&o.stderr))
            });
            if done(&v) {
                return v;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(secs),
                "waited {secs} s; last status: {v:#}\nqueue: {}",
                self.run("squeue", &["-t", "all"])
            );
            std::thread::sleep(Duration::from_millis(300));
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // jobs first (only this cluster's: SLURM_CONF names it), then the daemons we started
        let _ = self.cmd("scancel").args(["--user", "root"]).status();
        let t0 = Instant::now();
        while !self.run("squeue", &["-h"]).trim().is_empty()
            && t0.elapsed() < Duration::from_secs(10)
        {
            std::thread::sleep(Duration::from_millis(200));
        }
        for (_, c) in self.children.iter_mut().rev() {
            let _ = shaker::spawn::command("kill")
                .arg("-TERM")
                .arg(c.id().to_string())
                .status();
            let t0 = Instant::now();
            while !matches!(c.try_wait(), Ok(Some(_))) {
                if t0.elapsed() > Duration::from_secs(5) {
                    let _ = c.kill();
                    let _ = c.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
}

static CLUSTER: OnceLock<Mutex<Option<Result<Cluster, String>>>> = OnceLock::new();

extern "C" fn stop_cluster() {
    if let Some(m) = CLUSTER.get() {
        // a failed test poisons the lock; the cluster is stopped all the same
        drop(m.lock().unwrap_or_else(|e| e.into_inner()).take());
    }
}

/// Run `f` with the cluster, started on first use, one test at a time (a failed test does not
/// stop the others); where it cannot start, say why on the test output (not captured) and
/// return without running `f`.
pub fn with_cluster(test: &str, f: impl FnOnce(&Cluster)) {
    let m = CLUSTER.get_or_init(|| {
        let c = Cluster::start();
        if c.is_ok() {
            unsafe {
                atexit(stop_cluster);
            }
        }
        Mutex::new(Some(c))
    });
    let guard = m.lock().unwrap_or_else(|e| e.into_inner());
    match guard.as_ref() {
        Some(Ok(c)) => f(c),
        Some(Err(why)) => {
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED {test}: no private Slurm cluster: {why}"
            );
        }
        None => panic!("the cluster was stopped"),
    }
}
