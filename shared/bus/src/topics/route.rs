//! `conveyor/route` (scheduler → conveyor): what becomes of a part that arrived.

use iceoryx2::prelude::*;

use super::wire::wire_enum;
use super::{topic, wire_struct, Header};
use crate::topic::check_at_most;
use crate::{Delivery, SampleError};

wire_enum! {
    /// Where the conveyor sends a part.
    pub enum Route: u32 {
        /// The part waits at the pick position for the arm: its plan is on `plan/trajectory`.
        Throw = 0,
        /// No throw is assigned to the part: it stays on the belt and goes round again.
        Recirculate = 1,
        /// No throw can place the part (the planner refused it): it goes to the reject bin.
        Reject = 2,
    }
}

wire_struct! {
    /// The scheduler's decision on one part of `conveyor/part`, sent once per part and never
    /// dropped. It follows the part's `plan/trajectory` when the part is to be thrown, so whoever
    /// has seen the route has the plan too. In lock-step the simulator holds the cell clock from a
    /// part's arrival until its route.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::ConveyorRoute")]
    pub struct ConveyorRoute {
        pub header: Header,
        /// The part of `conveyor/part` this decides.
        pub part_id: u64,
        /// A [`Route`] code.
        #[code(Route)]
        pub route: u32,
        /// The nest a thrown part is aimed at (sort scenario); for a rejected part, the nest it was
        /// given that no throw reaches, which is not used again until its pallet is replaced (so
        /// the pallet counts as full without it); [`NO_NEST`] for none.
        pub nest: u32,
    }
}

/// [`ConveyorRoute::nest`] of a part not aimed at a nest.
pub const NO_NEST: u32 = u32::MAX;

const _: () = assert!(size_of::<ConveyorRoute>() == 40);
topic!(ConveyorRoute, "conveyor/route", Delivery::Lossless);

impl ConveyorRoute {
    /// The route, if the code is one.
    pub const fn route(&self) -> Option<Route> {
        Route::from_code(self.route)
    }

    /// The nest id the part is aimed at, if any.
    pub const fn nest(&self) -> Option<u32> {
        match self.nest {
            NO_NEST => None,
            n => Some(n),
        }
    }

    fn check(&self) -> Result<(), SampleError> {
        check_at_most("conveyor/route", "route", self.route, Route::MAX, Route::RANGE)
    }
}
