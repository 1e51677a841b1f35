//! `cell/status`: each process of the cell announces when it is starting, ready and stopping.

use iceoryx2::prelude::*;

use super::wire::wire_enum;
use super::{topic, wire_struct, Header};
use crate::topic::check_at_most;
use crate::{Delivery, SampleError};

/// Bytes of a process name (UTF-8, padded with NUL).
pub const PROCESS_NAME_LEN: usize = 16;

wire_enum! {
    /// The life cycle of a process on the bus.
    pub enum ProcessState: u32 {
        /// Opening its ports.
        Starting = 0,
        /// All ports open; the process takes samples.
        Ready = 1,
        /// Shutting down; it takes no more samples.
        Stopping = 2,
        /// Its work is done (the scheduler: no more throws to make); it still takes samples.
        Done = 3,
    }
}

wire_struct! {
    /// One process's announcement. Topic `cell/status`, keeps the newest samples; every process of
    /// the cell may publish it.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::CellStatus")]
    pub struct CellStatus {
        pub header: Header,
        /// The process's name, UTF-8 padded with NUL bytes.
        pub process: [u8; PROCESS_NAME_LEN],
        /// [`ProcessState`] code: 0 starting, 1 ready, 2 stopping, 3 done.
        #[code(ProcessState)]
        pub state: u32,
        pub _pad: u32,
    }
}

const _: () = assert!(size_of::<CellStatus>() == 48);
topic!(CellStatus, "cell/status", Delivery::LatestWins, 16);

impl CellStatus {
    /// The announcement of `process` (at most 16 bytes of UTF-8) in `state`; `None` when the
    /// name is empty or too long.
    pub fn new(header: Header, process: &str, state: ProcessState) -> Option<Self> {
        let bytes = process.as_bytes();
        if bytes.is_empty() || bytes.len() > PROCESS_NAME_LEN || bytes.contains(&0) {
            return None;
        }
        let mut name = [0u8; PROCESS_NAME_LEN];
        name[..bytes.len()].copy_from_slice(bytes);
        Some(CellStatus {
            header,
            process: name,
            state: state.code(),
            _pad: 0,
        })
    }

    /// The process's name, `None` when the bytes are not UTF-8.
    pub fn process_name(&self) -> Option<&str> {
        let end = self.process.iter().position(|&b| b == 0).unwrap_or(PROCESS_NAME_LEN);
        core::str::from_utf8(&self.process[..end]).ok()
    }

    /// The announced state, `None` when the code is unknown.
    pub const fn state(&self) -> Option<ProcessState> {
        ProcessState::from_code(self.state)
    }

    fn check(&self) -> Result<(), SampleError> {
        check_at_most(
            "cell/status",
            "state",
            self.state,
            ProcessState::MAX,
            ProcessState::RANGE,
        )?;
        match self.process_name() {
            Some(name) if !name.is_empty() => Ok(()),
            _ => Err(SampleError::Invalid {
                topic: "cell/status",
                field: "process",
                why: "is empty or not UTF-8",
            }),
        }
    }
}
