//! The live view (`--foxglove`): `throwcell-foxglove` started before the cell's processes,
//! which start only once it listens (with `--foxglove-wait`: once a client has subscribed).
//! It joins the cell as an onlooker, so the run is the same with it as without it.

use crate::processes::{bin_dir, Run};
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use std::net::SocketAddr;
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The bridge's name: of its executable (`throwcell-<name>`), its log and its bus node.
const NAME: &str = "foxglove";
/// How long the bridge may take to listen, without --foxglove-wait.
const LISTEN_TIMEOUT: Duration = Duration::from_secs(30);

/// The running bridge, stopped when dropped.
pub struct Viewer {
    child: Child,
}

/// Starts the bridge for `run` on `addr` and waits until it listens (with `wait_client`: until
/// a client has subscribed; no time limit then, but Ctrl-C).
pub fn start(run: &Run, addr: SocketAddr, wait_client: bool) -> Result<Viewer, String> {
    let exe = bin_dir()?.join(format!("throwcell-{NAME}"));
    let ready = run.dir.root().join("foxglove.ready");
    let _ = std::fs::remove_file(&ready);
    let output = run.dir.output(NAME);
    let out = std::fs::File::options()
        .create(true)
        .append(true)
        .open(&output)
        .map_err(|e| format!("cannot open {}: {e}", output.display()))?;
    let mut command = Command::new(&exe);
    command
        .args(["--cell", &run.cell, "--addr", &addr.to_string()])
        .arg("--run-dir")
        .arg(run.dir.root())
        .arg("--ready-file")
        .arg(&ready)
        .arg("--log")
        .arg(run.dir.log(NAME))
        .args(wait_client.then_some("--wait-client"))
        .stdin(Stdio::null())
        .stdout(out.try_clone().map_err(|e| e.to_string())?)
        .stderr(out);
    if let Some(c) = &run.config {
        command.arg("--config").arg(c);
    }
    // SAFETY: between fork and exec the child only makes the prctl system call, which is
    // async-signal-safe, and allocates nothing.
    unsafe {
        command.pre_exec(|| nix::sys::prctl::set_pdeathsig(Signal::SIGTERM).map_err(std::io::Error::from));
    }
    let child = command
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
    tracing::info!(process = NAME, pid = child.id(), %addr, wait_client, "started");
    let mut viewer = Viewer { child };
    let started = Instant::now();
    while !ready.exists() {
        if let Ok(Some(status)) = viewer.child.try_wait() {
            return Err(format!("{NAME} exited ({status}); see {}", output.display()));
        }
        if throwcell_bus::stop_requested() {
            return Err(format!("stopped while waiting for {NAME}"));
        }
        if !wait_client && started.elapsed() > LISTEN_TIMEOUT {
            return Err(format!("{NAME} did not listen on {addr} within 30 s"));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = std::fs::remove_file(&ready);
    tracing::info!(%addr, "the live view is ready");
    Ok(viewer)
}

impl Drop for Viewer {
    /// Asks the bridge to stop (SIGTERM) and waits up to 3 s; kills it after.
    fn drop(&mut self) {
        let _ = kill(Pid::from_raw(self.child.id() as i32), Signal::SIGTERM);
        let deadline = Instant::now() + Duration::from_secs(3);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
