//! Pocket nests catch a part arriving at their goal pose with the cell's arrival errors, and
//! seat it there.

use throwcell_plant::{LandingSite, NestParams, PartParams, PartPose, PartVelocity, Plant, PlantParams, Presentation};

/// Arrival errors and state at the goal time.
#[derive(Debug, Clone, Copy)]
pub struct Arrival {
    /// Offset of the trajectory from the goal (x, y), m, and of the orientation, rad.
    pub dx: f64,
    pub dy: f64,
    pub dphi: f64,
    /// Velocity at arrival, m/s, and spin, rad/s.
    pub x_dot: f64,
    pub y_dot: f64,
    pub spin: f64,
}

/// What happened: the landing's site, orientation and position errors.
#[derive(Debug, Clone, Copy)]
pub struct Caught {
    pub site: LandingSite,
    pub orientation_error: f64,
    pub position_error: f64,
}

impl Caught {
    /// Seated within 5° and 3 mm of the goal.
    pub fn seated(&self) -> bool {
        self.site == LandingSite::Nest(0)
            && self.orientation_error.abs() < 5f64.to_radians()
            && self.position_error < 3e-3
    }
}

/// Launches `part` free 40 ms before it would pass the pose goal + errors with the arrival
/// velocity, at a pocket seating it at `goal`; runs until it lands (at most 3 s).
pub fn arrive(part: &PartParams, goal: [f64; 3], a: &Arrival) -> Caught {
    let nest = NestParams::seated(goal, part, Presentation::Upright).expect("a pocket holds the part");
    let params = PlantParams {
        nests: vec![nest],
        ..PlantParams::default()
    };
    let mut plant = Plant::new(&params).expect("valid parameters");
    launch(&mut plant, part, goal, a, Some(0));
    land(&mut plant);
    let Some(l) = plant.landing() else {
        return Caught {
            site: LandingSite::Lost(throwcell_plant::LostReason::Timeout),
            orientation_error: f64::NAN,
            position_error: f64::NAN,
        };
    };
    Caught {
        site: l.site,
        orientation_error: l.orientation_error.unwrap_or(f64::NAN),
        position_error: l.position_error.unwrap_or(f64::NAN),
    }
}

/// Steps `plant` until its part lands, at most 3 s.
pub fn land(plant: &mut Plant) {
    for _ in 0..3000 {
        plant.step(0.0);
        if plant.landing().is_some() {
            break;
        }
    }
}

/// Launches `part` free 40 ms before it would pass the pose `goal` + the errors of `a` with
/// `a`'s velocity, aimed at nest `target`.
pub fn launch(plant: &mut Plant, part: &PartParams, goal: [f64; 3], a: &Arrival, target: Option<usize>) {
    let (t, g) = (0.04, plant.params().gravity);
    let pose = PartPose {
        x: goal[0] + a.dx - a.x_dot * t,
        y: goal[1] + a.dy - a.y_dot * t - 0.5 * g * t * t,
        phi: goal[2] + a.dphi - a.spin * t,
    };
    let velocity = PartVelocity {
        x_dot: a.x_dot,
        y_dot: a.y_dot + g * t,
        phi_dot: a.spin,
    };
    plant
        .launch_free(part, Presentation::Upright, pose, velocity, target)
        .expect("the part launched");
}

/// Every combination of the arrival errors at one tilt: the failures, and the count.
pub fn sweep(
    part: &PartParams,
    tilt_deg: f64,
    pos: f64,
    ang_deg: f64,
    y_dots: &[f64],
    x_dot: f64,
) -> (Vec<(Arrival, Caught)>, usize) {
    let goal = [-0.1, 0.4, tilt_deg.to_radians()];
    let mut failures = Vec::new();
    let mut n = 0;
    for &y_dot in y_dots {
        for scale in [0.9, 1.1] {
            for spin in [0.0, 6.0] {
                for dx in [-pos, 0.0, pos] {
                    for dy in [-pos, 0.0, pos] {
                        for dphi in [-ang_deg, 0.0, ang_deg] {
                            let a = Arrival {
                                dx,
                                dy,
                                dphi: dphi.to_radians(),
                                x_dot: x_dot * scale,
                                y_dot: y_dot * scale,
                                spin,
                            };
                            let c = arrive(part, goal, &a);
                            n += 1;
                            if !c.seated() {
                                failures.push((a, c));
                            }
                        }
                    }
                }
            }
        }
    }
    (failures, n)
}

/// ẏ, m/s, of an arrival at ẋ `x_dot` coming into a floor tilted `tilt`° at `alpha`°.
fn y_dot(tilt: f64, alpha: f64, x_dot: f64) -> f64 {
    x_dot * (tilt + alpha).to_radians().tan()
}

fn kinds() -> [(&'static str, PartParams); 3] {
    [
        ("block", PartParams::block()),
        ("H", crate::h_part()),
        ("T", crate::t_part()),
    ]
}

#[test]
fn pockets_seat_every_arrival_within_the_cells_accuracy() {
    for (name, part) in kinds() {
        for (tilt, x_dot) in [(15.0, -2.0), (30.0, -1.5)] {
            for alpha in [10.0, 20.0] {
                let (failures, n) = sweep(&part, tilt, 3e-3, 1.0, &[y_dot(tilt, alpha, x_dot)], x_dot);
                assert!(
                    n == 108 && failures.is_empty(),
                    "{name} tilt {tilt}° α {alpha}°: {failures:?}"
                );
            }
        }
    }
}

#[test]
fn pockets_seat_arrivals_5_mm_and_3_degrees_off() {
    for (name, part) in kinds() {
        for (tilt, x_dot) in [(15.0, -2.0), (30.0, -1.5)] {
            let (failures, _) = sweep(&part, tilt, 5e-3, 3.0, &[y_dot(tilt, 20.0, x_dot)], x_dot);
            assert!(failures.is_empty(), "{name} tilt {tilt}°: {failures:?}");
        }
    }
}

#[test]
fn an_arrival_from_below_the_floor_is_not_seated() {
    // ẏ 0 at tilt 15°: the part rises into the goal from under the floor's plane.
    let part = PartParams::block();
    let a = Arrival {
        dx: 0.0,
        dy: 0.0,
        dphi: 0.0,
        x_dot: -2.0,
        y_dot: y_dot(15.0, -15.0, -2.0),
        spin: 3.0,
    };
    let caught = arrive(&part, [-0.1, 0.4, 15f64.to_radians()], &a);
    assert!(!caught.seated(), "{caught:?}");
}

/// The table of the pocket's doc comment: `cargo test --release -p throwcell-plant --
/// --ignored pocket_table --nocapture`.
#[test]
#[ignore]
fn pocket_table() {
    for (name, part) in kinds() {
        for (tilt, x_dot) in [(12.0f64, -2.0f64), (15.0, -2.0), (30.0, -1.5), (45.0, -1.0)] {
            for alpha in [3.0f64, 6.0, 10.0, 20.0] {
                let (f, n) = sweep(&part, tilt, 5e-3, 3.0, &[y_dot(tilt, alpha, x_dot)], x_dot);
                eprintln!(
                    "{name} tilt {tilt}° α {alpha}° ẋ {x_dot}: {} of {n} seated",
                    n - f.len()
                );
            }
        }
    }
}
