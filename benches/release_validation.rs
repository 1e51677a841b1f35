//! The release model against the simulated plant, throw by throw, without the bus.
//!
//! `cargo bench --bench release_validation` throws the plant's part over a grid of release
//! states — θ̇_t 6…12 rad/s, radius 0.15…0.28 m, braking 150…300 rad/s², stoppers 1, 2 and
//! 3 mm — and predicts each throw with the release model and with the paper's ideal model.
//! It prints a table and writes `target/bench/release_validation.json`: one row per grid
//! point with `spin_err` (rad/s) and `phi_err_deg` at the goal time (model minus plant) for
//! both models, the separation times and the braking the arm achieved. Target: the release
//! model within 0.3 rad/s and 3° everywhere.
//!
//! The arm is driven by [`DrivenThrow`], as a calibrated servo would drive it, so that what
//! is compared is the part's release, not the tracking. Where the drive saturates (300 rad/s²
//! needs more than its 18 N·m) the models are given the braking the arm achieved.

use serde_json::json;
use throwcell_model::{Cell, FlightModel, FlightParams, IdealFlight, PartShape, ReleaseFlight, ReleaseParams};
use throwcell_plant::{DrivenThrow, PlantParams};

/// Release angle of every throw, rad.
const THETA_T: f64 = 0.35;
/// Acceleration up to the release speed, rad/s².
const ACCEL: f64 = 60.0;
/// Goal time after release, s.
const FLIGHT_TIME: f64 = 0.2;
const SPIN_TARGET: f64 = 0.3;
const PHI_TARGET_DEG: f64 = 3.0;

fn main() {
    let cell = Cell::paper();
    let shape = PartShape::Rectangle {
        width: 0.06,
        height: 0.03,
    };
    let ideal = IdealFlight::new(&cell);
    let mut rows = Vec::new();
    println!(
        "{:>5} {:>5} {:>4} {:>4} {:>4} | {:>7} {:>7} | {:>6} {:>6} | {:>7} {:>7} | {:>8} {:>8} | {:>4}",
        "θ̇_t",
        "r",
        "β",
        "β_a",
        "h mm",
        "spin",
        "model",
        "Δspin",
        "Δφ°",
        "sep ms",
        "model",
        "ideal Δ",
        "ideal Δφ",
        "t ms"
    );
    for h_mm in [1.0, 2.0, 3.0] {
        let mut params = PlantParams {
            nests: Vec::new(),
            ..PlantParams::default()
        };
        params.stoppers.height = h_mm * 1e-3;
        let release = ReleaseParams {
            stopper_height: h_mm * 1e-3,
            ..ReleaseParams::default()
        };
        for braking in [150.0, 225.0, 300.0] {
            for theta_dot in [6.0, 8.0, 10.0, 12.0] {
                for radius in [0.15, 0.215, 0.28] {
                    let throw = DrivenThrow {
                        theta: THETA_T,
                        theta_dot,
                        radius,
                        braking,
                        accel: ACCEL,
                    };
                    let Some(p) = throw.run(&params, FLIGHT_TIME) else {
                        println!("{theta_dot:>5} {radius:>6} {braking:>6} {h_mm:>4}: the plant's part did not fly");
                        continue;
                    };
                    let model = ReleaseFlight::new(&cell, &shape, &release, p.achieved_braking)
                        .expect("valid release parameters");
                    let u = FlightParams {
                        theta: p.theta,
                        theta_dot: p.theta_dot,
                        radius,
                        flight_time: p.compare_time,
                    };
                    let sep = model.separation(p.theta, p.theta_dot, radius);
                    let z = model.predict(&u).z;
                    let zi = ideal.predict(&u).z;
                    let spin_err = sep.spin() - p.spin;
                    let phi_err_deg = (z[2] - p.state.pose.phi).to_degrees();
                    let ideal_spin_err = p.theta_dot - p.spin;
                    let ideal_phi_err_deg = (zi[2] - p.state.pose.phi).to_degrees();
                    println!(
                        "{theta_dot:>5} {radius:>5} {braking:>4} {:>4.0} {h_mm:>4} | {:>7.3} {:>7.3} | {spin_err:>6.3} {phi_err_deg:>6.2} | {:>7.2} {:>7.2} | {ideal_spin_err:>8.3} {ideal_phi_err_deg:>8.1} | {:>4.0}",
                        p.achieved_braking,
                        p.spin,
                        sep.spin(),
                        p.separation * 1e3,
                        sep.time * 1e3,
                        p.compare_time * 1e3,
                    );
                    rows.push(json!({
                        "theta_dot": theta_dot, "radius": radius, "braking": braking, "stopper_height_mm": h_mm,
                        "achieved_braking": p.achieved_braking, "compare_time_ms": p.compare_time * 1e3,
                        "plant_spin": p.spin, "model_spin": sep.spin(),
                        "plant_separation_ms": p.separation * 1e3, "model_separation_ms": sep.time * 1e3,
                        "spin_err": spin_err, "phi_err_deg": phi_err_deg,
                        "ideal_spin_err": ideal_spin_err, "ideal_phi_err_deg": ideal_phi_err_deg,
                    }));
                }
            }
        }
    }
    let worst = |key: &str| {
        rows.iter()
            .map(|r| r[key].as_f64().unwrap_or(f64::NAN).abs())
            .fold(0.0, f64::max)
    };
    let (ws, wp) = (worst("spin_err"), worst("phi_err_deg"));
    println!(
        "\nworst |spin_err| {ws:.3} rad/s (target {SPIN_TARGET}), worst |phi_err| {wp:.2}° (target {PHI_TARGET_DEG}); ideal model: {:.3} rad/s, {:.1}°",
        worst("ideal_spin_err"),
        worst("ideal_phi_err_deg")
    );
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).expect("create target/bench");
    let path = dir.join("release_validation.json");
    std::fs::write(&path, serde_json::to_string_pretty(&rows).expect("rows serialise")).expect("write the table");
    println!("wrote {}", path.display());
}
