//! `camera/ack` (vision → simulator) and `record/ack` (recorder → simulator): how far the readers
//! the simulator waits for in lock-step have read.

use iceoryx2::prelude::*;

use super::{topic, wire_struct, Header};
use crate::{Delivery, SampleError};

wire_struct! {
    /// The newest camera frame vision has taken in, sent after each frame it reads. Only the
    /// newest matters, so the topic keeps the newest. In lock-step the simulator sends a frame only
    /// while vision is at most a few frames behind, fewer than vision's buffer holds, so no frame is
    /// overwritten unread; in real time it does not wait and a slow vision may miss frames.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::FrameAck")]
    pub struct FrameAck {
        /// `seq` counts the acknowledgements; `time_ns` and `throw_id` are the frame's.
        pub header: Header,
        /// The `frame` number of the newest `camera/markers` sample read.
        pub frame: u64,
    }
}

const _: () = assert!(size_of::<FrameAck>() == 32);
topic!(FrameAck, "camera/ack", Delivery::LatestWins);

impl FrameAck {
    /// Every frame number is acceptable.
    fn check(&self) -> Result<(), SampleError> {
        Ok(())
    }
}

wire_struct! {
    /// How far the run's recorder has read the fast topics: the cell time (`header.time_ns`) of
    /// the newest sample it took of each, sent after each of those samples. In lock-step with a
    /// recorder the simulator steps a tick only while the recorder is at most a few ticks behind
    /// on every one of them, so the recording misses none of their samples, however fast the cell
    /// runs; the lossless topics wait for the recorder anyway.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::RecordAck")]
    pub struct RecordAck {
        pub header: Header,
        /// `arm/state`, ns.
        pub state_ns: u64,
        /// `arm/command`, ns.
        pub command_ns: u64,
        /// `camera/markers`, ns.
        pub markers_ns: u64,
        /// `camera/ack`, ns.
        pub frame_ack_ns: u64,
    }
}

const _: () = assert!(size_of::<RecordAck>() == 56);
// One publisher for each of the recorder's topic threads that reports.
topic!(RecordAck, "record/ack", Delivery::LatestWins, 8);

impl RecordAck {
    /// Every time is acceptable.
    fn check(&self) -> Result<(), SampleError> {
        Ok(())
    }
}
