//! One `#[repr(C)]`, fixed-size sample type per topic.
//!
//! Units are SI (m, rad, s, N·m) unless a field says otherwise; times on the bus are the cell
//! clock in ns (the simulated time when the simulator runs in lock-step). Padding is explicit
//! (`_pad` fields, always 0), and each size is checked at compile time so that a change of layout
//! cannot go unnoticed by the other processes.

mod ack;
mod arm;
mod camera;
mod conveyor;
mod landing;
mod outcome;
mod pallet;
mod plan;
mod route;
mod status;
mod throw;
mod wire;

pub use ack::{FrameAck, RecordAck};
pub use arm::{ArmCommand, ArmMode, ArmState};
pub use camera::{CameraMarkers, MAX_MARKERS};
pub use conveyor::ConveyorPart;
pub use landing::CellLanding;
pub use outcome::{ThrowOutcome, ThrowStatus};
pub use pallet::PalletSwapped;
pub use plan::{
    PlanIntent, PlanRefusal, PlanRequest, PlanStatus, PlanTrajectory, MAX_CONTROL_POINTS, MAX_REACH_INTERVALS,
    MAX_SEGMENTS,
};
pub use route::{ConveyorRoute, Route, NO_NEST};
pub use status::{CellStatus, ProcessState, PROCESS_NAME_LEN};
pub use throw::{ArmLoad, ThrowStarted};

use iceoryx2::prelude::*;

pub(crate) use crate::layout::wire_struct;

wire_struct! {
    /// The header every sample starts with.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::Header")]
    pub struct Header {
        /// Sequence number: the publisher's count of its samples (1, 2, …), set as it sends.
        /// A restarted process's publisher starts again from 1 (see [`crate::Publisher::send`]).
        pub seq: u64,
        /// Cell clock when the sample was made, ns.
        pub time_ns: u64,
        /// The throw the sample belongs to; 0 when it belongs to none.
        pub throw_id: u64,
    }
}

impl Header {
    /// A header with the given sequence number, cell time (ns) and throw.
    pub const fn new(seq: u64, time_ns: u64, throw_id: u64) -> Self {
        Header { seq, time_ns, throw_id }
    }
}

const _: () = assert!(size_of::<Header>() == 24);

/// Implements [`Topic`](crate::Topic) for a sample type with a `header` field.
macro_rules! topic {
    ($ty:ty, $name:literal, $delivery:expr) => {
        topic!($ty, $name, $delivery, 4);
    };
    ($ty:ty, $name:literal, $delivery:expr, $publishers:expr) => {
        // SAFETY: every sample type here is declared with `wire_struct!`: `#[repr(C)]` with
        // explicit padding fields (its size is asserted to be the sum of its fields'), and it
        // holds only integers and floats.
        unsafe impl $crate::RawSample for $ty {}

        impl $crate::Topic for $ty {
            const NAME: &'static str = $name;
            const DELIVERY: $crate::Delivery = $delivery;
            const MAX_PUBLISHERS: usize = $publishers;

            fn header(&self) -> &$crate::topics::Header {
                &self.header
            }

            fn header_mut(&mut self) -> &mut $crate::topics::Header {
                &mut self.header
            }

            fn validate(&self) -> Result<(), $crate::SampleError> {
                self.check()
            }
        }
    };
}
pub(crate) use topic;
