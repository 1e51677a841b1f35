//! Tiny changes of the throw change the outcome smoothly.

use crate::fit;
use crate::throw::{run, Throw};
use throwcell_plant::PlantParams;

#[test]
fn orientation_changes_smoothly_with_release_speed() {
    let params = PlantParams::default();
    let brake_start = 0.207; // on a tick boundary, whatever the speed
    let (mut speeds, mut phis, mut ys) = (Vec::new(), Vec::new(), Vec::new());
    for k in -10..=10 {
        let speed = 9.3 + 0.01 * f64::from(k);
        let throw = Throw {
            radius: 0.27,
            theta0: -0.6,
            accel: speed / brake_start,
            release_speed: speed,
            brake: 270.0,
        };
        let out = run(&params, &throw, brake_start + 0.13);
        let t = out.brake_time + 0.12;
        assert!(
            out.plant.touchdown_at().is_none_or(|td| td > t),
            "the part must still fly at {t}"
        );
        let s = out.plant.true_state_at_time(t).unwrap();
        speeds.push(speed);
        phis.push(s.pose.phi);
        ys.push(s.pose.y);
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
