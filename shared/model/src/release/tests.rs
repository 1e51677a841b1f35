use super::*;
use crate::flight::IdealFlight;

fn block() -> PartShape {
    PartShape::Rectangle {
        width: 0.06,
        height: 0.03,
    }
}

fn model(params: &ReleaseParams, braking: f64) -> ReleaseFlight {
    ReleaseFlight::new(&Cell::paper(), &block(), params, braking).unwrap()
}

const PAPER_RELEASE: FlightParams = FlightParams {
    theta: 0.3636,
    theta_dot: 9.319,
    radius: 0.2782,
    flight_time: 0.2,
};

#[test]
fn without_stoppers_the_release_is_the_ideal_one() {
    let params = ReleaseParams {
        stopper_height: 0.0,
        ..ReleaseParams::default()
    };
    let m = model(&params, 250.0);
    let sep = m.separation(PAPER_RELEASE.theta, PAPER_RELEASE.theta_dot, PAPER_RELEASE.radius);
    assert!(
        sep.separated && sep.time < 1e-3,
        "the plate drops away at once: {sep:?}"
    );
    let z = m.predict(&PAPER_RELEASE).z;
    let ideal = IdealFlight::new(&Cell::paper()).predict(&PAPER_RELEASE).z;
    let dz = z - ideal;
    assert!(
        (sep.spin() - PAPER_RELEASE.theta_dot).abs() < 0.02,
        "spin {}",
        sep.spin()
    );
    assert!(dz[0].abs() < 2e-4 && dz[1].abs() < 2e-4, "position off by {dz:?}");
    assert!(dz[2].abs() < 0.2f64.to_radians() && dz[3].abs() < 2e-3, "{dz:?}");
}

#[test]
fn the_stopper_robs_the_part_of_spin() {
    let m = model(&ReleaseParams::default(), 270.0);
    let sep = m.separation(0.0, 9.3, 0.27);
    assert!(sep.separated);
    // The part slides up the 2 mm stopper for several milliseconds and leaves with about half its spin.
    assert!(
        sep.time > 4e-3 && sep.time < 20e-3,
        "contact ends after {} ms",
        sep.time * 1e3
    );
    assert!(sep.spin() > 2.0 && sep.spin() < 7.0, "spin {} rad/s", sep.spin());
    assert!(sep.stopper_impulse > 0.0);
    // A higher stopper holds on longer and takes more.
    let tall = model(
        &ReleaseParams {
            stopper_height: 0.003,
            ..ReleaseParams::default()
        },
        270.0,
    )
    .separation(0.0, 9.3, 0.27);
    assert!(tall.time > sep.time && tall.spin() < sep.spin(), "{tall:?} vs {sep:?}");
}

#[test]
fn braking_too_softly_never_lets_go() {
    // 1 rad/s² cannot lift the part off the plate: it rides the arm to rest.
    let params = ReleaseParams {
        max_contact_time: 0.02,
        ..ReleaseParams::default()
    };
    let sep = model(&params, 1.0).separation(0.0, 9.3, 0.27);
    assert!(!sep.separated);
}

#[test]
fn jacobian_matches_central_differences() {
    let m = model(&ReleaseParams::default(), 250.0);
    for u in [
        PAPER_RELEASE,
        FlightParams {
            theta: -0.2,
            theta_dot: 7.0,
            radius: 0.18,
            flight_time: 0.35,
        },
    ] {
        let p = m.predict(&u);
        let v = u.to_vector();
        for k in 0..4 {
            let h = [1e-2, 1e-1, 5e-3, 1e-4][k];
            let (mut up, mut um) = (v, v);
            up[k] += h;
            um[k] -= h;
            let fd = (m.predict(&FlightParams::from_vector(&up)).z - m.predict(&FlightParams::from_vector(&um)).z)
                / (2.0 * h);
            for row in 0..4 {
                let (a, b) = (p.dz_du[(row, k)], fd[row]);
                let scale = (0..4).map(|c| p.dz_du[(row, c)].abs()).fold(0.0, f64::max);
                assert!(
                    (a - b).abs() < 0.15 * b.abs() + 0.02 * scale,
                    "∂z{row}/∂u{k}: {a} vs {b} at {u:?}"
                );
            }
        }
    }
}

#[test]
fn bad_parameters_are_named() {
    let cell = Cell::paper();
    let bad = ReleaseParams {
        stopper_friction: f64::NAN,
        ..ReleaseParams::default()
    };
    let e = ReleaseFlight::new(&cell, &block(), &bad, 250.0).unwrap_err();
    assert!(e.to_string().contains("release.stopper_friction"), "{e}");
    let coarse = ReleaseParams {
        step: 1e-3,
        ..ReleaseParams::default()
    };
    assert!(ReleaseFlight::new(&cell, &block(), &coarse, 250.0)
        .unwrap_err()
        .to_string()
        .contains("release.step"));
    assert!(ReleaseFlight::new(&cell, &block(), &ReleaseParams::default(), -3.0).is_err());
}

/// Along a fine scan of θ̇_t the arrival φ stays within a few thousandths of a degree of a
/// smooth curve: the step grid's sawtooth (0.3° peak to peak every 0.02 rad/s on the plain
/// grid) is gone.
#[test]
fn phi_is_smooth_in_the_release_speed() {
    let m = model(&ReleaseParams::default(), 250.0);
    let n = 81;
    let (w0, dw) = (10.9, 0.0005);
    let phi: Vec<f64> = (0..n)
        .map(|i| {
            m.value(&FlightParams {
                theta: 0.2445,
                theta_dot: w0 + dw * i as f64,
                radius: 0.2492,
                flight_time: 0.2573,
            })[2]
        })
        .collect();
    // Least-squares quadratic in s ∈ [−1, 1].
    let s: Vec<f64> = (0..n).map(|i| 2.0 * i as f64 / (n - 1) as f64 - 1.0).collect();
    let a = nalgebra::Matrix3::<f64>::from_fn(|r, c| s.iter().map(|x| x.powi((r + c) as i32)).sum());
    let b = nalgebra::Vector3::<f64>::from_fn(|r, _| s.iter().zip(&phi).map(|(x, p)| x.powi(r as i32) * p).sum());
    let k = a.lu().solve(&b).unwrap();
    let worst = s
        .iter()
        .zip(&phi)
        .map(|(x, p): (&f64, &f64)| (p - (k[0] + k[1] * x + k[2] * x * x)).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 0.015f64.to_radians(),
        "φ strays {:.4}° from a smooth curve",
        worst.to_degrees()
    );
}

#[test]
fn a_path_is_the_model_at_each_time_with_one_contact_phase() {
    let m = model(&ReleaseParams::default(), 250.0);
    let times = [0.0, 0.004, 0.05, 0.2, 0.31];
    let path = m.path(&PAPER_RELEASE, &times);
    assert_eq!(path.len(), times.len());
    for (&flight_time, z) in times.iter().zip(&path) {
        let alone = m.value(&FlightParams {
            flight_time,
            ..PAPER_RELEASE
        });
        assert_eq!(*z, alone, "at t = {flight_time} s");
    }
    // The trait's own path (one model evaluation per time) agrees with the ideal model too.
    let ideal = IdealFlight::new(&Cell::paper());
    let ideal_path = ideal.path(&PAPER_RELEASE, &times);
    assert_eq!(ideal_path[3], ideal.value(&PAPER_RELEASE));
}
