//! How smoothly the planned release state follows the goal.
//!
//! `cargo bench --bench plan_smoothness` sweeps the goal's φ̂ over 1° in 41 steps of 0.025° at
//! three landing points spread over the workspace, planning each goal in-process with the
//! planner the planner service runs (the shipped cell configuration, release model, 2 threads).
//! Along a sweep the release state u = (θ_t, θ̇_t, l_t, t_f) should move smoothly with φ̂
//! wherever the branch, the turns and the braking stay the same. Per goal it prints whether
//! θ̇_t is monotone over those stretches, the largest |second difference| of each component of
//! u there, whether a repeated plan gives the same bits, and the plan time p50; it writes
//! `target/bench/plan_smoothness.json`.

use serde_json::{json, Value};
use std::time::Instant;
use throwcell_config::CellConfig;
use throwcell_fit::median;
use throwcell_model::Goal;
use throwcell_plan::{Plan, Planner, PlannerSettings};

const POINTS: usize = 41;
const STEP_DEG: f64 = 0.025;

/// One sweep: a landing point (x, y, ẏ) and the first φ̂ of its sweep, degrees.
struct Sweep {
    name: &'static str,
    x: f64,
    y: f64,
    y_dot: f64,
    phi0_deg: f64,
}

/// What one stretch of the sweep on one branch and braking looks like.
#[derive(Default)]
struct Smoothness {
    monotone: bool,
    /// max |Δ²| of θ_t, θ̇_t, l_t, t_f between neighbouring plans of a stretch.
    second_difference: [f64; 4],
    /// Number of stretches (branch, turns or braking changes split a sweep).
    stretches: usize,
}

fn key(p: &Plan) -> (&'static str, i32, u64) {
    (p.branch, p.turns, p.braking.deceleration.to_bits())
}

fn smoothness(plans: &[Option<Plan>]) -> Smoothness {
    let mut s = Smoothness {
        monotone: true,
        ..Smoothness::default()
    };
    // Stretches of consecutive successful plans with one branch, turns and braking.
    let mut stretch: Vec<&Plan> = Vec::new();
    let close = |stretch: &mut Vec<&Plan>, s: &mut Smoothness| {
        if stretch.is_empty() {
            return;
        }
        s.stretches += 1;
        let v: Vec<[f64; 4]> = stretch
            .iter()
            .map(|p| {
                let u = p.release;
                [u.theta, u.theta_dot, u.radius, u.flight_time]
            })
            .collect();
        let signs: Vec<f64> = v.windows(2).map(|w| (w[1][1] - w[0][1]).signum()).collect();
        if signs.windows(2).any(|w| w[0] != w[1]) {
            s.monotone = false;
        }
        for w in v.windows(3) {
            for (k, d) in s.second_difference.iter_mut().enumerate() {
                *d = d.max((w[2][k] - 2.0 * w[1][k] + w[0][k]).abs());
            }
        }
        stretch.clear();
    };
    for p in plans {
        match p {
            Some(p) if stretch.last().is_none_or(|q| key(q) == key(p)) => stretch.push(p),
            Some(p) => {
                close(&mut stretch, &mut s);
                stretch.push(p);
            }
            None => close(&mut stretch, &mut s),
        }
    }
    close(&mut stretch, &mut s);
    s
}

/// The landing points, each with the first φ̂ of its sweep inside the band there.
fn sweeps() -> [Sweep; 3] {
    // φ̂ bands from `throwcell-planner reach`: -79°–75°, -53°–103° and -144°–43°.
    [
        Sweep {
            name: "(0, 0.4, ẏ 0)",
            x: 0.0,
            y: 0.4,
            y_dot: 0.0,
            phi0_deg: 50.0,
        },
        Sweep {
            name: "(-0.15, 0.35, ẏ -0.5)",
            x: -0.15,
            y: 0.35,
            y_dot: -0.5,
            phi0_deg: 30.0,
        },
        Sweep {
            name: "(0.08, 0.48, ẏ -0.2)",
            x: 0.08,
            y: 0.48,
            y_dot: -0.2,
            phi0_deg: 0.0,
        },
    ]
}

/// The goal at step `i` of a sweep.
fn goal_at(sw: &Sweep, i: usize) -> Goal {
    Goal {
        x: sw.x,
        y: sw.y,
        phi: (sw.phi0_deg + STEP_DEG * i as f64).to_radians(),
        y_dot: sw.y_dot,
    }
}

/// The plans of one sweep, their times (ms) and each goal's figures.
struct SweepRun {
    plans: Vec<Option<Plan>>,
    times: Vec<f64>,
    samples: Vec<Value>,
}

fn run_sweep(planner: &Planner, sw: &Sweep) -> SweepRun {
    let mut run = SweepRun {
        plans: Vec::with_capacity(POINTS),
        times: Vec::with_capacity(POINTS),
        samples: Vec::with_capacity(POINTS),
    };
    for i in 0..POINTS {
        let phi_deg = sw.phi0_deg + STEP_DEG * i as f64;
        let goal = goal_at(sw, i);
        let t = Instant::now();
        let plan = planner.plan(&goal);
        run.times.push(t.elapsed().as_secs_f64() * 1e3);
        run.samples.push(match &plan {
            Ok(p) => json!({
                "phi_deg": phi_deg, "theta_t": p.release.theta, "theta_dot_t": p.release.theta_dot,
                "radius": p.release.radius, "flight_time": p.release.flight_time, "branch": p.branch,
                "turns": p.turns, "braking": p.braking.deceleration, "goal_residual": p.goal_residual,
            }),
            Err(e) => json!({ "phi_deg": phi_deg, "error": e.to_string() }),
        });
        run.plans.push(plan.ok());
    }
    run
}

/// Prints the row of one sweep and returns its figures; `same` says whether the middle goal
/// planned again gave the same release bits.
fn report(sw: &Sweep, run: SweepRun, same: bool) -> Value {
    let ok = run.plans.iter().filter(|p| p.is_some()).count();
    let s = smoothness(&run.plans);
    let p50 = median(&run.times).unwrap_or(f64::NAN);
    let d2 = s.second_difference;
    println!(
        "{:<24} {:>8.3}° {:>2}/{:<2} {:>9} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>6} {:>8.2}",
        sw.name,
        sw.phi0_deg,
        ok,
        POINTS,
        if s.monotone { "yes" } else { "no" },
        d2[0],
        d2[1],
        d2[2],
        d2[3],
        if same { "yes" } else { "NO" },
        p50
    );
    json!({
        "landing_point": sw.name, "x": sw.x, "y": sw.y, "y_dot": sw.y_dot,
        "phi_from_deg": sw.phi0_deg, "step_deg": STEP_DEG, "points": POINTS, "planned": ok,
        "stretches": s.stretches, "theta_dot_monotone": s.monotone,
        "max_second_difference": { "theta_t": d2[0], "theta_dot_t": d2[1], "radius": d2[2], "flight_time": d2[3] },
        "deterministic": same, "plan_p50_ms": p50, "samples": run.samples,
    })
}

fn main() {
    let config = CellConfig::default();
    let cell = config.cell().expect("the shipped cell is valid");
    let model = config.flight_model(&cell).expect("the shipped flight model is valid");
    let settings = PlannerSettings {
        threads: 2,
        ..config.planner.clone()
    };
    let planner = Planner::new(&cell, model.as_ref(), settings).expect("valid settings");
    println!(
        "{:<24} {:>9} {:>5} {:>9} {:>10} {:>10} {:>10} {:>10} {:>6} {:>8}",
        "landing point", "φ̂ from", "ok", "monotone", "Δ²θ_t", "Δ²θ̇_t", "Δ²l_t", "Δ²t_f", "same", "p50 ms"
    );
    let mut rows = Vec::new();
    for sw in &sweeps() {
        let run = run_sweep(&planner, sw);
        // Determinism: the middle goal planned again gives the same release bits.
        let again = planner.plan(&goal_at(sw, POINTS / 2)).ok();
        let bits = |p: &Option<Plan>| p.as_ref().map(|p| p.release.to_vector().map(f64::to_bits));
        let same = bits(&again) == bits(&run.plans[POINTS / 2]);
        rows.push(report(sw, run, same));
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).expect("create target/bench");
    let path = dir.join("plan_smoothness.json");
    std::fs::write(&path, serde_json::to_string_pretty(&rows).expect("rows serialise")).expect("write the table");
    println!("wrote {}", path.display());
}
