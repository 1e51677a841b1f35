//! The camera fit's accuracy with the cell's default camera: 20 throws at each of four goals,
//! filmed by the plant's [`Camera`] (σ 0.3 mm per marker coordinate, 1 mm calibration offset,
//! 1 kHz, the default four corner markers) and measured by the vision's [`Flight`].
//!
//! The flights are exact free flights (eq 11) through the state the cell's throws had at the
//! goal time, filmed over the window they were filmed over, from release to touchdown: both
//! read off runs of the five processes (`throwcell-launch --config ops/cell.toml --seed 7`).
//! The full plant is left out: its physics is deterministic, so the spread of its throws'
//! measurements is the camera's alone, as here.
//!
//! With equal frames the fit is a straight line φ₀ + φ̇ t through N poses of σ_φ,frame =
//! σ / √Σ|u_k − ū|² each; read off at t_g it has σ_φ(t_g)² = σ_φ,frame² (1/N + (t_g − t̄)²/S_tt),
//! 2 σ_φ,frame/√N at the window's end. The fit reports that σ itself ([`FlightFit::sigma_at`]).

use throwcell_config::CellConfig;
use throwcell_fit::{FitSettings, Flight};
use throwcell_plant::{Camera, CameraParams};

/// A goal's flight: its state at the goal time and the camera's window around it.
struct Case {
    name: &'static str,
    /// x, ẋ, y, ẏ (m, m/s), φ (degrees), φ̇ (rad/s) at the goal time.
    state: [f64; 6],
    /// First and last frame, ms from the goal time.
    window: (f64, f64),
    /// Whether the fit must meet 0.03° rms there.
    target: bool,
}

const CASES: [Case; 4] = [
    Case {
        name: "goal (0, 0.4, 50°, 0): nest",
        state: [-0.0002, -0.929, 0.3993, -0.0026, 46.63, 2.037],
        window: (-244.28, 69.72),
        target: true,
    },
    Case {
        name: "goal (0.05, 0.45, 40°, 0.2): nest",
        state: [0.0496, -0.823, 0.4492, 0.1972, 35.84, 1.505],
        window: (-247.19, 141.81),
        target: true,
    },
    Case {
        name: "goal (-0.08, 0.40, 45°, -0.5): nest",
        state: [-0.0804, -0.992, 0.3991, -0.5028, 39.93, 1.242],
        window: (-299.40, 58.60),
        target: true,
    },
    // The part hits the nest's wall 16 ms after this goal, so the goal lies near the end of
    // its shortest window: 256 frames, σ_φ(t_g) ≈ 0.0295° with the corner markers.
    Case {
        name: "goal (-0.0306, 0.3597, 16.7°, -0.097): wall",
        state: [-0.0311, -0.919, 0.3589, -0.1004, 12.45, -0.348],
        window: (-238.66, 16.34),
        target: false,
    },
];

const THROWS: u64 = 20;
const GOAL_TIME: f64 = 2.0;
const G: f64 = 9.81;

/// RMS errors over the throws of (position m, φ rad, ẏ m/s) and the fit's mean predicted σ_φ.
fn measure(case: &Case, params: &CameraParams) -> (f64, f64, f64, f64) {
    let [x, vx, y, vy, phi_deg, omega] = case.state;
    let phi = phi_deg.to_radians();
    let truth = |s: f64| (x + vx * s, y + vy * s - 0.5 * G * s * s, phi + omega * s);
    let (mut pos, mut ang, mut vel, mut sigma) = (0.0, 0.0, 0.0, 0.0);
    for throw in 0..THROWS {
        let mut camera = Camera::new(params, 7 + throw);
        let mut flight = Flight::new();
        let mut t = GOAL_TIME + case.window.0 * 1e-3;
        while t <= GOAL_TIME + case.window.1 * 1e-3 + 1e-9 {
            if camera.frame_due(t) {
                let (px, py, pphi) = truth(t - GOAL_TIME);
                let frame = camera.capture(t, px, py, pphi);
                flight.push(frame.time, &params.markers, &frame.markers);
            }
            t += 1e-3;
        }
        let m = flight.measure(GOAL_TIME, &FitSettings::default()).unwrap();
        // The calibration offset is invisible to any fit: compare against the offset truth.
        let (ex, ey) = (m.z[0] - (x + params.offset_x), m.z[1] - (y + params.offset_y));
        pos += ex * ex + ey * ey;
        ang += (m.z[2] - phi).powi(2);
        vel += (m.z[3] - vy).powi(2);
        sigma += m.fit.sigma_at(GOAL_TIME)[2];
    }
    let n = THROWS as f64;
    ((pos / n).sqrt(), (ang / n).sqrt(), (vel / n).sqrt(), sigma / n)
}

#[test]
fn the_default_camera_measures_orientation_within_three_hundredths_of_a_degree() {
    let params = CameraParams::default();
    assert_eq!(
        params.markers,
        CellConfig::default().part.markers,
        "the simulated camera and the vision use the same default markers"
    );
    assert_eq!(params.noise_sigma, 0.3e-3, "the camera's noise is the cell's");
    let two = CameraParams {
        markers: vec![[-0.02, 0.0], [0.02, 0.0]],
        ..params.clone()
    };
    for case in &CASES {
        let (pos, phi, vy, sigma) = measure(case, &params);
        let (_, phi_two, _, _) = measure(case, &two);
        eprintln!(
            "{}: φ {:.4}° rms (fit's σ {:.4}°; two markers {:.4}°), position {:.3} mm, ẏ {:.2} mm/s",
            case.name,
            phi.to_degrees(),
            sigma.to_degrees(),
            phi_two.to_degrees(),
            pos * 1e3,
            vy * 1e3
        );
        if case.target {
            assert!(
                phi.to_degrees() <= 0.03,
                "{}: φ {:.4}° rms",
                case.name,
                phi.to_degrees()
            );
        }
        // The fit knows its uncertainty: 20 throws put the rms within ±40 % of it.
        let ratio = phi / sigma;
        assert!((0.6..1.4).contains(&ratio), "{}: rms/σ = {ratio:.2}", case.name);
        assert!(phi < phi_two, "{}: the corner markers beat two on the axis", case.name);
        assert!(pos < 0.1e-3 && vy < 1e-3, "{}: {pos} m, {vy} m/s", case.name);
    }
}
