//! `camera/ack` (vision → simulator): how far the camera fit has read `camera/markers`.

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
