//! `cell/landing` (simulator → evaluation): where a part really landed.

use iceoryx2::prelude::*;

use super::{topic, wire_struct, Header};
use crate::topic::{check_at_most, check_finite};
use crate::{Delivery, SampleError};

wire_struct! {
    /// The ground truth of one throw. Topic `cell/landing`, never dropped.
    #[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::CellLanding")]
    pub struct CellLanding {
        pub header: Header,
        /// The part that was thrown.
        pub part_id: u64,
        /// 1 when the part came to rest in a nest, 0 when it missed.
        pub caught: u32,
        /// The nest it came to rest in (meaningful when `caught` is 1).
        pub nest: u32,
        /// 1 when the part was thrown; 0 when it was taken off the line because the arm never
        /// took it (then nothing else here means anything).
        pub thrown: u32,
        /// 1 when `z_true` holds the part's state at the goal time, 0 when that time was unknown
        /// or came after the landing.
        pub truth_known: u32,
        /// The true z = (x m, y m, φ rad, ẏ m/s) at the goal time, φ as the part lay on the arm
        /// (the goal's frame).
        pub z_true: [f64; 4],
        /// The part's rest pose (x m, y m, φ rad), φ of its kind's own frame (as nests want it).
        pub rest_pose: [f64; 3],
        /// Camera frames that saw the part (`camera/markers` with markers) during its flight.
        pub frames_published: u32,
        /// 1 when `min_clearance` holds the flight's least clearance, 0 when nothing was in its way.
        pub clearance_known: u32,
        /// The least distance between the flying part and every pallet and placed part other than
        /// its own nest, up to its nest's mouth, m (≤ 0: they touched).
        pub min_clearance: f64,
    }
}

const _: () = assert!(size_of::<CellLanding>() == 120);
topic!(CellLanding, "cell/landing", Delivery::Lossless);

impl CellLanding {
    /// Whether the part came to rest in a nest.
    pub const fn is_caught(&self) -> bool {
        self.caught == 1
    }

    /// Whether the part was thrown at all.
    pub const fn was_thrown(&self) -> bool {
        self.thrown == 1
    }

    /// The flight's least clearance, m, if anything was in its way.
    pub fn clearance(&self) -> Option<f64> {
        (self.clearance_known == 1).then_some(self.min_clearance)
    }

    /// The true z at the goal time, if known.
    pub fn truth(&self) -> Option<[f64; 4]> {
        (self.truth_known == 1).then_some(self.z_true)
    }

    fn check(&self) -> Result<(), SampleError> {
        check_at_most("cell/landing", "caught", self.caught, 1, "0 or 1")?;
        check_at_most("cell/landing", "thrown", self.thrown, 1, "0 or 1")?;
        check_at_most("cell/landing", "truth_known", self.truth_known, 1, "0 or 1")?;
        check_at_most("cell/landing", "clearance_known", self.clearance_known, 1, "0 or 1")?;
        check_finite("cell/landing", "min_clearance", &[self.min_clearance])?;
        check_finite("cell/landing", "z_true", &self.z_true)?;
        check_finite("cell/landing", "rest_pose", &self.rest_pose)
    }
}
