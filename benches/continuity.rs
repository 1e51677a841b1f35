//! Is the cell's outcome continuous in its command? Sweeps of the goal's φ through the real
//! processes.
//!
//! `cargo bench --bench continuity` builds the cell's executables, then for each of three goals
//! spread over the workspace runs `throwcell-launch --scenario throw --throws 1 --seed 1` (lock-
//! step) at 41 goal orientations φ̂ 0.025° apart and reads from `outcomes.jsonl` the planned
//! release speed θ̇_t and the part's true φ at the goal time. It prints, per goal, the largest
//! change of the true φ between neighbouring φ̂ (end to end: planner, servo and plant), the same
//! between neighbours in the order of θ̇_t and the largest deviation of the true φ from a
//! quadratic fit in θ̇_t (servo and plant), and whether θ̇_t is monotone in φ̂. It writes
//! `target/bench/continuity.json`. Target: no neighbour change over 0.05°.
//!
//! The cell is the built-in one without its pallet nest, so that every part is still in free
//! flight at the goal time (the nest at (0, 0.4) would stop throws to that point before it).

use nalgebra::{DMatrix, DVector};
use serde_json::{json, Value};
use std::path::Path;
use std::process::Command;

/// The goals: x (m), y (m), the first φ̂ (°), ẏ (m/s).
const GOALS: [[f64; 4]; 3] = [
    [0.0, 0.4, 50.0, 0.0],
    [-0.15, 0.35, 20.0, -0.5],
    [0.08, 0.48, -40.0, -0.2],
];
const STEP_DEG: f64 = 0.025;
const POINTS: usize = 41;
const TARGET_DEG: f64 = 0.05;

#[path = "../tests/common/mod.rs"]
mod common;

use common::root;

/// One lock-step throw: (planned θ̇_t rad/s, true φ at the goal time °).
fn throw(config: &Path, run_dir: &Path, goal: [f64; 4]) -> Option<(f64, f64)> {
    let g: Vec<String> = goal.iter().map(|v| format!("{v}")).collect();
    let out = Command::new(common::bin("launch"))
        .args(["--scenario", "throw", "--goal", &g[0], &g[1], &g[2], &g[3]])
        .args(["--throws", "1", "--seed", "1", "--config"])
        .arg(config)
        .arg("--run-dir")
        .arg(run_dir)
        .output()
        .expect("the launcher runs");
    if !out.status.success() {
        eprintln!("launch at {goal:?} failed: {}", String::from_utf8_lossy(&out.stderr));
        return None;
    }
    let text = std::fs::read_to_string(run_dir.join("outcomes.jsonl")).ok()?;
    let o: Value = serde_json::from_str(text.lines().next()?).ok()?;
    Some((o["planned_release"]["theta_dot"].as_f64()?, o["truth"][2].as_f64()?))
}

fn max_step(v: &[f64]) -> f64 {
    v.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max)
}

/// Largest |residual| of the least-squares quadratic y(x).
fn quadratic_residual(x: &[f64], y: &[f64]) -> f64 {
    let mx = x.iter().sum::<f64>() / x.len() as f64;
    let a = DMatrix::from_fn(x.len(), 3, |i, j| (x[i] - mx).powi(j as i32));
    let b = DVector::from_column_slice(y);
    match a.clone().svd(true, true).solve(&b, 1e-12) {
        Ok(coef) => (a * coef - b).amax(),
        Err(_) => f64::NAN,
    }
}

fn main() {
    let work = tempfile::tempdir().expect("a temporary directory");
    let config = work.path().join("cell.toml");
    std::fs::write(&config, "[sim]\nnests = []\n").expect("write the cell configuration");
    let mut goals = Vec::new();
    println!(
        "{:>24} | {:>11} {:>11} {:>11} | {:>8} | {:>5}",
        "goal (x, y, φ̂ from, ẏ)", "max Δφ(φ̂)", "max Δφ(θ̇_t)", "fit dev", "θ̇_t mono", "pass"
    );
    for goal in GOALS {
        let mut rows = Vec::new();
        for k in 0..POINTS {
            let phi_hat = goal[2] + STEP_DEG * k as f64;
            let g = [goal[0], goal[1], (phi_hat * 1e4).round() / 1e4, goal[3]];
            let dir = work.path().join(format!("run-{}-{k}", goals.len()));
            match throw(&config, &dir, g) {
                Some((theta_dot, phi)) => rows.push((g[2], theta_dot, phi)),
                None => eprintln!("no outcome at {g:?}"),
            }
        }
        let phis: Vec<f64> = rows.iter().map(|r| r.2).collect();
        let mut by_speed = rows.clone();
        by_speed.sort_by(|a, b| a.1.total_cmp(&b.1));
        let speeds: Vec<f64> = by_speed.iter().map(|r| r.1).collect();
        let phis_by_speed: Vec<f64> = by_speed.iter().map(|r| r.2).collect();
        let (jump_hat, jump_speed) = (max_step(&phis), max_step(&phis_by_speed));
        let fit = quadratic_residual(&speeds, &phis_by_speed);
        let diffs: Vec<f64> = rows.windows(2).map(|w| w[1].1 - w[0].1).collect();
        let monotone = diffs.iter().all(|d| *d <= 0.0) || diffs.iter().all(|d| *d >= 0.0);
        let pass = rows.len() == POINTS && jump_hat <= TARGET_DEG;
        println!(
            "{:>24} | {:>10.4}° {:>10.4}° {:>10.4}° | {:>8} | {:>5}",
            format!("({}, {}, {}°, {})", goal[0], goal[1], goal[2], goal[3]),
            jump_hat,
            jump_speed,
            fit,
            if monotone { "yes" } else { "no" },
            pass
        );
        goals.push(json!({
            "goal": goal,
            "step_deg": STEP_DEG,
            "max_jump_vs_phi_hat_deg": jump_hat,
            "max_jump_vs_theta_dot_deg": jump_speed,
            "max_quadratic_deviation_vs_theta_dot_deg": fit,
            "theta_dot_monotone": monotone,
            "pass": pass,
            "points": rows.iter().map(|r| json!({"phi_hat": r.0, "theta_dot": r.1, "true_phi": r.2})).collect::<Vec<_>>(),
        }));
    }
    let dir = root().join("target/bench");
    std::fs::create_dir_all(&dir).expect("create target/bench");
    let path = dir.join("continuity.json");
    let report = json!({"target_deg": TARGET_DEG, "goals": goals});
    std::fs::write(&path, serde_json::to_string_pretty(&report).expect("serialise")).expect("write the report");
    println!("wrote {}", path.display());
}
