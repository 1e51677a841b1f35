//! Random initial guesses for the multi-start SQP.

use crate::bspline::BSpline;
use crate::margins::dense_margins;
use crate::problem::{Layout, MARGIN_SIGN};
use crate::settings::PlannerSettings;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use throwcell_model::{Cell, ReleaseSolution};

/// The generator of start `index`: the seed's ChaCha8 key, stream `index`. It depends only on
/// the seed and the index, never on which thread runs the start, so the planner's answer does
/// not depend on the thread count; distinct streams of one key are independent sequences.
pub fn rng_for(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

/// Fraction of the guess's knot slack its margins start at.
const MARGIN_FRACTION: f64 = 1.0;

/// Amplitude of the random acceleration added to a guess, rad/s².
pub const WIGGLE: f64 = 20.0;

/// A physical initial point, random around the motion of constant acceleration from rest that
/// reaches the branch's release state: Δt uniform in [0.7, 1] Δt_max, θ_0 within ±0.15 rad of
/// θ_t − θ̇_t t_t/2, a cubic through the boundary conditions, and noise on the inner control
/// points worth up to ±[`WIGGLE`] rad/s² of acceleration. Margins start at what the guess leaves at its knots.
pub fn initial_guess(
    layout: &Layout,
    cell: &Cell,
    settings: &PlannerSettings,
    branch: &ReleaseSolution,
    rng: &mut ChaCha8Rng,
) -> Vec<f64> {
    let n = layout.segments;
    let a = &cell.arm;
    let u = branch.u;
    let dt = settings.dt_max * rng.random_range(0.7..=1.0);
    let t_end = n as f64 * dt;
    let theta0 = (u.theta - 0.5 * u.theta_dot * t_end + rng.random_range(-0.15..=0.15))
        .clamp(a.theta_min + 0.05, a.theta_max - 0.05);
    // h(t) = θ_0 + c2 t² + c3 t³ with h(T) = θ_t, h'(T) = θ̇_t (c3 = 0: constant acceleration).
    let rise = u.theta - theta0;
    let c3 = (u.theta_dot * t_end - 2.0 * rise) / t_end.powi(3);
    let c2 = (3.0 * rise - u.theta_dot * t_end) / t_end.powi(2);
    let h = |t: f64| theta0 + c2 * t * t + c3 * t * t * t;
    let mut x = vec![0.0; layout.n_var()];
    for j in 0..layout.n_control() {
        let t = (j as f64 - 1.0) * dt;
        let wiggle = if (2..n).contains(&j) {
            WIGGLE * dt * dt * rng.random_range(-1.0..1.0)
        } else {
            0.0
        };
        x[layout.control(j)] = h(t) + wiggle;
    }
    x[layout.control(0)] = x[layout.control(2)];
    x[layout.dt()] = dt;
    // A zero margin would give the quadratic objective a zero gradient to start from.
    let at_knots = dense_margins(cell, &BSpline::new(&x[..layout.n_control()], dt), u.radius, 1).to_array();
    for k in 0..6 {
        x[layout.margin(k)] = MARGIN_FRACTION * MARGIN_SIGN[k] * (MARGIN_SIGN[k] * at_knots[k]).max(0.0);
    }
    if layout.max_min {
        x[layout.s()] = 0.0;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn each_start_has_its_own_reproducible_stream() {
        let draw = |seed, k| rng_for(seed, k).next_u64();
        assert_eq!(draw(7, 3), draw(7, 3));
        assert_ne!(draw(7, 3), draw(7, 4));
        assert_ne!(draw(7, 3), draw(8, 3));
        assert_eq!(rng_for(7, 3).get_stream(), 3);
    }
}
