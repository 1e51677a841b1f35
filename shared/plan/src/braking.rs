//! The braking after release.
//!
//! The paper leaves the arm's motion after t_t unplanned, yet the part only separates if the
//! arm decelerates hard enough that N of eq (1) turns negative at once:
//! m r θ̈ − m d θ̇_t² + m g cθ_t < 0. The plan brakes at a constant deceleration a_b from t_t
//! until the arm is at rest, at θ_t + θ̇_t²/(2 a_b) (kept inside θ_max − Δθ by the NLP).
//!
//! Under the release model a_b shapes the release itself (harder braking shortens the
//! stopper's drag), so a plan may brake at any of a few decelerations up to the torque limit
//! ([`candidates`]) and takes the first whose release reaches the goal.

use serde::Serialize;
use throwcell_model::grasp::{self, hardest_braking};
use throwcell_model::Cell;

/// The braking phase of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Braking {
    /// a_b, rad/s² (the arm's θ̈ is −a_b).
    pub deceleration: f64,
    /// From release to rest, s.
    pub duration: f64,
    /// θ at rest, rad.
    pub stop_angle: f64,
    /// Largest |τ| of the bare arm while braking, N·m.
    pub peak_torque: f64,
    /// N just after release with θ̈ = −a_b, N: negative, so the part separates at t_t.
    pub separation_force: f64,
}

/// The decelerations a plan may brake at, in the order they are tried: `preferred` first,
/// then `steps` values from the hardest within `fraction` of τ_max down to `softest`.
pub fn candidates(cell: &Cell, preferred: f64, softest: f64, fraction: f64, steps: usize) -> Vec<f64> {
    let hardest = hardest_braking(cell, fraction);
    let mut v = vec![preferred];
    for k in 0..steps {
        let b = if steps == 1 {
            hardest
        } else {
            hardest + (softest - hardest) * k as f64 / (steps - 1) as f64
        };
        if v.iter().all(|c| (c - b).abs() > 1e-9) {
            v.push(b);
        }
    }
    v
}

/// The braking phase from release state (θ_t, θ̇_t) with the part at `radius`.
pub fn braking(cell: &Cell, theta_t: f64, theta_dot_t: f64, radius: f64, deceleration: f64) -> Braking {
    let duration = theta_dot_t / deceleration;
    let stop_angle = theta_t + theta_dot_t * theta_dot_t / (2.0 * deceleration);
    let peak_torque = (0..=32)
        .map(|k| {
            let t = duration * k as f64 / 32.0;
            let th = theta_t + theta_dot_t * t - 0.5 * deceleration * t * t;
            grasp::arm_torque(cell, th, theta_dot_t - deceleration * t, -deceleration).abs()
        })
        .fold(0.0, f64::max);
    let separation_force = grasp::separation_force(cell, theta_t, theta_dot_t, -deceleration, radius);
    Braking {
        deceleration,
        duration,
        stop_angle,
        peak_torque,
        separation_force,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_release_brakes_inside_the_limits() {
        let cell = Cell::paper();
        let b = braking(&cell, 0.36, 9.32, 0.278, 250.0);
        assert!(b.separation_force < 0.0);
        assert!((b.stop_angle - (0.36 + 9.32 * 9.32 / 500.0)).abs() < 1e-12);
        assert!(b.stop_angle < cell.arm.theta_max);
        assert!((b.peak_torque - 0.06 * 250.0).abs() < 1e-9);
    }
}
