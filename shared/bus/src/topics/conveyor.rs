//! `conveyor/part`: a part arrived at the pick position.

use iceoryx2::prelude::*;

use super::{topic, wire_struct, Header};
use crate::{Delivery, SampleError};

wire_struct! {
    /// A part ready to be thrown: it reached the pick position at the header's time. Topic
    /// `conveyor/part`, never dropped.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::ConveyorPart")]
    pub struct ConveyorPart {
        pub header: Header,
        /// The part's id, unique within a run.
        pub part_id: u64,
        /// The part's kind, an index into the cell's part list.
        pub kind: u32,
        /// How it lies: an index into its kind's presentations (0: as its outline is given).
        pub presentation: u32,
        /// When it came onto the conveyor, cell time, ns (at most the header's time: it waited
        /// on the conveyor between the two).
        pub on_conveyor_ns: u64,
    }
}

const _: () = assert!(size_of::<ConveyorPart>() == 48);
topic!(ConveyorPart, "conveyor/part", Delivery::Lossless);

impl ConveyorPart {
    /// Every value of every field is acceptable on the wire; whether `kind` and
    /// `presentation` name a configured part is the receiver's question.
    fn check(&self) -> Result<(), SampleError> {
        Ok(())
    }
}
