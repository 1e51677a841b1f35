//! Sample validation and the wait strategy's configuration form, without the bus.

use throwcell_bus::topics::*;
use throwcell_bus::{Delivery, SampleError, Topic, WaitStrategy};

fn planned() -> PlanTrajectory {
    let mut plan = PlanTrajectory {
        status: PlanStatus::Planned.code(),
        dt: 0.02,
        release: [0.364, 9.32, 0.25, 0.3],
        release_time: 0.2,
        ..Default::default()
    };
    assert!(plan.set_control_points(&[0.0; 13]));
    plan
}

#[test]
fn topic_names_and_delivery() {
    assert_eq!(ArmState::NAME, "arm/state");
    assert_eq!(ArmCommand::NAME, "arm/command");
    assert_eq!(CameraMarkers::NAME, "camera/markers");
    assert_eq!(ConveyorPart::NAME, "conveyor/part");
    assert_eq!(CellLanding::NAME, "cell/landing");
    assert_eq!(ThrowOutcome::NAME, "throw/outcome");
    assert_eq!(PlanRequest::NAME, "plan/request");
    assert_eq!(PlanTrajectory::NAME, "plan/trajectory");
    assert_eq!(CellStatus::NAME, "cell/status");
    assert_eq!(ConveyorRoute::NAME, "conveyor/route");
    assert_eq!(FrameAck::NAME, "camera/ack");
    for lossless in [
        ConveyorRoute::DELIVERY,
        ConveyorPart::DELIVERY,
        CellLanding::DELIVERY,
        ThrowOutcome::DELIVERY,
        PlanRequest::DELIVERY,
        PlanTrajectory::DELIVERY,
    ] {
        assert_eq!(lossless, Delivery::Lossless);
    }
    for lossy in [
        ArmState::DELIVERY,
        ArmCommand::DELIVERY,
        CameraMarkers::DELIVERY,
        FrameAck::DELIVERY,
    ] {
        assert_eq!(lossy, Delivery::LatestWins);
    }
}

#[test]
fn defaults_are_valid_where_the_wire_allows_zero() {
    assert!(ArmState::default().validate().is_ok());
    assert!(ArmCommand::default().validate().is_ok());
    assert!(CameraMarkers::default().validate().is_ok());
    assert!(ConveyorPart::default().validate().is_ok());
    assert!(CellLanding::default().validate().is_ok());
    assert!(ThrowOutcome::default().validate().is_ok());
    assert!(PlanRequest::default().validate().is_ok());
    assert!(ConveyorRoute::default().validate().is_ok());
    assert!(FrameAck::default().validate().is_ok());
    // A planned trajectory needs segments and Δt; an empty process name is no announcement.
    assert!(PlanTrajectory::default().validate().is_err());
    assert!(CellStatus::default().validate().is_err());
}

#[test]
fn non_finite_values_are_named() {
    let state = ArmState {
        theta: f64::NAN,
        ..Default::default()
    };
    assert!(matches!(
        state.validate(),
        Err(SampleError::NotFinite { field: "theta", .. })
    ));
    let command = ArmCommand {
        tau: f64::INFINITY,
        ..Default::default()
    };
    assert!(matches!(
        command.validate(),
        Err(SampleError::NotFinite { field: "tau", .. })
    ));
    let request = PlanRequest {
        goal: [0.0, 0.4, f64::NAN, 0.0],
        ..Default::default()
    };
    assert!(matches!(
        request.validate(),
        Err(SampleError::NotFinite { field: "goal", .. })
    ));
    let request = PlanRequest {
        braking: f64::NAN,
        ..Default::default()
    };
    assert!(matches!(
        request.validate(),
        Err(SampleError::NotFinite { field: "braking", .. })
    ));
    let mut plan = planned();
    plan.control[12] = f64::NEG_INFINITY;
    assert!(matches!(
        plan.validate(),
        Err(SampleError::NotFinite { field: "control", .. })
    ));
    // Past the valid control points nothing is looked at.
    let mut plan = planned();
    plan.control[20] = f64::NAN;
    assert!(plan.validate().is_ok());
}

#[test]
fn codes_and_counts_out_of_range_are_rejected() {
    let command = ArmCommand {
        mode: 5,
        ..Default::default()
    };
    assert!(command.mode().is_none());
    assert!(matches!(
        command.validate(),
        Err(SampleError::OutOfRange { field: "mode", .. })
    ));
    let markers = CameraMarkers {
        count: 5,
        ..Default::default()
    };
    assert!(markers.valid_markers().is_none());
    assert!(markers.validate().is_err());
    let landing = CellLanding {
        caught: 2,
        ..Default::default()
    };
    assert!(landing.validate().is_err());
}

#[test]
fn control_points_follow_segments() {
    let plan = planned();
    assert_eq!(plan.segments, 10);
    assert_eq!(plan.control_points().map(<[f64]>::len), Some(13));
    assert!(plan.validate().is_ok());
    for segments in [0, MAX_SEGMENTS as u32 + 1, u32::MAX] {
        let bad = PlanTrajectory { segments, ..plan };
        assert!(bad.control_points().is_none(), "{segments}");
        assert!(matches!(
            bad.validate(),
            Err(SampleError::OutOfRange { field: "segments", .. })
        ));
    }
    let mut full = plan;
    assert!(full.set_control_points(&[0.1; MAX_CONTROL_POINTS]));
    assert_eq!(full.control_points().map(<[f64]>::len), Some(32));
    assert!(!full.set_control_points(&[0.0; 3]));
    assert!(!full.set_control_points(&[0.0; 33]));
    let no_dt = PlanTrajectory { dt: 0.0, ..plan };
    assert!(no_dt.validate().is_err());
}

#[test]
fn a_failed_plan_or_measurement_may_carry_nan() {
    let failed = PlanTrajectory {
        status: PlanStatus::OutOfReach.code(),
        refusal: PlanRefusal::AngleBeyondLimit.code(),
        dt: f64::NAN,
        ..Default::default()
    };
    assert!(failed.validate().is_ok());
    assert!(failed.control_points().is_none());
    let unknown = PlanTrajectory { status: -1, ..failed };
    assert!(unknown.validate().is_err());
    let unknown = PlanTrajectory { refusal: 12, ..failed };
    assert!(matches!(
        unknown.validate(),
        Err(SampleError::OutOfRange { field: "refusal", .. })
    ));
    let outcome = ThrowOutcome {
        status: ThrowStatus::TooFewSamples.code(),
        z: [f64::NAN; 4],
        ..Default::default()
    };
    assert!(outcome.validate().is_ok());
    assert_eq!(outcome.fitted_z(), None);
    let fitted = ThrowOutcome { status: 0, ..outcome };
    assert!(fitted.validate().is_err());
}

#[test]
fn refusals_carry_their_code_and_band() {
    let mut plan = PlanTrajectory::default();
    let band: Vec<[f64; 2]> = (0..10).map(|k| [k as f64 * 0.1, k as f64 * 0.1 + 0.05]).collect();
    plan.refuse(PlanRefusal::OrientationOutOfReach, &band);
    assert_eq!(plan.status(), Some(PlanStatus::OutOfReach));
    assert_eq!(plan.refusal(), Some(PlanRefusal::OrientationOutOfReach));
    assert_eq!(plan.reach_band(), Some(&band[..MAX_REACH_INTERVALS]));
    assert!(plan.validate().is_ok());
    plan.refuse(PlanRefusal::InvalidRequest, &[]);
    assert_eq!(plan.status(), Some(PlanStatus::BadInput));
    assert_eq!(plan.reach_band().map(<[[f64; 2]]>::len), Some(0));
    for code in 0..=11 {
        assert_eq!(PlanRefusal::from_code(code).map(PlanRefusal::code), Some(code));
    }
    assert_eq!(PlanRefusal::from_code(12), None);
    let too_many = PlanTrajectory {
        reach_intervals: 9,
        ..plan
    };
    assert!(matches!(
        too_many.validate(),
        Err(SampleError::OutOfRange {
            field: "reach_intervals",
            ..
        })
    ));
    let mut nan = plan;
    nan.refuse(PlanRefusal::OrientationOutOfReach, &[[f64::NAN, 1.0]]);
    assert!(matches!(
        nan.validate(),
        Err(SampleError::NotFinite { field: "reach", .. })
    ));
}

#[test]
fn status_names_round_trip() {
    let status = CellStatus::new(Header::new(1, 0, 0), "planner", ProcessState::Ready).unwrap();
    assert_eq!(status.process_name(), Some("planner"));
    assert_eq!(status.state(), Some(ProcessState::Ready));
    assert!(status.validate().is_ok());
    assert!(CellStatus::new(Header::default(), "", ProcessState::Ready).is_none());
    assert!(CellStatus::new(Header::default(), "seventeen-chars-x", ProcessState::Ready).is_none());
    let broken = CellStatus {
        process: [0xff; PROCESS_NAME_LEN],
        ..status
    };
    assert!(broken.validate().is_err());
}

#[test]
fn wait_strategy_in_toml() {
    #[derive(serde::Deserialize, serde::Serialize, PartialEq, Debug)]
    struct Servo {
        wait: WaitStrategy,
    }
    let cases = [
        ("wait = \"spin\"", WaitStrategy::Spin),
        ("wait = \"block\"", WaitStrategy::Block),
        (
            "wait = { spin_then_block = { spin_us = 50 } }",
            WaitStrategy::SpinThenBlock { spin_us: 50 },
        ),
    ];
    for (text, strategy) in cases {
        let parsed: Servo = toml::from_str(text).unwrap();
        assert_eq!(parsed.wait, strategy, "{text}");
        let again: Servo = toml::from_str(&toml::to_string(&parsed).unwrap()).unwrap();
        assert_eq!(again, parsed);
    }
    assert!(toml::from_str::<Servo>("wait = \"sleep\"").is_err());
    assert!(toml::from_str::<Servo>("wait = { spin_then_block = { spin_us = 5, x = 1 } }").is_err());
    assert_eq!(serde_json::to_string(&WaitStrategy::Spin).unwrap(), "\"spin\"");
    assert_eq!(
        "spin_then_block:20".parse(),
        Ok(WaitStrategy::SpinThenBlock { spin_us: 20 })
    );
    assert_eq!("block".parse(), Ok(WaitStrategy::Block));
    assert!("spin_then_block:x".parse::<WaitStrategy>().is_err());
}

#[test]
fn routes_round_trip_and_unknown_codes_are_named() {
    for route in [Route::Throw, Route::Recirculate, Route::Reject] {
        let r = ConveyorRoute {
            route: route.code(),
            ..Default::default()
        };
        assert_eq!(r.route(), Some(route));
        assert!(r.validate().is_ok());
    }
    let bad = ConveyorRoute {
        route: 3,
        ..Default::default()
    };
    assert_eq!(bad.route(), None);
    assert!(matches!(
        bad.validate(),
        Err(SampleError::OutOfRange { field: "route", .. })
    ));
}
