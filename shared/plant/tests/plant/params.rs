//! Parameters: defaults differ from the nominal model, bad fields are named, bad commands
//! do not panic.

use throwcell_plant::{Plant, PlantError, PlantParams};

fn field_of(params: &PlantParams) -> String {
    match params.validate() {
        Err(PlantError::InvalidParam { field, .. }) => field,
        other => panic!("expected an invalid field, got {other:?}"),
    }
}

#[test]
fn defaults_are_valid_and_differ_from_the_nominal_cell() {
    let p = PlantParams::default();
    p.validate().unwrap();
    let nominal = throwcell_model::Cell::paper();
    let j = p.arm.inertia();
    assert!(
        j > 1.01 * nominal.arm.inertia && j < 1.06 * nominal.arm.inertia,
        "J = {j}"
    );
    assert!((p.arm.plate_mass() - nominal.arm.mass).abs() < 1e-3);
    assert!(p.part.mass > nominal.part.mass);
    assert!(p.arm.torque_constant_error != 0.0 && p.arm.viscous_friction > 0.0);
    assert_eq!(p.arm.reach(), nominal.arm.reach);
    assert_eq!(p.arm.tau_max, nominal.arm.tau_max);
    assert_eq!((p.nests[0].x, p.nests[0].y), (0.0, 0.4));
}

#[test]
fn validation_names_the_bad_field() {
    let mut p = PlantParams::default();
    p.arm.tau_max = -1.0;
    assert_eq!(field_of(&p), "arm.tau_max");
    let mut p = PlantParams::default();
    p.nests.push(Default::default());
    p.nests[1].inner_width = f64::NAN;
    assert_eq!(field_of(&p), "nests[1].inner_width");
    let mut p = PlantParams::default();
    p.camera.markers.truncate(1);
    assert_eq!(field_of(&p), "camera.markers");
    let mut p = PlantParams::default();
    p.solver.steps_per_tick = 0;
    assert_eq!(field_of(&p), "solver.steps_per_tick");
    let mut p = PlantParams::default();
    p.solver.release_steps_per_tick = 2048;
    assert_eq!(field_of(&p), "solver.release_steps_per_tick");
    let mut p = PlantParams::default();
    p.solver.edge_steps_per_tick = 1000;
    assert_eq!(field_of(&p), "solver.edge_steps_per_tick", "not a multiple of 256");
    let mut p = PlantParams::default();
    p.solver.edge_band = -1.0e-6;
    assert_eq!(field_of(&p), "solver.edge_band");
    let mut p = PlantParams::default();
    p.solver.slide_steps_per_tick = 512;
    assert_eq!(
        field_of(&p),
        "solver.slide_steps_per_tick",
        "finer than the release's steps"
    );
    let mut p = PlantParams::default();
    p.solver.liftoff_time = 2.0e-3;
    assert_eq!(field_of(&p), "solver.liftoff_time", "longer than a tick");
    let mut p = PlantParams::default();
    p.solver.liftoff_push = 1.5;
    assert_eq!(field_of(&p), "solver.liftoff_push", "more than the part's weight");
    let mut p = PlantParams::default();
    p.solver.touch_steps_per_tick = 512;
    assert_eq!(
        field_of(&p),
        "solver.touch_steps_per_tick",
        "finer than the release's steps"
    );
    let mut p = PlantParams::default();
    p.solver.rest_steps_per_tick = 32;
    assert_eq!(
        field_of(&p),
        "solver.rest_steps_per_tick",
        "more than the ordinary steps"
    );
    let mut p = PlantParams::default();
    p.solver.contact_prediction = 0.0;
    assert_eq!(field_of(&p), "solver.contact_prediction");
    let mut p = PlantParams::default();
    p.stoppers.height = 0.05;
    assert_eq!(field_of(&p), "stoppers.height");
    let mut p = PlantParams::default();
    p.camera.frame_rate = 5000.0;
    assert_eq!(field_of(&p), "camera.frame_rate");
    let mut p = PlantParams::default();
    p.part.mass = f64::INFINITY;
    assert!(Plant::new(&p).is_err());
    let message = Plant::new(&p).err().unwrap().to_string();
    assert!(message.contains("part.mass"), "{message}");
}

#[test]
fn deserialises_with_defaults_and_rejects_unknown_fields() {
    let p: PlantParams = serde_json::from_str(r#"{"arm": {"motor_inertia": 0.03}, "seed": 7}"#).unwrap();
    assert_eq!(p.arm.motor_inertia, 0.03);
    assert_eq!(p.arm.length, 0.62);
    assert_eq!(p.seed, 7);
    assert!(serde_json::from_str::<PlantParams>(r#"{"arm": {"inertia": 0.06}}"#).is_err());
    let back: PlantParams = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(back, p);
}

#[test]
fn bad_commands_and_requests_do_not_panic() {
    let mut plant = Plant::new(&PlantParams::default()).unwrap();
    plant.load_part(0.2, 0.0).unwrap();
    for command in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let r = plant.step(command);
        assert!(r.invalid_command && r.tau_applied == 0.0 && r.theta.is_finite());
    }
    assert_eq!(plant.invalid_commands(), 3);
    let r = plant.step(1e6);
    assert!(r.saturated && !r.invalid_command);
    assert!((r.tau_applied - 18.0 * 0.98).abs() < 1e-9);
    assert!(matches!(
        plant.load_part(0.5, 0.0),
        Err(PlantError::RadiusOutOfRange { .. })
    ));
    assert!(matches!(
        plant.load_part(f64::NAN, 0.0),
        Err(PlantError::RadiusOutOfRange { .. })
    ));
    assert!(matches!(
        plant.load_part(0.2, f64::NAN),
        Err(PlantError::InvalidAngle { .. })
    ));
    assert!(matches!(plant.reset(2.0), Err(PlantError::InvalidAngle { .. })));
    assert!(
        plant.part_pose().is_some(),
        "a refused request leaves the plant as it was"
    );
}
