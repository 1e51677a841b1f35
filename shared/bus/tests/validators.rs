//! Every sample validator takes every bit pattern a reader may be handed without panicking,
//! and refuses a non-finite number where a sample carries a measured or planned value.
//! Property-based (proptest): 70,000 arbitrary samples per topic, 15 topics.

use proptest::prelude::*;
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmState, CameraMarkers, CellLanding, CellStatus, ConveyorPart, ConveyorRoute, FrameAck,
    PalletSwapped, PlanRequest, PlanTrajectory, RecordAck, ThrowOutcome, ThrowStarted,
};
use throwcell_bus::{RawSample, Topic};

const CASES: u32 = 70_000;

/// Validates the sample that `bytes` (any bit pattern, `size_of::<T>()` long) hold, twice:
/// the verdict must not panic and must be the same both times.
fn verdict<T: RawSample>(bytes: &[u8]) -> bool {
    let sample = T::from_bytes(bytes).expect("as many bytes as the sample");
    let first = sample.validate().is_ok();
    assert_eq!(first, sample.validate().is_ok(), "{}", T::NAME);
    first
}

fn bytes_of<T>() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(any::<u8>(), size_of::<T>())
}

macro_rules! never_panics {
    ($($name:ident: $ty:ty),* $(,)?) => {
        proptest! {
            #![proptest_config(ProptestConfig { cases: CASES, ..ProptestConfig::default() })]
            $(
                #[test]
                fn $name(bytes in bytes_of::<$ty>()) {
                    verdict::<$ty>(&bytes);
                }
            )*
        }
    };
}

never_panics! {
    arm_state: ArmState,
    arm_command: ArmCommand,
    arm_load: ArmLoad,
    camera_markers: CameraMarkers,
    cell_landing: CellLanding,
    cell_status: CellStatus,
    conveyor_part: ConveyorPart,
    conveyor_route: ConveyorRoute,
    frame_ack: FrameAck,
    pallet_swapped: PalletSwapped,
    plan_request: PlanRequest,
    plan_trajectory: PlanTrajectory,
    record_ack: RecordAck,
    throw_outcome: ThrowOutcome,
    throw_started: ThrowStarted,
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2_000, ..ProptestConfig::default() })]

    /// A plan request whose goal or braking holds a non-finite number is refused, whatever
    /// the rest holds.
    #[test]
    fn a_plan_request_with_a_non_finite_number_is_refused(
        goal in proptest::array::uniform4(prop_oneof![Just(f64::NAN), Just(f64::INFINITY), any::<f64>()]),
        braking in prop_oneof![Just(f64::NAN), Just(f64::NEG_INFINITY), any::<f64>()],
        intent in 0u32..2,
    ) {
        let request = PlanRequest { goal, braking, intent, ..PlanRequest::default() };
        let finite = goal.iter().all(|v| v.is_finite()) && braking.is_finite();
        prop_assert_eq!(request.validate().is_ok(), finite);
    }

    /// An arm state with a non-finite angle, speed or torque is refused.
    #[test]
    fn an_arm_state_with_a_non_finite_number_is_refused(
        theta in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), -10.0..10.0f64],
        theta_dot in prop_oneof![Just(f64::NAN), -100.0..100.0f64],
        tau_applied in prop_oneof![Just(f64::NEG_INFINITY), -100.0..100.0f64],
    ) {
        let state = ArmState { theta, theta_dot, tau_applied, ..ArmState::default() };
        if !(theta.is_finite() && theta_dot.is_finite() && tau_applied.is_finite()) {
            prop_assert!(state.validate().is_err());
        }
    }
}
