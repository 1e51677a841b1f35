//! How a binary ends. Its `main` hands its work to [`main_of`]:
//!
//! ```no_run
//! use throwcell_telemetry::exit::{main_of, Exit};
//! fn try_main() -> Result<(), Exit> {
//!     Err(Exit::bad_input("--topic: no such topic"))
//! }
//! fn main() -> std::process::ExitCode {
//!     main_of("throwcell-hz", try_main)
//! }
//! ```

use std::fmt::Display;
use std::process::ExitCode;

/// The exit code of bad input: arguments, a configuration, a run directory.
pub const BAD_INPUT: u8 = 2;
/// The exit code of work that failed.
pub const FAILED: u8 = 1;

/// Why a binary stops unsuccessfully: its exit code and what it says on stderr.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Exit {
    pub code: u8,
    /// Said on stderr after the binary's name; `None` when it was logged already.
    pub message: Option<String>,
}

impl Exit {
    /// Bad input (exit code 2), and what is wrong with it.
    pub fn bad_input(message: impl Display) -> Exit {
        Exit::with_code(BAD_INPUT, message)
    }

    /// The work failed (exit code 1), and why.
    pub fn failed(message: impl Display) -> Exit {
        Exit::with_code(FAILED, message)
    }

    /// Exit code `code`, and why.
    pub fn with_code(code: u8, message: impl Display) -> Exit {
        Exit {
            code,
            message: Some(message.to_string()),
        }
    }

    /// Exit code `code`, with the reason logged already.
    pub fn logged(code: u8) -> Exit {
        Exit { code, message: None }
    }
}

/// Runs `try_main` as binary `binary`: 0 when it succeeds, else its [`Exit`]'s code, with the
/// message on stderr as `binary: message`.
pub fn main_of(binary: &str, try_main: impl FnOnce() -> Result<(), Exit>) -> ExitCode {
    match try_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(exit) => {
            if let Some(m) = &exit.message {
                eprintln!("{binary}: {m}");
            }
            ExitCode::from(exit.code)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_messages() {
        assert_eq!(Exit::bad_input("x").code, BAD_INPUT);
        assert_eq!(Exit::failed(3.5).message.as_deref(), Some("3.5"));
        assert_eq!(Exit::logged(1).message, None);
        assert_eq!(main_of("t", || Ok(())), ExitCode::SUCCESS);
        assert_eq!(
            main_of("t", || Err(Exit::with_code(3, "out of reach"))),
            ExitCode::from(3)
        );
    }
}
