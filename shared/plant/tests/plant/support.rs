//! What the plant's pocket and stack tests share with the table examples
//! (`examples/pocket_table.rs`, `examples/stack_table.rs`): the shipped parts, arrivals at a
//! goal with the cell's errors, and the assembly's stack (Fig. 11).

use throwcell_model::PartShape;
use throwcell_plant::{
    LandingSite, NestParams, PalletParams, PartParams, PartPose, PartVelocity, Plant, PlantParams, Presentation,
};

/// The shipped cell's H ([`PartShape::h_part`]): 30 g, symmetry 2.
pub fn h_part() -> PartParams {
    PartParams::polygon(0.030, PartShape::h_part().vertices(), 2)
}

/// The shipped cell's upside-down T ([`PartShape::t_part`]): 26 g, symmetry 1.
pub fn t_part() -> PartParams {
    PartParams::polygon(0.026, PartShape::t_part().vertices(), 1)
}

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
    let mut plant = Plant::new(&params).expect("valid plant parameters");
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
        .expect("the part can be launched");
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
pub fn y_dot(tilt: f64, alpha: f64, x_dot: f64) -> f64 {
    x_dot * (tilt + alpha).to_radians().tan()
}

/// The shipped kinds of part.
pub fn kinds() -> [(&'static str, PartParams); 3] {
    [("block", PartParams::block()), ("H", h_part()), ("T", t_part())]
}

/// The base's bar underside, m (x of its centre of mass, y).
pub const BASE: [f64; 2] = [-0.45, 0.15];

/// The T's outline about its centre of mass, turned by `phi`, at (x, y).
pub fn t_at(x: f64, y: f64, phi: f64) -> Vec<[f64; 2]> {
    let v = PartShape::t_part().outline_about_com().expect("the T outline");
    let (s, c) = phi.sin_cos();
    v.iter()
        .map(|p| [x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]])
        .collect()
}

/// The T's centre of mass above its bar's underside, m.
pub fn t_com() -> f64 {
    PartShape::t_part()
        .mass_properties(1.0)
        .expect("the T mass properties")
        .d
}

/// The goals: the H's posts on the base's bar, the turned T's bar on the H's posts.
pub fn goals() -> ([f64; 3], [f64; 3]) {
    let h = [BASE[0], BASE[1] + 0.010 + 0.015, 0.0];
    let t = [BASE[0], h[1] + 0.015 + (0.010 - t_com()), std::f64::consts::PI];
    (h, t)
}

/// Throws `part` at `goal` with arrival `a` onto the stack `below` (fixed bodies), its place
/// a site at the goal; whether it came to rest in the site, and within 5°.
pub fn seats(part: &PartParams, goal: [f64; 3], below: Vec<Vec<[f64; 2]>>, a: &Arrival) -> bool {
    let pallets = below
        .into_iter()
        .enumerate()
        .map(|(i, outline)| PalletParams {
            outline,
            nests: match i {
                0 => vec![NestParams::site(goal, 0.003, 0.05)],
                _ => vec![],
            },
        })
        .collect();
    let params = PlantParams {
        nests: vec![],
        pallets,
        ..PlantParams::default()
    };
    let mut plant = Plant::new(&params).expect("valid plant parameters");
    launch(&mut plant, part, goal, a, Some(0));
    land(&mut plant);
    plant.landing().is_some_and(|l| {
        l.site == LandingSite::Nest(0) && l.orientation_error.is_some_and(|e| e.abs() < 5f64.to_radians())
    })
}

/// Arrivals at ẋ −0.9 m/s, ẏ −2.5 m/s and a spin of 12 rad/s (the cell's throws there: the
/// arm's speed at release), each × `scale`, off the goal by `dx` mm in x, `dy` mm in y and
/// `dphi`°.
pub fn arrival(scale: f64, dx: f64, dy: f64, dphi: f64) -> Arrival {
    Arrival {
        dx: dx * 1e-3,
        dy: dy * 1e-3,
        dphi: dphi.to_radians(),
        x_dot: -0.9 * scale,
        y_dot: -2.5 * scale,
        spin: 12.0 * scale,
    }
}

/// The base, the goals, and the H at rest on the base as the simulator fixes it once it is in
/// its place.
pub struct Stack {
    pub base: Vec<[f64; 2]>,
    pub h_goal: [f64; 3],
    pub t_goal: [f64; 3],
    pub h_outline: Vec<[f64; 2]>,
}

pub fn stack() -> Stack {
    let (h_goal, t_goal) = goals();
    let base = t_at(BASE[0], BASE[1] + t_com(), 0.0);
    let h_outline = PartShape::h_part()
        .outline_about_com()
        .expect("the H outline")
        .iter()
        .map(|p| [h_goal[0] + p[0], h_goal[1] + p[1]])
        .collect();
    Stack {
        base,
        h_goal,
        t_goal,
        h_outline,
    }
}
