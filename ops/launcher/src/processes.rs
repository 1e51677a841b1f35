//! Starting and stopping the cell's processes. Each is started so that it is asked to stop
//! (SIGTERM) when the launcher dies, however it dies.

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// One started process.
pub struct Process {
    pub name: &'static str,
    pub child: Child,
    /// What it was started with, to start it again.
    pub args: Vec<String>,
}

/// The cell's processes, stopped (SIGTERM, then SIGKILL after a grace period) when dropped.
pub struct Processes {
    pub list: Vec<Process>,
}

/// The directory holding the cell's executables: the launcher's own.
pub fn bin_dir() -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the launcher's executable: {e}"))?;
    exe.parent()
        .map(Path::to_path_buf)
        .ok_or_else(|| "the launcher's executable has no directory".to_string())
}

impl Processes {
    /// Starts `name` (`throwcell-<name>`) with `args`, its output appended to `logs/<name>.out`.
    pub fn spawn(&mut self, name: &'static str, args: &[String], logs: &Path) -> Result<(), String> {
        let exe = bin_dir()?.join(format!("throwcell-{name}"));
        if !exe.exists() {
            return Err(format!(
                "{} is missing: build the workspace (cargo build --release --workspace --bins)",
                exe.display()
            ));
        }
        let out = std::fs::File::options()
            .create(true)
            .append(true)
            .open(logs.join(format!("{name}.out")))
            .map_err(|e| e.to_string())?;
        let mut command = Command::new(&exe);
        command
            .args(args)
            .stdin(Stdio::null())
            .stdout(out.try_clone().map_err(|e| e.to_string())?)
            .stderr(out);
        // SAFETY: between fork and exec the child only makes the prctl system call, which is
        // async-signal-safe, and allocates nothing.
        unsafe {
            command.pre_exec(|| nix::sys::prctl::set_pdeathsig(Signal::SIGTERM).map_err(std::io::Error::from));
        }
        let child = command
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
        tracing::info!(process = name, pid = child.id(), "started");
        self.list.push(Process {
            name,
            child,
            args: args.to_vec(),
        });
        Ok(())
    }

    /// The first process that has exited, with its status; it is no longer in the list.
    pub fn take_exited(&mut self) -> Option<(Process, std::process::ExitStatus)> {
        let i = self
            .list
            .iter_mut()
            .position(|p| p.child.try_wait().ok().flatten().is_some())?;
        let mut p = self.list.remove(i);
        let status = p.child.wait().ok()?;
        Some((p, status))
    }

    /// The process id of `name`, while it runs.
    pub fn pid(&self, name: &str) -> Option<u32> {
        self.list.iter().find(|p| p.name == name).map(|p| p.child.id())
    }

    /// Asks every process to stop (SIGTERM) and waits up to `grace` for each; kills the rest.
    /// Returns the names of processes that did not exit cleanly.
    pub fn stop(&mut self, grace: Duration) -> Vec<String> {
        self.stop_where(grace, |_| true)
    }

    /// [`stop`](Self::stop) for the processes whose name `which` accepts; the others go on.
    pub fn stop_where(&mut self, grace: Duration, which: impl Fn(&str) -> bool) -> Vec<String> {
        let (mut stopping, rest): (Vec<Process>, Vec<Process>) = self.list.drain(..).partition(|p| which(p.name));
        self.list = rest;
        for p in &stopping {
            let _ = kill(Pid::from_raw(p.child.id() as i32), Signal::SIGTERM);
        }
        let deadline = Instant::now() + grace;
        let mut unclean = Vec::new();
        for p in &mut stopping {
            loop {
                match p.child.try_wait() {
                    Ok(Some(status)) => {
                        if !status.success() {
                            unclean.push(format!("{} ({status})", p.name));
                        }
                        break;
                    }
                    Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(10)),
                    _ => {
                        let _ = p.child.kill();
                        let _ = p.child.wait();
                        unclean.push(format!("{} (killed)", p.name));
                        break;
                    }
                }
            }
        }
        unclean
    }
}

impl Drop for Processes {
    fn drop(&mut self) {
        if !self.list.is_empty() {
            self.stop(Duration::from_secs(3));
        }
    }
}
