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
//! The arm is driven as a calibrated servo would drive it: feed-forward on the plant's true
//! inertia and torque constant plus PD, accelerating uniformly to the release state and then
//! braking at the planned deceleration, so that what is compared is the part's release, not
//! the tracking. Where the drive saturates the achieved braking is reported.

use serde_json::json;
use throwcell_model::{Cell, FlightModel, FlightParams, IdealFlight, PartShape, ReleaseFlight, ReleaseParams};
use throwcell_plant::{Plant, PlantParams};

/// Release angle of every throw, rad.
const THETA_T: f64 = 0.35;
/// Acceleration up to the release speed, rad/s².
const ACCEL: f64 = 60.0;
/// Goal time after release, s.
const FLIGHT_TIME: f64 = 0.2;
const SPIN_TARGET: f64 = 0.3;
const PHI_TARGET_DEG: f64 = 3.0;

struct Throw {
    theta_dot: f64,
    radius: f64,
    braking: f64,
}

/// What the plant did in one throw.
struct PlantThrow {
    /// Arm state at the start of braking (the release state the models are given).
    theta: f64,
    theta_dot: f64,
    /// Separation time after the start of braking, s.
    separation: f64,
    spin: f64,
    /// Time after the start of braking at which the states are compared, s: the goal time, or
    /// just before the part touched something if it did earlier.
    compare_time: f64,
    phi_at_goal: f64,
    /// Mean deceleration over the contact phase, rad/s².
    achieved_braking: f64,
}

fn run_plant(params: &PlantParams, throw: &Throw) -> Option<PlantThrow> {
    let mut plant = Plant::new(params).ok()?;
    let accel_time = throw.theta_dot / ACCEL;
    let theta0 = THETA_T - 0.5 * ACCEL * accel_time * accel_time;
    plant.load_part(throw.radius, theta0).ok()?;
    let tick = params.solver.tick;
    // Ticks to the start of braking, rounded; the reference is shifted so braking starts on a tick.
    let brake_tick = (accel_time / tick).round() as usize;
    let t_brake = brake_tick as f64 * tick;
    let a = throw.theta_dot / t_brake;
    let reference = |t: f64| -> (f64, f64) {
        if t <= t_brake {
            (theta0 + 0.5 * a * t * t, a * t)
        } else {
            let s = (t - t_brake).min(throw.theta_dot / throw.braking);
            (
                theta0 + 0.5 * a * t_brake * t_brake + throw.theta_dot * s - 0.5 * throw.braking * s * s,
                throw.theta_dot - throw.braking * s,
            )
        }
    };
    let (m, d) = (params.part.mass, 0.5 * params.part.height);
    let inertia_arm = params.arm.inertia();
    let inertia_part = params.part.inertia() + m * (throw.radius * throw.radius + d * d);
    let gain = 1.0 + params.arm.torque_constant_error;
    let mut reading = plant.arm();
    let mut at_brake = None;
    let mut speeds = Vec::new();
    let total = brake_tick + ((FLIGHT_TIME + 0.01) / tick).ceil() as usize;
    for k in 0..total {
        let t = k as f64 * tick;
        if k == brake_tick {
            at_brake = Some((reading.theta, reading.theta_dot, reading.time));
        }
        let (th, w) = reference(t);
        let (_, w_next) = reference(t + tick);
        let alpha = (w_next - w) / tick;
        let on_arm = plant.released_at().is_none();
        let inertia = inertia_arm + if on_arm { inertia_part } else { 0.0 };
        let gravity = if on_arm {
            m * params.gravity * (throw.radius * th.cos() - d * th.sin())
        } else {
            0.0
        };
        let ff = inertia * alpha + gravity + params.arm.viscous_friction * w;
        let tau = ff / gain + 400.0 * (th - reading.theta) + 12.0 * (w - reading.theta_dot);
        reading = plant.step(tau);
        speeds.push((reading.time, reading.theta_dot));
    }
    let (theta, theta_dot, t0) = at_brake?;
    let released = plant.released_at()?;
    let spin = plant.true_state_at_time(released + 2e-3)?.velocity.phi_dot;
    // Compare at the goal time, or just before the part touched anything again.
    let compare_at = plant
        .touchdown_at()
        .map_or(t0 + FLIGHT_TIME, |t| (t - 2e-3).min(t0 + FLIGHT_TIME));
    let state = plant.true_state_at_time(compare_at)?;
    // Mean deceleration from the start of braking to separation, from the arm's speed at the
    // first tick after separation.
    let &(t_sep, w_sep) = speeds.iter().find(|(t, _)| *t >= released)?;
    Some(PlantThrow {
        theta,
        theta_dot,
        separation: released - t0,
        spin,
        compare_time: compare_at - t0,
        phi_at_goal: state.pose.phi,
        achieved_braking: (theta_dot - w_sep) / (t_sep - t0),
    })
}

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
                    let throw = Throw {
                        theta_dot,
                        radius,
                        braking,
                    };
                    let Some(p) = run_plant(&params, &throw) else {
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
                    let _ = braking;
                    let spin_err = sep.spin() - p.spin;
                    let phi_err_deg = (z[2] - p.phi_at_goal).to_degrees();
                    let ideal_spin_err = p.theta_dot - p.spin;
                    let ideal_phi_err_deg = (zi[2] - p.phi_at_goal).to_degrees();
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
