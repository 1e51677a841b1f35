//! The paper's goal (0 m, 0.4 m, 150°, 0 m/s) with the paper's cell and settings: the plan
//! lands where the paper's does, satisfies every constraint at the knots and between them,
//! brakes inside the limits, and does not depend on the number of threads.

#![allow(clippy::unwrap_used)] // test helpers: a failure is the test's panic

use throwcell_model::{grasp, Cell, FlightModel, Goal, IdealFlight};
use throwcell_plan::{Objective, Plan, Planner, PlannerSettings};

fn goal() -> Goal {
    Goal {
        x: 0.0,
        y: 0.4,
        phi: 150f64.to_radians(),
        y_dot: 0.0,
    }
}

fn plan_with(settings: PlannerSettings) -> (Cell, Plan) {
    let cell = Cell::paper();
    let model = IdealFlight::new(&cell);
    let plan = Planner::new(&cell, &model, settings).unwrap().plan(&goal()).unwrap();
    (cell, plan)
}

#[test]
fn lands_in_the_papers_ranges() {
    let (_, p) = plan_with(PlannerSettings::default());
    assert!((0.34..=0.375).contains(&p.release.theta), "θ_t = {}", p.release.theta);
    assert!(
        (9.2..=9.4).contains(&p.release.theta_dot),
        "θ̇_t = {}",
        p.release.theta_dot
    );
    assert!((-0.65..=-0.50).contains(&p.theta0), "θ_0 = {}", p.theta0);
    assert!((0.18..=0.21).contains(&p.release_time), "t_t = {}", p.release_time);
    // An independent SLSQP on the same problem reaches about 118.8.
    assert!(p.objective >= 118.8, "objective {}", p.objective);
    assert_eq!(p.successful_starts, p.starts);
}

#[test]
fn plan_satisfies_every_constraint_at_knots_and_between() {
    let (cell, p) = plan_with(PlannerSettings::default());
    let a = &cell.arm;
    let sp = p.spline();
    let m = &p.margins;
    // At the knots the margins bound the constraints (14)–(19).
    for i in 0..=10 {
        let t = i as f64 * p.dt;
        let (th, w, acc) = sp.eval(t);
        let l = grasp::loads(&cell, th, w, acc, p.release.radius);
        let tol = 1e-6;
        assert!(
            l.n >= m.n - tol && l.m_a <= m.m_a + tol && l.m_b >= m.m_b - tol,
            "grasp at knot {i}: {l:?}"
        );
        assert!(th >= a.theta_min + m.theta - tol && th <= a.theta_max - m.theta + tol);
        assert!(w.abs() <= a.theta_dot_max - m.theta_dot + tol);
        assert!(l.tau.abs() <= a.tau_max - m.tau + tol);
    }
    // θ̇(0) = 0 (25) and the release state reaches the goal (23).
    assert!(sp.eval(0.0).1.abs() < 1e-6);
    let z = IdealFlight::new(&cell).predict(&p.release).z;
    assert!((z - goal().to_vector()).amax() < 1e-6, "z = {z}");
    // Densely between the knots every constraint (4)–(9) still holds.
    assert!(p.dense_margins.all_hold(), "{:?}", p.dense_margins);
    // Braking separates the part at once and stops the arm inside its limit.
    assert!(p.braking.separation_force < 0.0);
    assert!(p.braking.stop_angle <= a.theta_max - m.theta + 1e-6);
    assert!(p.braking.peak_torque <= a.tau_max);
}

#[test]
fn answer_does_not_depend_on_the_thread_count() {
    let plans: Vec<Plan> = [1, 2, 3]
        .into_iter()
        .map(|threads| {
            plan_with(PlannerSettings {
                threads,
                ..Default::default()
            })
            .1
        })
        .collect();
    for p in &plans[1..] {
        assert_eq!(p.control_points, plans[0].control_points);
        assert_eq!(p.objective.to_bits(), plans[0].objective.to_bits());
        assert_eq!(p.start_objectives.len(), plans[0].start_objectives.len());
    }
}

#[test]
fn another_seed_gives_other_starts_but_the_same_optimum() {
    let (_, a) = plan_with(PlannerSettings::default());
    let (_, b) = plan_with(PlannerSettings {
        seed: 7,
        ..Default::default()
    });
    assert_ne!(a.start_objectives, b.start_objectives);
    assert!((a.objective - b.objective).abs() < 1e-3 * a.objective);
}

#[test]
fn intermediate_points_are_enforced() {
    let (cell, p) = plan_with(PlannerSettings {
        intermediate_points: 3,
        ..Default::default()
    });
    let sp = p.spline();
    for k in 0..=40 {
        let t = k as f64 * p.dt / 4.0;
        let (th, w, acc) = sp.eval(t);
        let l = grasp::loads(&cell, th, w, acc, p.release.radius);
        assert!(l.n >= p.margins.n - 1e-6 && l.m_a <= p.margins.m_a + 1e-6 && l.m_b >= p.margins.m_b - 1e-6);
    }
}

#[test]
fn max_min_objective_balances_the_normalised_margins() {
    let (cell, p) = plan_with(PlannerSettings {
        objective: Objective::MaxMinNormalized,
        ..Default::default()
    });
    let part = &cell.part;
    let weight = part.mass * cell.gravity;
    let normalised = [
        p.margins.n / weight,
        -p.margins.m_a / (weight * part.l_a.max(part.l_b)),
        p.margins.m_b / (weight * part.l_a.max(part.l_b)),
        p.margins.theta / std::f64::consts::FRAC_PI_2,
        p.margins.theta_dot / cell.arm.theta_dot_max,
        p.margins.tau / cell.arm.tau_max,
    ];
    let least = normalised.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!((least - p.objective).abs() < 1e-6, "{normalised:?} vs {}", p.objective);
    // Here the release speed decides it: Δθ̇ ≤ θ̇_max − θ̇_t at the release knot.
    let speed_bound = (cell.arm.theta_dot_max - p.release.theta_dot) / cell.arm.theta_dot_max;
    assert!(
        (p.objective - speed_bound).abs() < 1e-6,
        "{} vs {speed_bound}",
        p.objective
    );
    // Beyond it the tie-break raises every margin to a good share of its scale, where the
    // paper's objective spends them on Δτ and Δθ̇ alone.
    assert!(normalised.iter().all(|&v| v >= least - 1e-9));
    assert!(normalised[0] > 0.5 && normalised[2] > 0.5, "{normalised:?}");
    assert!(p.dense_margins.all_hold());
}
