//! `cell/pallet`: a full pallet was replaced by an empty one.

use iceoryx2::prelude::*;

use super::{topic, wire_struct, Header};
use crate::{Delivery, SampleError};

wire_struct! {
    /// An empty pallet stands where pallet `pallet_id` stood: its nests are free and the parts it
    /// held are gone. Topic `cell/pallet`, never dropped.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::PalletSwapped")]
    pub struct PalletSwapped {
        pub header: Header,
        /// The pallet's id, as in the cell configuration's `[sort]` layout.
        pub pallet_id: u32,
        pub _pad: u32,
    }
}

const _: () = assert!(size_of::<PalletSwapped>() == 32);
topic!(PalletSwapped, "cell/pallet", Delivery::Lossless);

impl PalletSwapped {
    /// Every id is acceptable on the wire; whether it names a configured pallet is the
    /// receiver's question.
    fn check(&self) -> Result<(), SampleError> {
        Ok(())
    }
}
