//! # throwcell-process — how a throwcell process starts
//!
//! Every process of the cell takes `--cell NAME`, `--config FILE` and `--log FILE`
//! ([`CommonArgs`], flattened into its own arguments), starts logging and reads the cell
//! configuration ([`CommonArgs::start`]). Bad input ends the process with exit code 2 and a
//! message naming the file and the field; work that fails ends it with 1 ([`failed`]). A
//! process's `main` is `main_of(name, try_main)` ([`throwcell_telemetry::exit`]).

pub mod curves;

use std::path::{Path, PathBuf};
use throwcell_config::{check_cell_name, CellConfig, ConfigError};
pub use throwcell_telemetry::exit::{main_of, Exit};
use throwcell_telemetry::exit::{BAD_INPUT, FAILED};

/// A restarted process's subscribers are handed what was sent before it joined within this:
/// the planner and the scheduler hand late subscribers their latest samples every 20 ms or
/// less while idle, and at every send.
pub const HISTORY_WITHIN: std::time::Duration = std::time::Duration::from_millis(100);

/// The arguments every process of the cell takes.
#[derive(clap::Args, Debug, Clone)]
pub struct CommonArgs {
    /// The cell's bus name (overrides bus.cell).
    #[arg(long)]
    pub cell: Option<String>,
    /// Cell configuration (TOML); without it, the built-in paper cell.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write JSON-lines logs here (appended to).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// The process was restarted after it died: what its peers sent before it joined is
    /// passed over, and they hear it is ready again.
    #[arg(long)]
    pub restarted: bool,
    /// Write this incarnation's figures here (JSON, rewritten each second and on exit).
    #[arg(long)]
    pub stats: Option<PathBuf>,
}

/// A started process: its configuration and the name of its cell's bus.
pub struct Started {
    pub config: CellConfig,
    pub cell: String,
    pub restarted: bool,
    /// Where this incarnation keeps its figures (`--stats`).
    pub stats: Option<throwcell_telemetry::stats::StatsFile>,
}

impl CommonArgs {
    /// Starts logging as `process` and reads the configuration; on failure, why it exits.
    pub fn start(&self, process: &'static str) -> Result<Started, Exit> {
        if let Err(e) = throwcell_telemetry::init(process, self.log.as_deref()) {
            return Err(Exit::bad_input(e));
        }
        let config = match load_config(self.config.as_deref()) {
            Ok(config) => config,
            Err(e) => {
                tracing::error!(message = %e, "bad configuration");
                return Err(Exit::logged(BAD_INPUT));
            }
        };
        let cell = self.cell.clone().unwrap_or_else(|| config.bus.cell.clone());
        if let Err(e) = check_cell_name(&cell) {
            tracing::error!(cell, error = %e, "bad --cell");
            return Err(Exit::logged(BAD_INPUT));
        }
        if self.restarted {
            tracing::warn!(process, "restarted");
        }
        Ok(Started {
            config,
            cell,
            restarted: self.restarted,
            stats: self.stats.clone().map(throwcell_telemetry::stats::StatsFile::new),
        })
    }
}

/// Why the configuration file could not be used; the message names the file (and the field).
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read config {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    /// The file is not a usable configuration.
    #[error("config {}: {source}", path.display())]
    Invalid { path: PathBuf, source: ConfigError },
}

/// Reads, parses and validates the configuration file at `path`; the built-in configuration
/// without one.
pub fn load_config(path: Option<&Path>) -> Result<CellConfig, LoadError> {
    let Some(path) = path else {
        return Ok(CellConfig::default());
    };
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Read {
        path: path.to_owned(),
        source,
    })?;
    CellConfig::from_toml_str(&text).map_err(|source| LoadError::Invalid {
        path: path.to_owned(),
        source,
    })
}

/// Why process `process` stops when its work fails with an error: 1, with the error logged.
pub fn failed<E: std::fmt::Display>(process: &str) -> impl FnOnce(E) -> Exit + '_ {
    move |e| {
        tracing::error!(error = %e, "{process} stopped");
        Exit::logged(FAILED)
    }
}

/// Bad input found once the process is logging (exit code 2): logged, and said on stderr.
pub fn bad_input(message: impl std::fmt::Display) -> Exit {
    let message = message.to_string();
    tracing::error!(%message, "bad input");
    Exit::bad_input(message)
}

/// A clap value parser for finite numbers: NaN and infinities are bad input.
pub fn finite_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("`{s}` is not a finite number")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

/// The host's monotonic clock (`CLOCK_MONOTONIC`), ns: one clock for every process on the
/// host, so that one process can time what another sent. For statistics only, never a
/// decision's input; 0 if the clock cannot be read.
pub fn monotonic_ns() -> u64 {
    nix::time::clock_gettime(nix::time::ClockId::CLOCK_MONOTONIC)
        .ok()
        .and_then(|t| {
            u64::try_from(t.tv_sec())
                .ok()?
                .checked_mul(1_000_000_000)?
                .checked_add(u64::try_from(t.tv_nsec()).ok()?)
        })
        .unwrap_or(0)
}

/// Runs the calling thread under the real-time FIFO scheduler at `priority` (1–99), as a
/// drive's control loop runs, so that planning and fitting on the same cores cannot delay
/// its ticks. Where the system refuses (no privilege, no real-time scheduler), it says so and
/// the thread goes on at its normal priority. Whether the thread is real-time now.
pub fn realtime_thread(process: &str, priority: u8) -> bool {
    use thread_priority::unix::{
        set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadSchedulePolicy,
    };
    use thread_priority::{ThreadPriority, ThreadPriorityValue};
    let set = ThreadPriorityValue::try_from(priority)
        .map_err(|e| e.to_string())
        .and_then(|p| {
            let policy = ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo);
            set_thread_priority_and_policy(thread_native_id(), ThreadPriority::Crossplatform(p), policy)
                .map_err(|e| format!("{e:?}"))
        });
    match set {
        Ok(()) => {
            tracing::info!(process, priority, "control loop on the real-time FIFO scheduler");
            true
        }
        Err(e) => {
            tracing::warn!(process, priority, error = %e, "no real-time scheduling: the loop runs at normal priority");
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_numbers_only() {
        assert_eq!(finite_f64("-0.25"), Ok(-0.25));
        assert!(finite_f64("nan").unwrap_err().contains("finite"));
        assert!(finite_f64("inf").is_err());
        assert!(finite_f64("x").unwrap_err().contains("not a number"));
    }

    #[test]
    fn config_errors_name_the_file() {
        assert_eq!(load_config(None).unwrap(), CellConfig::default());
        let missing = Path::new("/nonexistent/cell.toml");
        let e = load_config(Some(missing)).unwrap_err();
        assert!(matches!(e, LoadError::Read { .. }), "{e}");
        assert!(
            e.to_string().starts_with("cannot read config /nonexistent/cell.toml: "),
            "{e}"
        );
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("cell.toml");
        std::fs::write(&bad, "[arm]\ninertai = 0.06\n").unwrap();
        let e = load_config(Some(&bad)).unwrap_err();
        assert!(matches!(e, LoadError::Invalid { .. }), "{e}");
        assert!(e.to_string().contains("inertai"), "{e}");
    }
}
