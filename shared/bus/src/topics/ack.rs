//! `camera/ack` (vision → simulator) and `record/ack` (recorder → simulator): how far the readers
//! the simulator waits for in lock-step have read.

use iceoryx2::prelude::*;

use super::{topic, Header};
use crate::{Delivery, SampleError};

/// The newest camera frame vision has taken in, sent after each frame it reads. Only the
/// newest matters, so the topic keeps the newest. In lock-step the simulator sends a frame only
/// while vision is at most a few frames behind, fewer than vision's buffer holds, so no frame is
/// overwritten unread; in real time it does not wait and a slow vision may miss frames.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize)]
#[repr(C)]
#[type_name("throwcell::FrameAck")]
pub struct FrameAck {
    /// `time_ns` and `throw_id` are the frame's.
    pub header: Header,
    /// The `frame` number of the newest `camera/markers` sample read.
    pub frame: u64,
}

const _: () = assert!(size_of::<FrameAck>() == 32);
topic!(FrameAck, "camera/ack", Delivery::LatestWins);

impl FrameAck {
    /// Every frame number is acceptable.
    fn check(&self) -> Result<(), SampleError> {
        Ok(())
    }
}

/// How far the run's recorder has read the cell's streams: the newest `arm/state` tick it had
/// seen when it last emptied every subscription, sent after each such pass. In lock-step with a
/// recorder the simulator steps a tick only while the recorder is at most a few ticks behind, so
/// a recording holds every sample of every topic, however fast the cell runs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize)]
#[repr(C)]
#[type_name("throwcell::RecordAck")]
pub struct RecordAck {
    pub header: Header,
    /// The `tick` of the newest `arm/state` sample read.
    pub tick: u64,
}

const _: () = assert!(size_of::<RecordAck>() == 32);
topic!(RecordAck, "record/ack", Delivery::LatestWins);

impl RecordAck {
    /// Every tick is acceptable.
    fn check(&self) -> Result<(), SampleError> {
        Ok(())
    }
}
