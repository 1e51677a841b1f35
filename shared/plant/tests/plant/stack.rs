//! The assembly's stack (the assemble scenario, Fig. 11): an H thrown onto a fixed T rests with
//! its lower slot over the T's stem, and a T turned over thrown onto that H rests with its stem
//! in the H's upper slot, for arrivals with the cell's errors. The parts are designed with
//! 2 mm of clearance on each side of the stem and 1 mm at its end; a part is in its place at
//! rest within 3 mm of its goal (`[assemble] capture`).

use crate::pocket::{land, launch, Arrival};
use throwcell_model::PartShape;
use throwcell_plant::{LandingSite, NestParams, PalletParams, PartParams, Plant, PlantParams};

/// The base's bar underside, m (x of its centre of mass, y).
const BASE: [f64; 2] = [-0.45, 0.15];

/// The T's outline about its centre of mass, turned by `phi`, at (x, y).
fn t_at(x: f64, y: f64, phi: f64) -> Vec<[f64; 2]> {
    let v = PartShape::t_part().outline_about_com().expect("the T part's outline");
    let (s, c) = phi.sin_cos();
    v.iter()
        .map(|p| [x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]])
        .collect()
}

/// The T's centre of mass above its bar's underside, m.
fn t_com() -> f64 {
    PartShape::t_part()
        .mass_properties(1.0)
        .expect("the T part's mass properties")
        .d
}

/// The goals: the H's posts on the base's bar, the turned T's bar on the H's posts.
fn goals() -> ([f64; 3], [f64; 3]) {
    let h = [BASE[0], BASE[1] + 0.010 + 0.015, 0.0];
    let t = [BASE[0], h[1] + 0.015 + (0.010 - t_com()), std::f64::consts::PI];
    (h, t)
}

/// Throws `part` at `goal` with arrival `a` onto the stack `below` (fixed bodies), its place
/// a site at the goal; whether it came to rest in the site, and within 5°.
fn seats(part: &PartParams, goal: [f64; 3], below: Vec<Vec<[f64; 2]>>, a: &Arrival) -> bool {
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
    let mut plant = Plant::new(&params).expect("valid parameters");
    launch(&mut plant, part, goal, a, Some(0));
    land(&mut plant);
    plant.landing().is_some_and(|l| {
        l.site == LandingSite::Nest(0) && l.orientation_error.is_some_and(|e| e.abs() < 5f64.to_radians())
    })
}

/// Arrivals at ẋ −0.9 m/s, ẏ −2.5 m/s and a spin of 12 rad/s (the cell's throws there: the
/// arm's speed at release), each × `scale`, off the goal by `dx` mm in x, `dy` mm in y and
/// `dphi`°.
fn arrival(scale: f64, dx: f64, dy: f64, dphi: f64) -> Arrival {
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
struct Stack {
    base: Vec<[f64; 2]>,
    h_goal: [f64; 3],
    t_goal: [f64; 3],
    h_outline: Vec<[f64; 2]>,
}

fn stack() -> Stack {
    let (h_goal, t_goal) = goals();
    let base = t_at(BASE[0], BASE[1] + t_com(), 0.0);
    let h_outline = PartShape::h_part()
        .outline_about_com()
        .expect("the H part's outline")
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

#[test]
fn the_h_seats_over_the_fixed_ts_stem_and_the_t_in_the_h() {
    let Stack {
        base,
        h_goal,
        t_goal,
        h_outline,
    } = stack();
    let mut h_missed = Vec::new();
    let mut t_missed = Vec::new();
    for scale in [0.9, 1.1] {
        for dy in [-2.0, 2.0] {
            for dphi in [-3.0, 3.0] {
                // The H moves to −x as it lands: it seats from 3 mm short of the goal to 1 mm
                // past it (the post then lands on the stem's top instead).
                for dx in [-3.0, -1.0, 0.0] {
                    let a = arrival(scale, dx, dy, dphi);
                    if !seats(&crate::h_part(), h_goal, vec![base.clone()], &a) {
                        h_missed.push(a);
                    }
                }
                for dx in [-3.0, 0.0, 3.0] {
                    let a = arrival(scale, dx, dy, dphi);
                    if !seats(&crate::t_part(), t_goal, vec![h_outline.clone(), base.clone()], &a) {
                        t_missed.push(a);
                    }
                }
            }
        }
    }
    assert!(h_missed.is_empty(), "H: {h_missed:?}");
    assert!(t_missed.is_empty(), "T: {t_missed:?}");
    // Beyond the clearance the H does not seat: 3 mm past the goal its post lands on the stem.
    let past = arrival(1.0, 3.0, 0.0, 0.0);
    assert!(!seats(&crate::h_part(), h_goal, vec![base], &past));
}

/// The table of [`throwcell_plant::NestStyle::Site`]'s doc comment: `cargo test --release -p
/// throwcell-plant --test plant -- --ignored stack_table --nocapture`.
#[test]
#[ignore]
fn stack_table() {
    let Stack {
        base,
        h_goal,
        t_goal,
        h_outline,
    } = stack();
    for (name, part, goal, below) in [
        ("H", crate::h_part(), h_goal, vec![base.clone()]),
        ("T", crate::t_part(), t_goal, vec![h_outline.clone(), base.clone()]),
    ] {
        for scale in [0.9, 1.0, 1.1] {
            let mut row = format!("{name} speed ×{scale}:");
            for dx_mm in [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0] {
                let mut n = 0;
                for dy_mm in [-2.0, 0.0, 2.0] {
                    for dphi in [-3.0f64, -1.0, 0.0, 1.0, 3.0] {
                        n += seats(&part, goal, below.clone(), &arrival(scale, dx_mm, dy_mm, dphi)) as u32;
                    }
                }
                row += &format!(" dx {dx_mm:+}: {n:2}/15");
            }
            println!("{row}");
        }
    }
}
