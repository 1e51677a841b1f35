//! A throw aimed by trial into the default nest is caught there.

use crate::throw::{run, Throw};
use throwcell_plant::{LandingSite, PlantParams};

/// A steep throw from −1 rad, braking at 0.1 rad from `speed`, rad/s, r = 0.27 m.
fn steep(speed: f64) -> Throw {
    let (theta0, release_angle) = (-1.0, 0.1);
    Throw {
        radius: 0.27,
        theta0,
        accel: speed * speed / (2.0 * (release_angle - theta0)),
        release_speed: speed,
        brake: 270.0,
    }
}

/// Where a free flight from the part's state 5 ms after release comes down to `y`, m:
/// x there, and whether it clears the height `over` at `x_wall`, m, on the way.
fn aim(params: &PlantParams, throw: &Throw, y: f64, x_wall: f64, over: f64) -> Option<f64> {
    let out = run(params, throw, throw.brake_start() + 0.03);
    let s = out.plant.true_state_at_time(out.plant.released_at()? + 5e-3)?;
    let (p, v, g) = (s.pose, s.velocity, params.gravity);
    let height = |t: f64| p.y + v.y_dot * t - 0.5 * g * t * t;
    let disc = v.y_dot * v.y_dot - 2.0 * g * (y - p.y);
    if disc < 0.0 || v.x_dot >= 0.0 {
        return None;
    }
    let t_down = (v.y_dot + disc.sqrt()) / g;
    let t_wall = (x_wall - p.x) / v.x_dot;
    (t_wall > 0.0 && height(t_wall) > over).then_some(p.x + v.x_dot * t_down)
}

#[test]
fn aimed_throw_lands_in_the_default_nest() {
    let params = PlantParams::default();
    let nest = &params.nests[0];
    // Aim: the centre of mass comes down to the resting height (floor + half the block's
    // height) at the nest's centre, after clearing the near wall's top by the block's half length.
    let rest_y = nest.y + 0.5 * params.part.height;
    let wall_x = nest.x + 0.5 * nest.inner_width + nest.thickness;
    let over = nest.y + nest.wall_height + 0.5 * params.part.length;
    let mut best: Option<(f64, f64)> = None;
    for k in 0..=30 {
        let speed = 11.0 + 0.05 * f64::from(k);
        if let Some(x) = aim(&params, &steep(speed), rest_y, wall_x, over) {
            if best.is_none_or(|(_, bx)| (x - nest.x).abs() < (bx - nest.x).abs()) {
                best = Some((speed, x));
            }
        }
    }
    let (speed, x) = best.expect("some throw clears the wall");
    assert!(
        (x - nest.x).abs() < 0.02,
        "best aim {speed} rad/s comes down at x = {x}"
    );
    let out = run(&params, &steep(speed), 3.0);
    let landing = out.plant.landing().expect("the part comes to rest");
    eprintln!("aimed at {speed:.2} rad/s (predicted x {x:.4} m): {landing:?}");
    assert_eq!(landing.site, LandingSite::Nest(0));
    assert_eq!(landing.nest(), Some(0));
    assert!(!landing.is_lost());
    let [u, v] = nest.to_local(landing.pose.x, landing.pose.y);
    assert!(
        u.abs() < 0.5 * nest.inner_width && v > 0.0 && v < nest.wall_height + 0.035,
        "rests at {u}, {v}"
    );
    assert!(landing.time > out.plant.touchdown_at().unwrap());
    assert!(out.plant.camera().is_none());
}

#[test]
fn a_part_dropped_off_the_arm_is_lost_on_the_floor() {
    let params = PlantParams::default();
    let mut plant = throwcell_plant::Plant::new(&params).unwrap();
    plant.load_part(0.2, -1.2).unwrap(); // far steeper than friction holds: it slides off
    for _ in 0..3000 {
        plant.step(400.0 * (-1.2 - plant.arm().theta) - 12.0 * plant.arm().theta_dot);
        if plant.landing().is_some() {
            break;
        }
    }
    let landing = plant.landing().expect("it lands somewhere");
    assert_eq!(landing.site, LandingSite::Lost(throwcell_plant::LostReason::Floor));
    assert!(landing.pose.y < params.floor_y + 0.05);
}
