//! # throwcell-telemetry — how every throwcell process logs
//!
//! [`init`] installs a `tracing` subscriber that writes one JSON object per event to a log file
//! (the run directory's `logs/<process>.jsonl`, read by the operator's log tail) and readable
//! lines to stderr. The JSON lines carry `timestamp` (RFC 3339, UTC, µs), `level`, `target`,
//! `fields` (the message and the event's fields) and `process`. The level comes from
//! `THROWCELL_LOG` (an `EnvFilter` directive such as `info` or `throwcell=debug`), default `info`.

pub mod exit;
pub mod stats;

use std::fs::File;
use std::path::Path;
use std::sync::Mutex;
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::{fmt, EnvFilter, Layer};

/// Why logging could not start.
#[derive(Debug)]
pub enum TelemetryError {
    /// The log file could not be created.
    File(std::io::Error),
    /// A subscriber was already installed in this process.
    AlreadyInitialised,
}

impl std::fmt::Display for TelemetryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TelemetryError::File(e) => write!(f, "cannot create the log file: {e}"),
            TelemetryError::AlreadyInitialised => write!(f, "logging is already initialised"),
        }
    }
}

impl std::error::Error for TelemetryError {}

/// What goes to stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stderr {
    /// What `THROWCELL_LOG` lets through, as in the log file.
    Filtered,
    /// Warnings and errors only: for a process that draws its own view on the terminal.
    WarningsOnly,
}

/// Starts logging for `process`: JSON lines to `log_file` if given, readable lines to stderr.
pub fn init(process: &'static str, log_file: Option<&Path>) -> Result<(), TelemetryError> {
    init_with(process, log_file, Stderr::Filtered)
}

/// [`init`] with a choice of what reaches stderr.
pub fn init_with(process: &'static str, log_file: Option<&Path>, to_stderr: Stderr) -> Result<(), TelemetryError> {
    let filter = || EnvFilter::try_from_env("THROWCELL_LOG").unwrap_or_else(|_| EnvFilter::new("info"));
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let stderr_filter = match to_stderr {
        Stderr::Filtered => filter(),
        Stderr::WarningsOnly => EnvFilter::new("warn"),
    };
    let stderr = fmt::layer()
        .with_writer(std::io::stderr)
        .with_ansi(ansi)
        .with_target(false)
        .with_filter(stderr_filter);
    let json = match log_file {
        Some(path) => {
            // Appended to: a restarted process goes on with its log.
            let file = File::options()
                .create(true)
                .append(true)
                .open(path)
                .map_err(TelemetryError::File)?;
            Some(
                fmt::layer()
                    .json()
                    .with_current_span(false)
                    .with_span_list(false)
                    .with_writer(Mutex::new(file))
                    .with_filter(filter()),
            )
        }
        None => None,
    };
    tracing_subscriber::registry()
        .with(stderr)
        .with(json)
        .try_init()
        .map_err(|_| TelemetryError::AlreadyInitialised)?;
    tracing::info!(process, "logging started");
    Ok(())
}
