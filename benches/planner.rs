//! Planner speed: the paper's goal with 32 starts, and a few other reachable goals.
//!
//! `cargo bench --bench planner` prints a table and writes `target/bench/planner.json`.
//! Every configuration is timed in the same run, interleaved, and reported by its median over
//! the repetitions (the machine is shared). The reference objective of an independent SLSQP
//! implementation of the same problem (scipy, analytic Jacobians) for the paper's goal is 118.8.

use serde_json::{json, Value};
use std::time::Instant;
use throwcell_fit::median;
use throwcell_model::{Cell, FlightModel, FlightParams, Goal, IdealFlight};
use throwcell_plan::{Objective, Plan, PlanError, Planner, PlannerSettings, SolverSettings};

const REPETITIONS: usize = 21;
const SLSQP_OBJECTIVE: f64 = 118.8;
const TARGET_MS: f64 = 20.0;

struct Variant {
    name: &'static str,
    settings: PlannerSettings,
    solver: SolverSettings,
}

/// The paper's goal, then goals reachable by construction: the flight of a release inside
/// every limit.
fn goals(model: &IdealFlight) -> Vec<(&'static str, Goal)> {
    let mut goals = vec![(
        "paper (0, 0.4, 150°, 0)",
        Goal {
            x: 0.0,
            y: 0.4,
            phi: 150f64.to_radians(),
            y_dot: 0.0,
        },
    )];
    for (name, u) in [
        ("from θ 0.5, θ̇ 8, r 0.25, t 0.3", [0.5, 8.0, 0.25, 0.3]),
        ("from θ 0.1, θ̇ 10, r 0.2, t 0.25", [0.1, 10.0, 0.2, 0.25]),
        ("from θ 0.8, θ̇ 6, r 0.27, t 0.35", [0.8, 6.0, 0.27, 0.35]),
    ] {
        let z = model
            .predict(&FlightParams {
                theta: u[0],
                theta_dot: u[1],
                radius: u[2],
                flight_time: u[3],
            })
            .z;
        goals.push((name, Goal::from_vector(&z)));
    }
    goals
}

fn variants() -> [Variant; 4] {
    let base = PlannerSettings::default();
    [
        Variant {
            name: "default, 2 threads",
            settings: PlannerSettings {
                threads: 2,
                ..base.clone()
            },
            solver: SolverSettings::default(),
        },
        Variant {
            name: "default, 1 thread",
            settings: PlannerSettings {
                threads: 1,
                ..base.clone()
            },
            solver: SolverSettings::default(),
        },
        Variant {
            name: "BFGS in every start, 2 threads",
            settings: PlannerSettings {
                threads: 2,
                ..base.clone()
            },
            solver: {
                let mut s = SolverSettings::default();
                s.sqp.quasi_newton = true;
                s
            },
        },
        Variant {
            name: "max-min objective, 2 threads",
            settings: PlannerSettings {
                threads: 2,
                objective: Objective::MaxMinNormalized,
                ..base.clone()
            },
            solver: SolverSettings::default(),
        },
    ]
}

/// Plans `goal` with each variant [`REPETITIONS`] times; by variant, the times (ms) and the
/// last plan.
fn measure(
    cell: &Cell,
    model: &IdealFlight,
    goal: &Goal,
    variants: &[Variant],
) -> Vec<(Vec<f64>, Result<Plan, PlanError>)> {
    let planners: Vec<Planner> = variants
        .iter()
        .map(|v| Planner::with_solver(cell, model, v.settings.clone(), v.solver).expect("valid settings"))
        .collect();
    let mut times = vec![Vec::new(); variants.len()];
    let mut plans = vec![None; variants.len()];
    // Interleave the variants so that load on the machine falls on all of them alike.
    for _ in 0..REPETITIONS {
        for (k, planner) in planners.iter().enumerate() {
            let t = Instant::now();
            let plan = planner.plan(goal);
            times[k].push(t.elapsed().as_secs_f64() * 1e3);
            plans[k] = Some(plan);
        }
    }
    times
        .into_iter()
        .zip(plans)
        .map(|(t, p)| (t, p.expect("every variant ran")))
        .collect()
}

/// Prints the row of `goal` planned with `v` and returns its figures.
fn report(gname: &str, v: &Variant, times: &[f64], plan: &Result<Plan, PlanError>) -> Value {
    let p50 = median(times).unwrap_or(f64::NAN);
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    match plan {
        Ok(plan) => {
            println!(
                "{:<34} {:<32} {:>9.2} {:>9.2} {:>10.3} {:>12.5} {:>3}/{:<2} {:>5} {:>6}",
                gname,
                v.name,
                p50,
                min,
                p50 / plan.starts as f64,
                plan.objective,
                plan.successful_starts,
                plan.starts,
                plan.sqp_iterations,
                plan.qp_iterations
            );
            json!({
                "goal": gname, "variant": v.name, "threads": v.settings.threads,
                "objective_kind": v.settings.objective.name(),
                "p50_ms": p50, "min_ms": min, "per_start_ms": p50 / plan.starts as f64,
                "starts": plan.starts, "successful_starts": plan.successful_starts,
                "objective": plan.objective, "sqp_iterations": plan.sqp_iterations, "qp_iterations": plan.qp_iterations,
                "theta_t": plan.release.theta, "theta_dot_t": plan.release.theta_dot,
                "theta0": plan.theta0, "release_time": plan.release_time,
            })
        }
        Err(e) => {
            println!("{gname:<34} {:<32} failed: {e}", v.name);
            json!({ "goal": gname, "variant": v.name, "error": e.to_string() })
        }
    }
}

/// Prints the paper goal's verdict and returns the figures of `rows`.
fn summarise(rows: Vec<Value>) -> Value {
    let paper = &rows[0];
    let p50 = paper["p50_ms"].as_f64().unwrap_or(f64::NAN);
    let objective = paper["objective"].as_f64().unwrap_or(f64::NAN);
    println!(
        "\npaper goal, 32 starts, 2 threads: p50 {p50:.2} ms (target ≤ {TARGET_MS} ms: {}), objective {objective:.4} \
         vs SLSQP {SLSQP_OBJECTIVE} ({})",
        if p50 <= TARGET_MS { "met" } else { "missed" },
        if objective >= SLSQP_OBJECTIVE {
            "no lower"
        } else {
            "LOWER"
        }
    );
    json!({
        "repetitions": REPETITIONS,
        "target_ms": TARGET_MS,
        "slsqp_objective": SLSQP_OBJECTIVE,
        "paper_goal": { "p50_ms": p50, "objective": objective, "target_met": p50 <= TARGET_MS,
                        "objective_not_below_slsqp": objective >= SLSQP_OBJECTIVE },
        "rows": rows,
    })
}

fn main() {
    let cell = Cell::paper();
    let model = IdealFlight::new(&cell);
    let mut goals = goals(&model);
    let variants = variants();
    // `cargo bench --bench planner -- WORD` runs only the goals whose name contains WORD.
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    goals.retain(|(name, _)| filter.as_ref().is_none_or(|f| name.contains(f.as_str())));
    let mut rows = Vec::new();
    println!(
        "{:<34} {:<32} {:>9} {:>9} {:>10} {:>12} {:>6} {:>5} {:>6}",
        "goal", "variant", "p50 ms", "min ms", "ms/start", "objective", "ok", "iters", "ipm"
    );
    for (gname, goal) in &goals {
        for (v, (times, plan)) in variants.iter().zip(measure(&cell, &model, goal, &variants)) {
            rows.push(report(gname, v, &times, &plan));
        }
    }
    let out = summarise(rows);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    if let Err(e) = std::fs::create_dir_all(&dir).and_then(|_| {
        std::fs::write(
            dir.join("planner.json"),
            serde_json::to_string_pretty(&out).unwrap_or_default(),
        )
    }) {
        eprintln!("cannot write {}: {e}", dir.display());
        std::process::exit(1);
    }
    println!("wrote {}", dir.join("planner.json").display());
}
