//! What `once` prints: one JSON object, or a short summary for a person.

use serde_json::{json, Value};
use throwcell_model::Cell;
use throwcell_plan::{Margins, Plan, PlannerSettings};

/// Prints an error: `{"error": {"kind", "message"}}` on stdout with `--json`, a line on stderr otherwise.
pub fn error(json: bool, kind: &str, message: &str) {
    if json {
        println!("{}", json!({ "error": { "kind": kind, "message": message } }));
    } else {
        eprintln!("throwcell-planner: {message}");
    }
}

fn margins(m: &Margins) -> Value {
    serde_json::to_value(m).unwrap_or(Value::Null)
}

/// The plan as the JSON object of `once --json`.
pub fn plan_json(plan: &Plan, settings: &PlannerSettings, solve_ms: f64) -> Value {
    let g = &plan.goal;
    json!({
        "goal": [g.x, g.y, g.phi.to_degrees(), g.y_dot],
        "flight_model": plan.flight_model,
        "release": {
            "theta": plan.release.theta,
            "theta_dot": plan.release.theta_dot,
            "radius": plan.release.radius,
            "flight_time": plan.release.flight_time,
            "turns": plan.turns,
            "goal_residual": plan.goal_residual,
            "branch": plan.branch,
            "branch_slope": plan.branch_slope,
        },
        "theta0": plan.theta0,
        "release_time": plan.release_time,
        "dt": plan.dt,
        "control_points": plan.control_points,
        "margins": margins(&plan.margins),
        "dense_margins": margins(&plan.dense_margins),
        "dense_ok": plan.dense_margins.all_hold(),
        "objective": plan.objective,
        "objective_kind": settings.objective.name(),
        "braking": serde_json::to_value(plan.braking).unwrap_or(Value::Null),
        "starts": plan.starts,
        "successful_starts": plan.successful_starts,
        "sqp_iterations": plan.sqp_iterations,
        "solve_ms": solve_ms,
    })
}

pub fn plan(json: bool, plan: &Plan, settings: &PlannerSettings, cell: &Cell, solve_ms: f64) {
    if json {
        println!("{}", plan_json(plan, settings, solve_ms));
        return;
    }
    let r = &plan.release;
    let m = &plan.margins;
    let d = &plan.dense_margins;
    let b = &plan.braking;
    println!(
        "goal      x {:.3} m  y {:.3} m  φ {:.1}°  ẏ {:.3} m/s  ({} model)",
        plan.goal.x,
        plan.goal.y,
        plan.goal.phi.to_degrees(),
        plan.goal.y_dot,
        plan.flight_model
    );
    println!(
        "release   θ_t {:.4} rad  θ̇_t {:.3} rad/s  radius {:.4} m  flight {:.4} s  at t_t {:.4} s  ({} branch, dφ/dθ̇_t {:+.3})",
        r.theta, r.theta_dot, r.radius, r.flight_time, plan.release_time, plan.branch, plan.branch_slope
    );
    println!("start     θ_0 {:.4} rad at rest, Δt {:.4} s", plan.theta0, plan.dt);
    println!(
        "margins   ΔN {:.3} N  ΔM_A {:.4} N·m  ΔM_B {:.4} N·m  Δθ {:.3} rad  Δθ̇ {:.3} rad/s  Δτ {:.2} N·m",
        m.n, m.m_a, m.m_b, m.theta, m.theta_dot, m.tau
    );
    println!(
        "dense     min N {:.3} N  max M_A {:.4} N·m  min M_B {:.4} N·m  θ {:.3} rad  θ̇ {:.3} rad/s  τ {:.2} N·m  ({})",
        d.n,
        d.m_a,
        d.m_b,
        d.theta,
        d.theta_dot,
        d.tau,
        if d.all_hold() {
            "all constraints hold"
        } else {
            "A CONSTRAINT IS BROKEN between knots"
        }
    );
    println!(
        "braking   {:.0} rad/s² for {:.4} s, stops at {:.3} rad (limit {:.3}), peak {:.2} N·m, N after release {:.3} N",
        b.deceleration, b.duration, b.stop_angle, cell.arm.theta_max, b.peak_torque, b.separation_force
    );
    println!(
        "objective {:.4} ({}), {}/{} starts converged, {:.1} ms",
        plan.objective,
        settings.objective.name(),
        plan.successful_starts,
        plan.starts,
        solve_ms
    );
}
