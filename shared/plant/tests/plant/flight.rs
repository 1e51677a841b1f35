//! A thrown part leaves the arm soon after braking starts and then flies ballistically.

use crate::fit;
use crate::throw::{run, Throw};
use throwcell_plant::PlantParams;

/// The reference throw: r 0.27 m, from −0.6 rad, braking at 270 rad/s² from 9.3 rad/s.
pub fn reference_throw() -> Throw {
    Throw {
        radius: 0.27,
        theta0: -0.6,
        accel: 9.3 / 0.207,
        release_speed: 9.3,
        brake: 270.0,
    }
}

#[test]
fn release_follows_braking_and_flight_is_ballistic() {
    let params = PlantParams::default();
    let out = run(&params, &reference_throw(), 0.6);
    let plant = &out.plant;
    let released = plant.released_at().expect("the part left the arm");
    let sep = plant.separation().unwrap();
    let plate = sep.plate.unwrap();
    let stopper = sep.stopper.unwrap();
    eprintln!(
        "braking at {:.4} s: plate contact ends {:.2} ms later, stopper contact {:.2} ms later",
        out.brake_time,
        (plate - out.brake_time) * 1e3,
        (stopper - out.brake_time) * 1e3
    );
    assert!(
        plate > out.brake_time - 1e-9 && plate < out.brake_time + 2e-3,
        "plate contact ends at {plate}"
    );
    assert!(
        released - out.brake_time < 15e-3,
        "released {released} s, braking at {}",
        out.brake_time
    );
    assert_eq!(released, plate.max(stopper));

    let touchdown = plant.touchdown_at().expect("the part hits something eventually");
    assert!(touchdown - released > 0.1, "flew only {} s", touchdown - released);
    let (t0, t1) = (released + 2e-3, touchdown - 2e-3);
    let flight: Vec<_> = plant
        .trajectory()
        .iter()
        .filter(|s| s.time >= t0 && s.time <= t1)
        .collect();
    assert!(flight.len() > 100);
    let t: Vec<f64> = flight.iter().map(|s| s.time - t0).collect();
    let x: Vec<f64> = flight.iter().map(|s| s.pose.x).collect();
    let g = params.gravity;
    let y: Vec<f64> = flight.iter().zip(&t).map(|(s, t)| s.pose.y + 0.5 * g * t * t).collect();
    let phi: Vec<f64> = flight.iter().map(|s| s.pose.phi).collect();
    let (_, vx, rx) = fit::line(&t, &x);
    let (_, vy, ry) = fit::line(&t, &y);
    let (_, spin, rphi) = fit::line(&t, &phi);
    eprintln!(
        "flight: vx {vx:.4} vy {vy:.4} m/s, spin {spin:.3} rad/s (arm {:.2}); residuals x {:.2e} y {:.2e} m, φ {:.2e} rad",
        reference_throw().release_speed,
        fit::max_abs(&rx),
        fit::max_abs(&ry),
        fit::max_abs(&rphi)
    );
    assert!(fit::max_abs(&rx) < 0.5e-3 && fit::max_abs(&ry) < 0.5e-3);
    assert!(fit::max_abs(&rphi) < 1e-3);
    // The stopper's push during its last contact cuts the spin well below the arm's speed.
    assert!(spin > 0.0 && spin < reference_throw().release_speed);

    // The recorded state interpolates between ticks and agrees with the fit.
    let mid = 0.5 * (t0 + t1);
    let z = plant.true_state_at_time(mid).unwrap().z();
    assert!(
        (z[3] - (vy - g * (mid - t0))).abs() < 1e-3,
        "ẏ {} vs {}",
        z[3],
        vy - g * (mid - t0)
    );
    assert!(plant.true_state_at_time(-1.0).is_none());
    assert!(plant.true_state_at_time(f64::NAN).is_none());
}

#[test]
fn one_plant_serves_many_throws_identically() {
    let params = PlantParams::default();
    let throw = reference_throw();
    let mut plant = throwcell_plant::Plant::new(&params).unwrap();
    let mut results = Vec::new();
    for _ in 0..2 {
        let brake = crate::throw::run_on(&mut plant, &throw, 0.35);
        let released = plant.released_at().unwrap();
        let z = plant.true_state_at_time(brake + 0.1).unwrap().z();
        results.push((released - brake, z));
        plant.remove_part();
        assert!(plant.part_pose().is_none() && plant.released_at().is_none());
        for _ in 0..50 {
            plant.step(0.0);
        }
        plant.reset(0.0).unwrap();
    }
    let (a, b) = (&results[0], &results[1]);
    assert!((a.0 - b.0).abs() < 1e-9, "release delays {} and {}", a.0, b.0);
    for k in 0..4 {
        assert!((a.1[k] - b.1[k]).abs() < 1e-9, "z[{k}]: {} vs {}", a.1[k], b.1[k]);
    }
}
