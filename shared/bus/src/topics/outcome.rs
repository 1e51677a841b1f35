//! `throw/outcome` (vision → learning): the state z measured from the camera for one throw.

use iceoryx2::prelude::*;

use super::wire::wire_enum;
use super::{topic, wire_struct, Header};
use crate::topic::{check_at_most, check_finite};
use crate::{Delivery, SampleError};

wire_enum! {
    /// How the measurement of a throw ended.
    pub enum ThrowStatus: u32 {
        /// The flight was fitted; `z` and the residuals are valid.
        Fitted = 0,
        /// Too few marker frames to fit the flight.
        TooFewSamples = 1,
        /// The fit did not converge.
        FitFailed = 2,
        /// The camera fit was restarted during the flight: its frames are lost.
        Lost = 3,
    }
}

wire_struct! {
    /// The measured outcome of one throw. Topic `throw/outcome`, never dropped.
    #[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::ThrowOutcome")]
    pub struct ThrowOutcome {
        pub header: Header,
        /// Measured z = (x m, y m, φ rad, ẏ m/s) at the goal time.
        pub z: [f64; 4],
        /// RMS position residual of the flight fit, m.
        pub residual_pos: f64,
        /// RMS angle residual of the flight fit, rad.
        pub residual_phi: f64,
        /// Marker frames the fit used.
        pub samples: u32,
        /// [`ThrowStatus`] code: 0 fitted, 1 too few samples, 2 fit failed.
        #[code(ThrowStatus)]
        pub status: u32,
        /// Camera frames of this flight that reached the fit, used or not.
        pub frames_received: u32,
        pub _pad: u32,
    }
}

const _: () = assert!(size_of::<ThrowOutcome>() == 88);
topic!(ThrowOutcome, "throw/outcome", Delivery::Lossless);

impl ThrowOutcome {
    /// The outcome's status, `None` when the code is unknown.
    pub const fn status(&self) -> Option<ThrowStatus> {
        ThrowStatus::from_code(self.status)
    }

    /// The measured z when the flight was fitted and every value is finite.
    pub fn fitted_z(&self) -> Option<[f64; 4]> {
        (self.status() == Some(ThrowStatus::Fitted) && self.check().is_ok()).then_some(self.z)
    }

    /// A failed measurement may leave `z` and the residuals unset (NaN); a fitted one may not.
    fn check(&self) -> Result<(), SampleError> {
        check_at_most(
            "throw/outcome",
            "status",
            self.status,
            ThrowStatus::MAX,
            ThrowStatus::RANGE,
        )?;
        if self.status == ThrowStatus::Fitted.code() {
            check_finite("throw/outcome", "z", &self.z)?;
            check_finite("throw/outcome", "residual_pos", &[self.residual_pos])?;
            check_finite("throw/outcome", "residual_phi", &[self.residual_phi])?;
        }
        Ok(())
    }
}
