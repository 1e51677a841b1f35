//! The landing curve: every release state that brings the part to one landing point.
//!
//! A goal (x, y, φ, ẏ) fixes four equations in u = (θ_t, θ̇_t, l_t, t_f). Without φ the three
//! equations (x, y, ẏ) leave a curve of release states, traced here over θ̇_t. Along it the
//! orientation φ varies: the orientations a landing point can be reached with are the values
//! of φ on the curve's admissible stretches, and the release states for a goal are where φ
//! crosses the goal's φ (modulo 2π).
//!
//! For each θ̇_t on a grid the ideal flight (eq 11) gives seeds: for each θ_t of a scan, x and
//! ẏ fix l_t and t_f in closed form, and Newton on the ideal flight finds its release states
//! from there. Newton's method then solves the three equations under the actual model. Its
//! (x, y, ẏ) rows differ little from the ideal flight's, so the ideal Jacobian steers Newton
//! and each iteration costs one model evaluation.

use crate::cell::Cell;
use crate::flight::{FlightModel, FlightParams, IdealFlight};
use crate::parallel;
use crate::search::SearchOptions;
use nalgebra::{Matrix3, Vector3, Vector4};
use std::f64::consts::FRAC_PI_2;

/// A landing point: (x, y, ẏ) at arrival.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LandingPoint {
    pub x: f64,
    pub y: f64,
    pub y_dot: f64,
}

/// One release state on the curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurvePoint {
    pub u: FlightParams,
    /// φ on arrival, rad, unwrapped.
    pub phi: f64,
}

/// The curve's points at consecutive θ̇_t that belong together (one branch of release angle).
pub type Branch = Vec<CurvePoint>;

/// Traces the curve for θ̇_t in (0, `speed_max`]: its branches, each ordered by θ̇_t.
pub fn trace(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    speed_max: f64,
    opts: &SearchOptions,
) -> Vec<Branch> {
    let n = opts.speed_seeds.max(4);
    let speeds: Vec<f64> = (0..n).map(|k| speed_max * (k as f64 + 1.0) / n as f64).collect();
    let per_speed = parallel::map(&speeds, opts.threads, |&w| points_at(model, cell, at, w, opts));
    let mut branches: Vec<Branch> = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    for points in per_speed {
        let mut next_open = Vec::new();
        for p in points {
            // Continue the open branch whose last point is nearest in θ_t, if near enough.
            let gap = |b: usize| (branches[b][branches[b].len() - 1].u.theta - p.u.theta).abs();
            let near = open
                .iter()
                .copied()
                .filter(|&b| !next_open.contains(&b) && gap(b) < 0.25)
                .min_by(|&a, &b| gap(a).total_cmp(&gap(b)));
            match near {
                Some(b) => {
                    branches[b].push(p);
                    next_open.push(b);
                }
                None => {
                    branches.push(vec![p]);
                    next_open.push(branches.len() - 1);
                }
            }
        }
        open = next_open;
    }
    // The grid's spacing, which is also its lowest speed. Each branch's two ends are followed
    // apart, all in parallel.
    let step = speed_max / n as f64;
    let ends: Vec<(usize, f64)> = (0..branches.len()).flat_map(|b| [(b, -step), (b, step)]).collect();
    let grown = parallel::map(&ends, opts.threads, |&(b, dir)| {
        let end = match dir < 0.0 {
            true => branches[b][0],
            false => branches[b][branches[b].len() - 1],
        };
        extension(model, cell, at, end, dir, step, speed_max, opts)
    });
    for (&(b, dir), points) in ends.iter().zip(grown) {
        match dir < 0.0 {
            true => {
                branches[b].splice(0..0, points.into_iter().rev());
            }
            false => branches[b].extend(points),
        }
    }
    branches
}

/// The points that follow a branch on from its end `end` inside (`lowest`, `speed_max`), in
/// the direction of `step` and in its order, as far as it goes: it ends at a fold, where it
/// turns back in θ̇_t (and meets another branch), or at a limit of Newton.
#[allow(clippy::too_many_arguments)]
fn extension(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    mut end: CurvePoint,
    mut step: f64,
    lowest: f64,
    speed_max: f64,
    opts: &SearchOptions,
) -> Vec<CurvePoint> {
    let mut points = Vec::new();
    let (max_step, min_step) = (step.abs(), 1e-4 * step.abs());
    while step.abs() > min_step {
        let w = end.u.theta_dot + step;
        if w < lowest - 1e-12 || w > speed_max + 1e-12 {
            break;
        }
        // A step past the branch's end fails at once: Newton that cannot cut the residual with
        // a tenth of its step is taken as beyond it, not searched with ever shorter ones.
        let seed = FlightParams { theta_dot: w, ..end.u };
        match solve(model, cell, at, seed, opts, CONTINUATION_MIN_STEP) {
            Some(p) if (p.u.theta - end.u.theta).abs() < 0.1 => {
                points.push(p);
                end = p;
                step = (2.0 * step).clamp(-max_step, max_step);
            }
            _ => step *= 0.5,
        }
    }
    points
}

/// The point of the curve at `theta_dot` on the branch through `near`, if Newton finds it.
pub fn point_near(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    theta_dot: f64,
    near: &FlightParams,
    opts: &SearchOptions,
) -> Option<CurvePoint> {
    solve(model, cell, at, FlightParams { theta_dot, ..*near }, opts, MIN_STEP)
}

/// Every point of the curve at one θ̇_t.
fn points_at(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    theta_dot: f64,
    opts: &SearchOptions,
) -> Vec<CurvePoint> {
    let mut found: Vec<CurvePoint> = Vec::new();
    for seed in ideal_seeds(cell, at, theta_dot, opts) {
        if let Some(p) = solve(model, cell, at, seed, opts, MIN_STEP) {
            if !found.iter().any(|f| (f.u.theta - p.u.theta).abs() < 1e-6) {
                found.push(p);
            }
        }
    }
    found.sort_by(|a, b| a.u.theta.total_cmp(&b.u.theta));
    found
}

/// Release states of the ideal flight at `theta_dot` reaching the landing point: for each θ_t
/// of a scan, x and ẏ give t_f (a quadratic) and l_t, which seed Newton on the ideal flight.
fn ideal_seeds(cell: &Cell, at: &LandingPoint, theta_dot: f64, opts: &SearchOptions) -> Vec<FlightParams> {
    let (d, g) = (cell.part.d, cell.gravity);
    // For one θ_t: the (l_t, t_f) pair of each root of the quadratic.
    let candidates = |theta: f64| -> [Option<(f64, f64)>; 2] {
        let (s, c) = theta.sin_cos();
        // ẏ = θ̇ (r c − d s) − g t  ⇒  r = A + B t.
        let (a, b) = (at.y_dot / (theta_dot * c) + d * s / c, g / (theta_dot * c));
        // x = r c − d s − θ̇ t (d c + r s), a quadratic in t.
        let (q2, q1, q0) = (
            -theta_dot * s * b,
            b * c - theta_dot * d * c - theta_dot * s * a,
            a * c - d * s - at.x,
        );
        // The root that stays finite as q2 → 0 first (numerically stable form), so that each
        // root index is continuous in θ_t.
        let disc = q1 * q1 - 4.0 * q2 * q0;
        let roots = if disc < 0.0 {
            [None, None]
        } else {
            let big = -q1 - q1.signum() * disc.sqrt();
            [
                (big.abs() > 1e-300).then(|| 2.0 * q0 / big),
                (q2.abs() > 1e-300).then(|| big / (2.0 * q2)),
            ]
        };
        roots.map(|t| {
            let t = t?;
            let r = a + b * t;
            (t > 1e-3 && t < opts.flight_time_max && r > 0.0 && r < 10.0 * cell.arm.reach).then_some((r, t))
        })
    };
    // Every candidate of a scan over θ_t seeds Newton on the ideal flight itself (cheap and
    // exact); the distinct solutions seed the actual model.
    let ideal = IdealFlight::new(cell);
    let m = opts.theta_seeds.max(8);
    let mut seeds: Vec<FlightParams> = Vec::new();
    for i in 0..m {
        let theta = -FRAC_PI_2 + std::f64::consts::PI * (i as f64 + 0.5) / m as f64;
        for (radius, flight_time) in candidates(theta).into_iter().flatten() {
            let seed = FlightParams {
                theta,
                theta_dot,
                radius,
                flight_time,
            };
            if let Some(p) = solve(&ideal, cell, at, seed, opts, MIN_STEP) {
                if !seeds.iter().any(|q| (q.theta - p.u.theta).abs() < 1e-6) {
                    seeds.push(p.u);
                }
            }
        }
    }
    seeds
}

/// The shortest fraction of a Newton step its line search tries.
const MIN_STEP: f64 = 1e-3;
/// The shortest fraction a step along a branch ([`extension`]) tries before it is taken as past
/// the branch's end: there each failing step costs the line search's evaluations, and a
/// branch's two ends take a dozen of them each (2.5× fewer evaluations than [`MIN_STEP`]).
const CONTINUATION_MIN_STEP: f64 = 0.1;

/// Newton on (x, y, ẏ)(θ_t, l_t, t_f) = the landing point at fixed θ̇_t, steered by the ideal
/// flight's Jacobian; its line search halves a step down to `min_step` of it.
fn solve(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    seed: FlightParams,
    opts: &SearchOptions,
    min_step: f64,
) -> Option<CurvePoint> {
    let ideal = IdealFlight::new(cell);
    let target = Vector3::new(at.x, at.y, at.y_dot);
    let res = model.resolution();
    let tol = Vector3::new(res[0], res[1], res[3]).map(|r| r.max(opts.tolerance));
    let mut u = seed;
    let mut z = model.value(&u);
    let residual = |z: &Vector4<f64>| Vector3::new(z[0], z[1], z[3]) - target;
    let mut r = residual(&z);
    let physical = |u: &FlightParams| u.theta.abs() < FRAC_PI_2 && u.radius > 0.0 && u.flight_time > 0.0;
    for _ in 0..opts.max_iter {
        if r.iter().zip(tol.iter()).all(|(a, t)| a.abs() < *t) {
            return physical(&u).then_some(CurvePoint { u, phi: z[2] });
        }
        // Rows (x, y, ẏ), columns (θ_t, l_t, t_f) of ∂z/∂u.
        let j = ideal.predict(&u).dz_du;
        let jac = Matrix3::from_fn(|r, c| j[([0, 1, 3][r], [0, 2, 3][c])]);
        let step = jac.lu().solve(&r)?;
        let mut alpha = 1.0;
        loop {
            let trial = FlightParams {
                theta: u.theta - alpha * step[0],
                radius: u.radius - alpha * step[1],
                flight_time: u.flight_time - alpha * step[2],
                ..u
            };
            if physical(&trial) {
                let zt = model.value(&trial);
                let rt = residual(&zt);
                if rt.norm() < r.norm() {
                    (u, z, r) = (trial, zt, rt);
                    break;
                }
            }
            alpha *= 0.5;
            if alpha < min_step {
                return None;
            }
        }
    }
    None
}
