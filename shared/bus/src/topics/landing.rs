//! `cell/landing` (simulator → evaluation): where a part really landed.

use iceoryx2::prelude::*;

use super::{topic, Header};
use crate::topic::{check_at_most, check_finite};
use crate::{Delivery, SampleError};

/// The ground truth of one throw. Topic `cell/landing`, never dropped.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
#[repr(C)]
#[type_name("throwcell::CellLanding")]
pub struct CellLanding {
    pub header: Header,
    /// The part that was thrown.
    pub part_id: u64,
    /// 1 when the part came to rest in a nest, 0 when it missed.
    pub caught: u32,
    /// The nest it came to rest in (meaningful when `caught` is 1).
    pub nest: u32,
    /// The true z = (x m, y m, φ rad, ẏ m/s) at the goal time.
    pub z_true: [f64; 4],
    /// The part's rest pose (x m, y m, φ rad).
    pub rest_pose: [f64; 3],
}

const _: () = assert!(size_of::<CellLanding>() == 96);
topic!(CellLanding, "cell/landing", Delivery::Lossless);

impl CellLanding {
    /// Whether the part came to rest in a nest.
    pub const fn is_caught(&self) -> bool {
        self.caught == 1
    }

    fn check(&self) -> Result<(), SampleError> {
        check_at_most("cell/landing", "caught", self.caught, 1, "0 or 1")?;
        check_finite("cell/landing", "z_true", &self.z_true)?;
        check_finite("cell/landing", "rest_pose", &self.rest_pose)
    }
}
