//! A part resting on the held arm stays where it was put.

use throwcell_plant::{Plant, PlantParams};

/// Holds the arm at `theta0` by PD with gravity feed-forward for `seconds` and returns the
/// largest drift of the part's centre (along, across the arm) and of its angle.
fn hold(theta0: f64, radius: f64, seconds: f64) -> (f64, f64, f64, Plant) {
    let mut plant = Plant::new(&PlantParams::default()).expect("valid parameters");
    plant.load_part(radius, theta0).expect("the part loaded");
    let p0 = plant.part_pose().expect("a part on the arm");
    let (s, c) = theta0.sin_cos();
    let mut reading = plant.arm();
    let (mut along, mut across, mut turn) = (0.0f64, 0.0f64, 0.0f64);
    let ticks = (seconds / plant.params().solver.tick).round() as usize;
    for _ in 0..ticks {
        let gravity = 0.029 * 9.81 * (radius * c - 0.015 * s);
        reading = plant.step(gravity + 400.0 * (theta0 - reading.theta) - 12.0 * reading.theta_dot);
        let p = plant.part_pose().expect("a part on the arm");
        let (dx, dy) = (p.x - p0.x, p.y - p0.y);
        along = along.max((c * dx + s * dy).abs());
        across = across.max((-s * dx + c * dy).abs());
        turn = turn.max((p.phi - p0.phi).abs());
    }
    (along, across, turn, plant)
}

#[test]
fn part_on_level_arm_stays_put() {
    let (along, across, turn, plant) = hold(0.0, 0.2, 2.0);
    assert!(along < 0.3e-3, "slid {along} m");
    assert!(across < 0.3e-3, "sank {across} m");
    assert!(turn < 1.0e-3, "turned {turn} rad");
    assert_eq!(plant.released_at(), None);
    assert_eq!(plant.landing(), None);
    assert!(plant.camera().is_none());
    let p = plant.part_pose().unwrap();
    assert!(
        (p.y - 0.015).abs() < 0.3e-3,
        "centre of mass at {} m above the plate",
        p.y
    );
}

#[test]
fn part_on_tilted_arm_is_held_by_friction_and_the_stopper() {
    // tan 0.3 = 0.31 < μ = 0.4: friction holds; tilted down, the inner stopper would catch it.
    for theta0 in [0.3, -0.3] {
        let (along, across, turn, plant) = hold(theta0, 0.15, 1.0);
        assert!(
            along < 0.3e-3 && across < 0.3e-3 && turn < 1.0e-3,
            "θ0 {theta0}: {along} {across} {turn}"
        );
        assert_eq!(plant.released_at(), None);
        assert!((plant.part_pose().unwrap().phi - theta0).abs() < 1.0e-3);
    }
}
