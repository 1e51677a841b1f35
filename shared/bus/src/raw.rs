//! Samples as bytes: what a recording stores and a replay sends again.

use iceoryx2::prelude::ZeroCopySend;

use crate::layout::WireStruct;
use crate::Topic;

/// A topic type whose samples can be stored as their raw bytes and read back.
///
/// Implemented for every type in [`topics`](crate::topics) and for no other; its
/// [`WireStruct::LAYOUT`] says which bytes hold which field.
///
/// # Safety
///
/// `Self` is `#[repr(C)]`, has no implicit padding (every byte belongs to a field) and every bit
/// pattern of its bytes is a valid value (its fields are integers, floats and arrays of them).
pub unsafe trait RawSample: Topic + WireStruct {
    /// The bytes of `sample`, `size_of::<Self>()` of them.
    fn as_bytes(&self) -> &[u8] {
        // SAFETY: no padding (trait contract), so every byte is initialised.
        unsafe { core::slice::from_raw_parts((self as *const Self).cast::<u8>(), size_of::<Self>()) }
    }

    /// The sample these bytes hold; `None` unless exactly `size_of::<Self>()` are given.
    fn from_bytes(bytes: &[u8]) -> Option<Self> {
        if bytes.len() != size_of::<Self>() {
            return None;
        }
        // SAFETY: the length matches and every bit pattern is a valid value (trait contract);
        // `read_unaligned` needs no alignment.
        Some(unsafe { core::ptr::read_unaligned(bytes.as_ptr().cast::<Self>()) })
    }

    /// The type's name on the bus (what iceoryx2 checks when processes meet), e.g.
    /// `throwcell::ArmState`.
    fn type_name_on_bus() -> &'static str {
        // SAFETY: only reads the name the type was declared with.
        unsafe { <Self as ZeroCopySend>::type_name() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topics::{ArmState, CellStatus, Header, PlanTrajectory, ProcessState};

    #[test]
    fn samples_survive_the_trip_through_bytes() {
        let state = ArmState {
            header: Header::new(7, 1_000, 3),
            tick: 7,
            theta: -0.5,
            theta_dot: 1.25,
            tau_applied: f64::NAN,
        };
        let bytes = state.as_bytes();
        assert_eq!(bytes.len(), 56);
        let back = ArmState::from_bytes(bytes).unwrap();
        assert_eq!(back.as_bytes(), bytes);
        assert!(ArmState::from_bytes(&bytes[1..]).is_none());

        let status = CellStatus::new(Header::default(), "vision", ProcessState::Ready).unwrap();
        assert_eq!(CellStatus::from_bytes(status.as_bytes()), Some(status));
        let mut plan = PlanTrajectory::default();
        assert!(plan.set_control_points(&[0.0, 0.1, 0.2, 0.3, 0.4]));
        assert_eq!(PlanTrajectory::from_bytes(plan.as_bytes()), Some(plan));
        assert_eq!(ArmState::type_name_on_bus(), "throwcell::ArmState");
    }
}
