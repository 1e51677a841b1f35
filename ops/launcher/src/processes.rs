//! Starting and stopping the cell's processes.

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// One started process.
pub struct Process {
    pub name: &'static str,
    pub child: Child,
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
    /// Starts `name` (`throwcell-<name>`) with `args`, its output in `logs/<name>.out`.
    pub fn spawn(&mut self, name: &'static str, args: &[String], logs: &Path) -> Result<(), String> {
        let exe = bin_dir()?.join(format!("throwcell-{name}"));
        if !exe.exists() {
            return Err(format!(
                "{} is missing: build the workspace (cargo build --release --workspace --bins)",
                exe.display()
            ));
        }
        let out = std::fs::File::create(logs.join(format!("{name}.out"))).map_err(|e| e.to_string())?;
        let child = Command::new(&exe)
            .args(args)
            .stdin(Stdio::null())
            .stdout(out.try_clone().map_err(|e| e.to_string())?)
            .stderr(out)
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
        tracing::info!(process = name, pid = child.id(), "started");
        self.list.push(Process { name, child });
        Ok(())
    }

    /// The first process that has exited, with its status.
    pub fn exited(&mut self) -> Option<(&'static str, std::process::ExitStatus)> {
        self.list
            .iter_mut()
            .find_map(|p| p.child.try_wait().ok().flatten().map(|s| (p.name, s)))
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
