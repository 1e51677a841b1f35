//! The steps that start a run: the leftovers of dead cells removed, the run's cell files
//! written, every process started and each announced ready.

use crate::follow::Ports;
use crate::processes::{Process, Processes};
use std::collections::BTreeSet;
use std::time::{Duration, Instant};
use throwcell_bus::topics::ProcessState;
use throwcell_config::CellConfig;
use throwcell_rundir::RunDir;

/// Removes what the cells of launchers that died left on the host (each cell is named after its
/// launcher's pid), and logs each; a cell whose launcher or any node lives is not touched.
pub fn remove_dead_cells() {
    let alive = |pid: u32| {
        let pid = nix::unistd::Pid::from_raw(i32::try_from(pid).unwrap_or(i32::MAX));
        // Signal 0 only asks whether the process exists (EPERM: it does, someone else's).
        !matches!(nix::sys::signal::kill(pid, None), Err(nix::errno::Errno::ESRCH))
    };
    match throwcell_bus::dead_cells(alive) {
        Ok(cells) => {
            for cell in cells {
                match throwcell_bus::remove_cell_files(&cell) {
                    Ok(files) => tracing::info!(cell, files, "removed a dead cell's leftovers"),
                    Err(e) => tracing::warn!(cell, error = %e, "could not remove a dead cell's leftovers"),
                }
            }
        }
        Err(e) => tracing::warn!(error = %e, "could not look for dead cells' leftovers"),
    }
}

/// `cell` (the bus name, for the tools that listen in) and `cell.toml` (the configuration the
/// run used, for the report).
pub fn write_cell_files(cell: &str, config: &CellConfig, run_dir: &RunDir) -> Result<(), String> {
    std::fs::write(run_dir.cell(), format!("{cell}\n")).map_err(|e| format!("cannot write the cell file: {e}"))?;
    let text = toml::to_string(config).map_err(|e| format!("cannot write cell.toml: {e}"))?;
    std::fs::write(run_dir.config(), text).map_err(|e| format!("cannot write cell.toml: {e}"))
}

/// Starts every process of the run; the ones that must announce themselves ready.
pub fn start_all(procs: &mut Processes) -> Result<Vec<Process>, String> {
    // The run is ready again when every process of this launcher is.
    let ready = procs.run.dir.ready();
    if ready.exists() {
        std::fs::remove_file(&ready).map_err(|e| format!("cannot remove {}: {e}", ready.display()))?;
    }
    let mut expected = Process::CELL.to_vec();
    if procs.run.args.record {
        // First, so that it is listening before anyone sends.
        procs.start(Process::Recorder, false, Vec::new())?;
        expected.push(Process::Recorder);
    }
    for p in [
        Process::Planner,
        Process::Vision,
        Process::Servo,
        Process::Scheduler,
        Process::Sim,
    ] {
        procs.start(p, false, Vec::new())?;
    }
    Ok(expected)
}

/// Waits until each of `expected` announced itself ready on cell/status (at most 60 s), then
/// writes the run directory's `ready`.
pub fn wait_ready(ports: &Ports, procs: &mut Processes, expected: &[Process]) -> Result<(), String> {
    let mut ready = BTreeSet::new();
    let started = Instant::now();
    while ready.len() < expected.len() {
        if let Some((p, status)) = procs.take_exited() {
            return Err(format!(
                "{} exited while starting ({status}); see {}",
                p.name(),
                procs.run.dir.output(p.name()).display()
            ));
        }
        if throwcell_bus::stop_requested() {
            return Err("stopped before the cell was ready".into());
        }
        if started.elapsed() > Duration::from_secs(60) {
            let missing: Vec<&str> = (expected.iter())
                .filter(|p| !ready.contains(*p))
                .map(|p| p.name())
                .collect();
            return Err(format!("not ready after 60 s: {}", missing.join(", ")));
        }
        match ports.status.recv_timeout(Duration::from_millis(50)) {
            Ok(Some(s)) if s.state() == Some(ProcessState::Ready) => {
                if let Some(p) = s
                    .process_name()
                    .and_then(Process::named)
                    .filter(|p| expected.contains(p))
                {
                    ready.insert(p);
                }
            }
            Ok(_) => {}
            Err(e) => return Err(e.to_string()),
        }
    }
    let ms = started.elapsed().as_millis() as u64;
    tracing::info!(ms, "every process ready");
    let path = procs.run.dir.ready();
    std::fs::write(&path, format!("{ms}\n")).map_err(|e| format!("cannot write {}: {e}", path.display()))
}
