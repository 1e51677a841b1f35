//! The camera sees the part only in flight, with the configured noise and offset.

use crate::flight::reference_throw;
use crate::throw::Throw;
use throwcell_plant::{Plant, PlantParams};

#[test]
fn frames_only_in_flight_with_noise_and_offset() {
    let params = PlantParams::default();
    let throw: Throw = reference_throw();
    let mut plant = Plant::new(&params).unwrap();
    plant.load_part(throw.radius, throw.theta0).unwrap();
    let tick = params.solver.tick;
    let mut reading = plant.arm();
    let (mut frames, mut ex, mut ey, mut ex2, mut ey2, mut dphi) = (0usize, 0.0, 0.0, 0.0, 0.0, 0.0f64);
    for _ in 0..500 {
        let on = plant.released_at().is_none();
        reading = plant.step(throw.command(reading.time, tick, reading.theta, reading.theta_dot, on));
        let Some(frame) = plant.camera() else {
            continue;
        };
        let released = plant.released_at().expect("frames only after release");
        assert!(frame.time > released && frame.time == reading.time);
        assert!(plant.touchdown_at().is_none());
        assert_eq!(frame.markers.len(), params.camera.markers.len());
        let p = plant.part_pose().unwrap();
        let (s, c) = p.phi.sin_cos();
        for (m, [u, v]) in frame.markers.iter().zip(&params.camera.markers) {
            let (dx, dy) = (m[0] - (p.x + c * u - s * v), m[1] - (p.y + s * u + c * v));
            ex += dx;
            ey += dy;
            ex2 += dx * dx;
            ey2 += dy * dy;
        }
        // Markers 0 and 1 lie along the part's long axis.
        let seen = (frame.markers[1][1] - frame.markers[0][1]).atan2(frame.markers[1][0] - frame.markers[0][0]);
        let d = (seen - p.phi).rem_euclid(std::f64::consts::TAU);
        dphi = dphi.max(d.min(std::f64::consts::TAU - d));
        frames += 1;
    }
    assert!(frames > 100, "{frames} frames");
    let n = (params.camera.markers.len() * frames) as f64;
    let (mx, my) = (ex / n, ey / n);
    let (sx, sy) = ((ex2 / n - mx * mx).sqrt(), (ey2 / n - my * my).sqrt());
    eprintln!(
        "camera: {frames} frames, offset ({mx:.2e}, {my:.2e}) m, σ ({sx:.2e}, {sy:.2e}) m, worst φ error {dphi:.3} rad"
    );
    assert!((mx - 1e-3).abs() < 0.1e-3 && (my - 1e-3).abs() < 0.1e-3);
    assert!((sx - 0.3e-3).abs() < 0.06e-3 && (sy - 0.3e-3).abs() < 0.06e-3);
    assert!(dphi < 0.1, "orientation from the markers off by {dphi} rad");
}
