//! `camera/markers` (simulator or camera → vision): marker positions of one frame.

use iceoryx2::prelude::*;

use super::{topic, wire_struct, Header};
use crate::topic::{check_at_most, check_finite};
use crate::{Delivery, SampleError};

/// Markers a frame can carry.
pub const MAX_MARKERS: usize = 4;

wire_struct! {
    /// The part's markers seen in one camera frame. Topic `camera/markers`, may drop old samples.
    #[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::CameraMarkers")]
    pub struct CameraMarkers {
        pub header: Header,
        /// Frame number of the camera.
        pub frame: u64,
        /// Valid entries at the start of `markers`, 0..=4.
        pub count: u32,
        pub _pad: u32,
        /// Marker positions (x, y) in the cell frame, m; entries past `count` are ignored.
        pub markers: [[f64; 2]; MAX_MARKERS],
    }
}

const _: () = assert!(size_of::<CameraMarkers>() == 104);
topic!(CameraMarkers, "camera/markers", Delivery::LatestWins);

impl CameraMarkers {
    /// The valid markers, `None` when `count` exceeds [`MAX_MARKERS`].
    pub fn valid_markers(&self) -> Option<&[[f64; 2]]> {
        self.markers.get(..usize::try_from(self.count).ok()?)
    }

    fn check(&self) -> Result<(), SampleError> {
        check_at_most("camera/markers", "count", self.count, MAX_MARKERS as u32, "0..=4")?;
        for marker in self.valid_markers().unwrap_or_default() {
            check_finite("camera/markers", "markers", marker)?;
        }
        Ok(())
    }
}
