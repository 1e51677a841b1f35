//! Cost of the release model, beside the ideal one, in one run.
//!
//! `cargo bench --bench release_model` times one evaluation of z = g(u), one with its
//! Jacobian, the inverse and the reachable band of a landing point, and a whole plan with
//! each model (2 threads, 32 starts), by median over interleaved repetitions, prints a table
//! and writes `target/bench/release_model.json`.

use serde_json::json;
use std::time::Instant;
use throwcell_fit::median;
use throwcell_model::{
    reachable_orientations, release_states, Cell, FlightModel, FlightParams, Goal, IdealFlight, LandingPoint,
    PartShape, ReleaseFlight, ReleaseParams, SearchOptions,
};
use throwcell_plan::{Planner, PlannerSettings};

const REPETITIONS: usize = 15;

fn time<T>(f: impl FnOnce() -> T) -> f64 {
    let t = Instant::now();
    std::hint::black_box(f());
    t.elapsed().as_secs_f64() * 1e6
}

fn main() {
    let cell = Cell::paper();
    let shape = PartShape::Rectangle {
        width: 0.06,
        height: 0.03,
    };
    let settings = PlannerSettings {
        threads: 2,
        ..PlannerSettings::default()
    };
    let release = ReleaseFlight::new(&cell, &shape, &ReleaseParams::default(), settings.braking_deceleration)
        .expect("default release parameters are valid");
    let ideal = IdealFlight::new(&cell);
    // Each model plans a goal it reaches at (0, 0.4, ẏ 0): 50° under the release, the paper's
    // 150° under the ideal model.
    let models: [(&str, &dyn FlightModel, f64); 2] = [("release", &release, 50.0), ("ideal", &ideal, 150.0)];
    let u = FlightParams {
        theta: 0.28,
        theta_dot: 10.3,
        radius: 0.262,
        flight_time: 0.2525,
    };
    let at = LandingPoint {
        x: 0.0,
        y: 0.4,
        y_dot: 0.0,
    };
    let opts = SearchOptions::default();
    let cases = ["value", "value_and_jacobian", "inverse", "reach", "plan"];
    let mut samples = vec![vec![Vec::new(); cases.len()]; models.len()];
    for _ in 0..REPETITIONS {
        for (m, (_, model, phi_deg)) in models.iter().enumerate() {
            let goal = Goal {
                x: 0.0,
                y: 0.4,
                phi: phi_deg.to_radians(),
                y_dot: 0.0,
            };
            let planner = Planner::new(&cell, *model, settings.clone()).expect("valid settings");
            samples[m][0].push(time(|| model.value(&u)));
            samples[m][1].push(time(|| model.predict(&u)));
            samples[m][2].push(time(|| release_states(*model, &cell, &goal, &opts)));
            samples[m][3].push(time(|| reachable_orientations(*model, &cell, &at, &opts)));
            samples[m][4].push(time(|| planner.plan(&goal)));
        }
    }
    let mut rows = Vec::new();
    println!(
        "{:>20} | {:>12} | {:>12} | {:>6}",
        "median µs", "release", "ideal", "ratio"
    );
    for (k, case) in cases.iter().enumerate() {
        let r = median(&samples[0][k]).unwrap_or(f64::NAN);
        let i = median(&samples[1][k]).unwrap_or(f64::NAN);
        println!("{case:>20} | {r:>12.1} | {i:>12.1} | {:>6.1}", r / i);
        rows.push(json!({"case": case, "release_us": r, "ideal_us": i, "ratio": r / i}));
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).expect("create target/bench");
    let path = dir.join("release_model.json");
    std::fs::write(&path, serde_json::to_string_pretty(&rows).expect("rows serialise")).expect("write the table");
    println!("wrote {}", path.display());
}
