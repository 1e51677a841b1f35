//! The inverse of the flight map: every admissible release state u with g(u) = z_d (eq 11).
//!
//! φ is matched modulo 2π, so each number of extra turns k gives its own equation
//! g(u) = (x, y, φ + 2πk, ẏ). Seeds come from the ballistic structure: for a seed (θ_t, θ̇_t)
//! the flight time follows from φ and the radius from ẏ; Newton's method with the model's
//! analytic Jacobian then solves all four equations. Seeds range beyond the arm's limits so
//! that, when no admissible state exists, the error can say which limit stands in the way.

use crate::cell::Cell;
use crate::flight::{FlightModel, FlightParams, Goal};
use nalgebra::Vector4;
use std::f64::consts::{FRAC_PI_2, TAU};

/// How hard to search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseOptions {
    /// Seeds over θ_t across (−π/2, π/2).
    pub theta_seeds: usize,
    /// Seeds over θ̇_t, from 0 to `speed_search_factor` × θ̇_max.
    pub speed_seeds: usize,
    /// How far beyond θ̇_max to look for the diagnosis of an unreachable goal.
    pub speed_search_factor: f64,
    /// Extra turns k of φ tried in each sense.
    pub max_turns: i32,
    /// Longest flight considered, s.
    pub flight_time_max: f64,
    /// Newton iterations per seed.
    pub max_iter: usize,
    /// Residual at which Newton stops, in m, rad and m/s.
    pub tolerance: f64,
}

impl Default for InverseOptions {
    fn default() -> Self {
        InverseOptions {
            theta_seeds: 12,
            speed_seeds: 12,
            speed_search_factor: 3.0,
            max_turns: 2,
            flight_time_max: 3.0,
            max_iter: 30,
            tolerance: 1e-10,
        }
    }
}

/// One release state that reaches the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReleaseSolution {
    /// u = (θ_t, θ̇_t, l_t, t_f).
    pub u: FlightParams,
    /// k: the part turns φ + 2πk − θ_t in flight.
    pub turns: i32,
    /// |g(u) − z_d|∞ at the solution.
    pub residual: f64,
}

/// Why no admissible release state reaches a goal.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReachError {
    /// A goal coordinate is NaN or infinite.
    #[error("goal {field} is not a finite number")]
    NonFiniteGoal { field: &'static str },
    /// The nearest solution needs the part farther out than the plate allows.
    #[error("the goal needs a throwing radius of {needed:.3} m, beyond the arm's {max:.3} m")]
    RadiusBeyondArm { needed: f64, max: f64 },
    /// The nearest solution needs the part closer to the pivot than the plate allows.
    #[error("the goal needs a throwing radius of {needed:.3} m, inside the smallest {min:.3} m")]
    RadiusInsideHub { needed: f64, min: f64 },
    /// The nearest solution needs a release speed beyond θ̇_max.
    #[error("the goal needs a release speed of {needed:.2} rad/s, beyond θ̇_max = {max:.2} rad/s")]
    SpeedBeyondLimit { needed: f64, max: f64 },
    /// The nearest solution needs a release angle outside the joint's range.
    #[error("the goal needs a release angle of {needed:.3} rad, outside [{min:.3}, {max:.3}] rad")]
    AngleBeyondLimit { needed: f64, min: f64, max: f64 },
    /// No ballistic flight from the arm reaches it at all.
    #[error("no release from the arm at any speed or radius reaches this goal")]
    NoFlight,
}

impl ReachError {
    /// A stable machine-readable name.
    pub fn kind(&self) -> &'static str {
        match self {
            ReachError::NonFiniteGoal { .. } => "non_finite_goal",
            ReachError::RadiusBeyondArm { .. } => "radius_beyond_arm",
            ReachError::RadiusInsideHub { .. } => "radius_inside_hub",
            ReachError::SpeedBeyondLimit { .. } => "speed_beyond_limit",
            ReachError::AngleBeyondLimit { .. } => "angle_beyond_limit",
            ReachError::NoFlight => "no_flight",
        }
    }
}

/// Every admissible release state reaching `goal` under `model`, sorted by release speed,
/// or the limit that stops the nearest one. Admissible: the part sits on the plate
/// (radius within [`Cell::radius_min`], [`Cell::radius_max`]), θ_min < θ_t < θ_max,
/// 0 < θ̇_t < θ̇_max, t_f > 0.
pub fn release_states(
    model: &dyn FlightModel,
    cell: &Cell,
    goal: &Goal,
    opts: &InverseOptions,
) -> Result<Vec<ReleaseSolution>, ReachError> {
    for (field, v) in [("x", goal.x), ("y", goal.y), ("phi", goal.phi), ("y_dot", goal.y_dot)] {
        if !v.is_finite() {
            return Err(ReachError::NonFiniteGoal { field });
        }
    }
    let all = solve_all(model, cell, goal, opts);
    let (admissible, others): (Vec<_>, Vec<_>) = all.into_iter().partition(|s| violation(cell, &s.u).is_none());
    if !admissible.is_empty() {
        return Ok(admissible);
    }
    // Diagnose from the solution that misses the limits by the least.
    others
        .iter()
        .filter_map(|s| violation(cell, &s.u))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, e)| Err(e))
        .unwrap_or(Err(ReachError::NoFlight))
}

/// The largest relative excess of any limit, with the error naming it; `None` if admissible.
fn violation(cell: &Cell, u: &FlightParams) -> Option<(f64, ReachError)> {
    let a = &cell.arm;
    let (r_min, r_max) = (cell.radius_min(), cell.radius_max());
    let mut worst: Option<(f64, ReachError)> = None;
    let mut consider = |excess: f64, e: ReachError| {
        if excess > 0.0 && worst.as_ref().is_none_or(|w| excess > w.0) {
            worst = Some((excess, e));
        }
    };
    consider(
        (u.radius - r_max) / r_max,
        ReachError::RadiusBeyondArm {
            needed: u.radius,
            max: r_max,
        },
    );
    consider(
        (r_min - u.radius) / r_max,
        ReachError::RadiusInsideHub {
            needed: u.radius,
            min: r_min,
        },
    );
    consider(
        (u.theta_dot - a.theta_dot_max) / a.theta_dot_max,
        ReachError::SpeedBeyondLimit {
            needed: u.theta_dot,
            max: a.theta_dot_max,
        },
    );
    let angle = ReachError::AngleBeyondLimit {
        needed: u.theta,
        min: a.theta_min,
        max: a.theta_max,
    };
    consider((u.theta - a.theta_max).max(a.theta_min - u.theta) / FRAC_PI_2, angle);
    worst
}

/// All distinct solutions, admissible or not, with θ_t strictly inside (−π/2, π/2), θ̇_t > 0.
fn solve_all(model: &dyn FlightModel, cell: &Cell, goal: &Goal, opts: &InverseOptions) -> Vec<ReleaseSolution> {
    let (d, g) = (cell.part.d, cell.gravity);
    let speed_max = opts.speed_search_factor * cell.arm.theta_dot_max;
    let mut found: Vec<ReleaseSolution> = Vec::new();
    for turns in -opts.max_turns..=opts.max_turns {
        let target = Vector4::new(goal.x, goal.y, goal.phi + TAU * turns as f64, goal.y_dot);
        for i in 0..opts.theta_seeds {
            let theta = -FRAC_PI_2 + std::f64::consts::PI * (i as f64 + 0.5) / opts.theta_seeds as f64;
            let (s, c) = theta.sin_cos();
            for j in 0..opts.speed_seeds {
                let theta_dot = speed_max * (j as f64 + 0.5) / opts.speed_seeds as f64;
                // φ = θ_t + θ̇_t t_f and ẏ = θ̇_t (r cθ − d sθ) − g t_f of the ideal flight.
                let flight_time = (target[2] - theta) / theta_dot;
                if !(flight_time > 1e-3 && flight_time < opts.flight_time_max) {
                    continue;
                }
                let radius = ((goal.y_dot + g * flight_time) / theta_dot + d * s) / c;
                if !(radius > 0.0 && radius < 10.0 * cell.arm.reach) {
                    continue;
                }
                let seed = FlightParams {
                    theta,
                    theta_dot,
                    radius,
                    flight_time,
                };
                if let Some(sol) = newton(model, seed, &target, opts) {
                    let duplicate = found.iter().any(|f| (f.u.to_vector() - sol.to_vector()).amax() < 1e-7);
                    if !duplicate {
                        let residual = (model.predict(&sol).z - target).amax();
                        found.push(ReleaseSolution {
                            u: sol,
                            turns,
                            residual,
                        });
                    }
                }
            }
        }
    }
    found.sort_by(|a, b| {
        a.u.theta_dot
            .total_cmp(&b.u.theta_dot)
            .then(a.u.theta.total_cmp(&b.u.theta))
    });
    found
}

/// Damped Newton on g(u) = target; `None` unless it converges to a physical state.
fn newton(
    model: &dyn FlightModel,
    seed: FlightParams,
    target: &Vector4<f64>,
    opts: &InverseOptions,
) -> Option<FlightParams> {
    let physical = |u: &Vector4<f64>| u[0].abs() < FRAC_PI_2 && u[1] > 0.0 && u[2] > 0.0 && u[3] > 0.0;
    let mut u = seed.to_vector();
    let mut p = model.predict(&seed);
    let mut res = p.z - target;
    for _ in 0..opts.max_iter {
        if res.amax() < opts.tolerance {
            return Some(FlightParams::from_vector(&u));
        }
        let step = p.dz_du.lu().solve(&res)?;
        let mut alpha = 1.0;
        loop {
            let trial = u - alpha * step;
            if physical(&trial) {
                let pt = model.predict(&FlightParams::from_vector(&trial));
                let rt = pt.z - target;
                if rt.norm() < res.norm() {
                    u = trial;
                    p = pt;
                    res = rt;
                    break;
                }
            }
            alpha *= 0.5;
            if alpha < 1e-4 {
                return None;
            }
        }
    }
    (res.amax() < opts.tolerance).then(|| FlightParams::from_vector(&u))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::IdealFlight;
    use proptest::prelude::*;

    fn paper() -> (Cell, IdealFlight) {
        let c = Cell::paper();
        let m = IdealFlight::new(&c);
        (c, m)
    }

    #[test]
    fn paper_goal_has_a_release_near_the_papers() {
        let (c, m) = paper();
        let goal = Goal {
            x: 0.0,
            y: 0.4,
            phi: 150f64.to_radians(),
            y_dot: 0.0,
        };
        let sols = release_states(&m, &c, &goal, &InverseOptions::default()).unwrap();
        let best = sols
            .iter()
            .min_by(|a, b| (a.u.theta_dot - 9.28).abs().total_cmp(&(b.u.theta_dot - 9.28).abs()))
            .unwrap();
        assert!((best.u.theta - 0.36).abs() < 0.02, "{:?}", best.u);
        assert!((best.u.theta_dot - 9.32).abs() < 0.05, "{:?}", best.u);
        assert!(best.residual < 1e-9);
    }

    #[test]
    fn too_high_goal_names_speed_or_radius() {
        let (c, m) = paper();
        // A 3 m high apex needs v_y ≈ 7.7 m/s: beyond 4π rad/s × 0.28 m = 3.5 m/s.
        let goal = Goal {
            x: 0.0,
            y: 3.0,
            phi: 1.0,
            y_dot: 0.0,
        };
        match release_states(&m, &c, &goal, &InverseOptions::default()) {
            Err(ReachError::SpeedBeyondLimit { needed, max }) => assert!(needed > max),
            Err(ReachError::RadiusBeyondArm { needed, max }) => assert!(needed > max),
            other => panic!("expected the speed or the radius limit, got {other:?}"),
        }
    }

    #[test]
    fn goal_beyond_the_plate_names_a_limit() {
        let (c, m) = paper();
        let goal = Goal {
            x: 2.0,
            y: 0.0,
            phi: 0.3,
            y_dot: -1.0,
        };
        let e = release_states(&m, &c, &goal, &InverseOptions::default()).unwrap_err();
        assert_ne!(e.kind(), "no_flight", "{e}");
        assert!(!e.to_string().is_empty());
    }

    #[test]
    fn nan_goal_is_rejected() {
        let (c, m) = paper();
        let goal = Goal {
            x: 0.0,
            y: f64::NAN,
            phi: 1.0,
            y_dot: 0.0,
        };
        assert_eq!(
            release_states(&m, &c, &goal, &InverseOptions::default()),
            Err(ReachError::NonFiniteGoal { field: "y" })
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// g(g⁻¹(z)) = z: goals made from admissible releases are solved, and the solver's
        /// release states all reproduce the goal.
        #[test]
        fn round_trip(theta in -1.2f64..1.2, theta_dot in 2.0f64..12.0, radius in 0.05f64..0.27, t in 0.05f64..0.6) {
            let (c, m) = paper();
            let u = FlightParams { theta, theta_dot, radius, flight_time: t };
            let z = m.predict(&u).z;
            let goal = Goal::from_vector(&z);
            let sols = release_states(&m, &c, &goal, &InverseOptions::default()).unwrap();
            for s in &sols {
                let zs = m.predict(&s.u).z;
                prop_assert!((zs[0] - z[0]).abs() < 1e-8 && (zs[1] - z[1]).abs() < 1e-8 && (zs[3] - z[3]).abs() < 1e-8);
                let dphi = (zs[2] - z[2]) / TAU;
                prop_assert!((dphi - dphi.round()).abs() < 1e-8);
            }
            prop_assert!(sols.iter().any(|s| (s.u.to_vector() - u.to_vector()).amax() < 1e-6),
                "the generating release {u:?} is not among {sols:?}");
        }
    }
}
