//! `throw/started` and `arm/load`: the servo's side of a throw.

use iceoryx2::prelude::*;

use super::{topic, wire_struct, Header};
use crate::topic::check_finite;
use crate::{Delivery, SampleError};

wire_struct! {
    /// A throw began: the part is on the arm and the arm follows the plan from `start_ns`.
    /// Topic `throw/started`, never dropped. `header.throw_id` is the part's id.
    #[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::ThrowStarted")]
    pub struct ThrowStarted {
        pub header: Header,
        /// The part thrown.
        pub part_id: u64,
        /// Cell time the planned motion starts, ns.
        pub start_ns: u64,
        /// Cell time of the planned release, ns.
        pub release_ns: u64,
        /// Cell time the part is to reach its goal (release + flight time), ns: the time the
        /// camera fit and the ground truth report z at.
        pub goal_ns: u64,
        /// The part's kind and how it lies on the arm, as its plan says: which markers the camera
        /// sees, where.
        pub kind: u32,
        pub presentation: u32,
    }
}

const _: () = assert!(size_of::<ThrowStarted>() == 64);
topic!(ThrowStarted, "throw/started", Delivery::Lossless);

impl ThrowStarted {
    fn check(&self) -> Result<(), SampleError> {
        if !(self.start_ns <= self.release_ns && self.release_ns <= self.goal_ns) {
            return Err(SampleError::Invalid {
                topic: "throw/started",
                field: "goal_ns",
                why: "times out of order",
            });
        }
        Ok(())
    }
}

wire_struct! {
    /// Load the next part onto the arm, its centre of mass at `radius` along the arm, where the
    /// arm now rests. Topic `arm/load` (servo → feeder), never dropped; `header.throw_id` is the
    /// part's id.
    #[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::ArmLoad")]
    pub struct ArmLoad {
        pub header: Header,
        pub part_id: u64,
        /// m.
        pub radius: f64,
    }
}

const _: () = assert!(size_of::<ArmLoad>() == 40);
topic!(ArmLoad, "arm/load", Delivery::Lossless);

impl ArmLoad {
    fn check(&self) -> Result<(), SampleError> {
        check_finite("arm/load", "radius", &[self.radius])?;
        if self.radius <= 0.0 {
            return Err(SampleError::Invalid {
                topic: "arm/load",
                field: "radius",
                why: "must be positive",
            });
        }
        Ok(())
    }
}
