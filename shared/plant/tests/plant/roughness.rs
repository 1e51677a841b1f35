//! Tiny changes of the throw change the outcome smoothly.

use crate::fit;
use crate::throw::{run, Throw};
use throwcell_plant::PlantParams;

/// Braking starts on a tick boundary, whatever the speed, s.
const BRAKE_START: f64 = 0.207;

/// The part's true (φ, y) 0.12 s after braking from `speed`, rad/s, at `radius`, m.
fn throw(params: &PlantParams, radius: f64, speed: f64) -> (f64, f64) {
    let throw = Throw {
        radius,
        theta0: -0.6,
        accel: speed / BRAKE_START,
        release_speed: speed,
        brake: 270.0,
    };
    let out = run(params, &throw, BRAKE_START + 0.13);
    let t = out.brake_time + 0.12;
    assert!(
        out.plant.touchdown_at().is_none_or(|td| td > t),
        "the part must still fly at {t}"
    );
    let s = out.plant.true_state_at_time(t).expect("the true state then");
    (s.pose.phi, s.pose.y)
}

#[test]
fn orientation_changes_smoothly_with_release_speed() {
    let params = PlantParams::default();
    let (mut speeds, mut phis, mut ys) = (Vec::new(), Vec::new(), Vec::new());
    for k in -10..=10 {
        let speed = 9.3 + 0.01 * f64::from(k);
        let (phi, y) = throw(&params, 0.27, speed);
        speeds.push(speed);
        phis.push(phi);
        ys.push(y);
    }
    let (_, slope, res) = fit::line(&speeds, &phis);
    let std_phi = fit::residual_std(&res).to_degrees();
    let (_, _, res_y) = fit::line(&speeds, &ys);
    let std_y = fit::residual_std(&res_y);
    eprintln!(
        "roughness over ±0.1 rad/s in 0.01 steps: φ σ {std_phi:.4}° (slope {:.2}°/(rad/s)), y σ {std_y:.2e} m",
        slope.to_degrees()
    );
    assert!(std_phi < 0.1, "orientation scatters by {std_phi}°");
    assert!(std_y < 0.1e-3, "height scatters by {std_y} m");
}

/// The end of the stopper's push moves by a physics step about every 0.05 rad/s of release
/// speed (16 steps a tick): steps of 0.002 rad/s see any jump that makes.
#[test]
fn orientation_has_no_jumps_across_release_states() {
    let params = PlantParams {
        nests: Vec::new(),
        ..PlantParams::default()
    };
    let mut worst: f64 = 0.0;
    for (radius, centre) in [(0.27, 9.3), (0.25, 10.8), (0.2, 8.0), (0.22, 12.0), (0.16, 10.0)] {
        let (mut speeds, mut phis) = (Vec::new(), Vec::new());
        for k in -15..=15 {
            let speed = centre + 0.002 * f64::from(k);
            speeds.push(speed);
            phis.push(throw(&params, radius, speed).0.to_degrees());
        }
        let deviation = fit::max_abs(&fit::quadratic(&speeds, &phis));
        let jump = phis.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
        eprintln!(
            "r {radius} m, θ̇ {centre} ± 0.03 rad/s in 0.002 steps: φ deviates from a quadratic by \
             {deviation:.4}° at most, neighbours differ by {jump:.4}° at most"
        );
        worst = worst.max(deviation);
    }
    assert!(worst < 0.1, "orientation deviates from a smooth curve by {worst}°");
}
