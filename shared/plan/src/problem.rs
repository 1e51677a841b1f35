//! The throwing NLP (22)–(25) in scaled variables, as an [`Nlp`] for the SQP.
//!
//! Variables: control points θ̂_{−1} … θ̂_{n+1}, Δt, the margins d (21), and — for the max-min
//! objective — the smallest normalised margin s.
//! Equalities: θ̇(0) = 0 (25), written θ̂_1 = θ̂_{−1}; z_d = g(u) (23) with θ_t = θ(t_n),
//! θ̇_t = θ̇(t_n). For a fixed goal the four equations of (23) pin u to a release state u* of
//! the inverse (g is locally invertible there), so they are written u = u*: the radius l_t* and
//! the flight time t_f* are constants of the NLP, and θ(t_n) = θ_t*, θ̂_{n+1} − θ̂_{n−1} =
//! 2Δt θ̇_t* are linear rows. The planner solves all three equalities for three control points
//! ([`ThrowNlp::substitutions`], [`crate::substitute`]), so its SQP sees none.
//! Inequalities (24): (14)–(19) at the knots and at any intermediate points, and the braking
//! after release stopping the arm inside its angle limit with the angle margin:
//! θ_t + θ̇_t²/(2 a_b) ≤ θ_max − Δθ.
//! Every variable and constraint is divided by a natural scale so that all are of order one.

use crate::bspline::{basis, BSpline, SplinePoint};
use crate::settings::{Objective, PlannerSettings};
use crate::sqp::{Eval, Nlp};
use crate::substitute::Substitution;
use throwcell_model::{grasp, Cell, FlightParams};

/// Signs of the margins: ΔM_A ≤ 0, the rest ≥ 0.
pub const MARGIN_SIGN: [f64; 6] = [1.0, -1.0, 1.0, 1.0, 1.0, 1.0];

/// Weight ε of the sum of normalised margins in the max-min objective.
const MAX_MIN_TIE_BREAK: f64 = 0.01;

/// Equality rows: θ̇(0) = 0, θ_t = θ_t*, θ̇_t = θ̇_t*.
const N_EQ: usize = 3;

/// Rows per constraint point: N, M_A, M_B, θ low/high, θ̇ low/high, τ low/high.
const ROWS_PER_POINT: usize = 9;

/// Where each variable sits in the vector.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    pub segments: usize,
    pub max_min: bool,
}

impl Layout {
    pub fn control(&self, j: usize) -> usize {
        j
    }
    pub fn n_control(&self) -> usize {
        self.segments + 3
    }
    pub fn dt(&self) -> usize {
        self.segments + 3
    }
    pub fn margin(&self, k: usize) -> usize {
        self.segments + 4 + k
    }
    pub fn s(&self) -> usize {
        self.segments + 10
    }
    pub fn n_var(&self) -> usize {
        self.segments + 10 + usize::from(self.max_min)
    }
}

/// The NLP for one release state u* that reaches the goal (one branch of the inverse).
pub struct ThrowNlp<'a> {
    cell: &'a Cell,
    settings: &'a PlannerSettings,
    /// u*.
    release: FlightParams,
    pub layout: Layout,
    points: Vec<SplinePoint>,
    scale: Vec<f64>,
    /// Natural scale of each margin (also its normaliser for the max-min objective).
    margin_scale: [f64; 6],
    f_scale: f64,
}

impl<'a> ThrowNlp<'a> {
    pub fn new(cell: &'a Cell, settings: &'a PlannerSettings, release: FlightParams) -> Self {
        let layout = Layout {
            segments: settings.segments,
            max_min: settings.objective == Objective::MaxMinNormalized,
        };
        let n = settings.segments;
        let mut points = Vec::new();
        for i in 0..=n {
            points.push(SplinePoint::knot(i, n));
            if i < n {
                for q in 1..=settings.intermediate_points {
                    points.push(SplinePoint {
                        segment: i,
                        s: q as f64 / (settings.intermediate_points + 1) as f64,
                    });
                }
            }
        }
        let p = &cell.part;
        let a = &cell.arm;
        let weight = p.mass * cell.gravity;
        let margin_scale = [
            weight,
            weight * p.l_a.max(p.l_b),
            weight * p.l_a.max(p.l_b),
            0.5 * (a.theta_max - a.theta_min),
            a.theta_dot_max,
            a.tau_max,
        ];
        let mut scale = vec![1.0; layout.n_var()];
        scale[layout.dt()] = settings.dt_max;
        for k in 0..6 {
            scale[layout.margin(k)] = margin_scale[k];
        }
        let f_scale = 1.0
            / (0..6)
                .map(|k| settings.weights[k] * margin_scale[k] * margin_scale[k])
                .fold(1e-12, f64::max);
        ThrowNlp {
            cell,
            settings,
            release,
            layout,
            points,
            scale,
            margin_scale,
            f_scale,
        }
    }

    /// Physical values of a scaled vector.
    pub fn unscale(&self, xs: &[f64]) -> Vec<f64> {
        xs.iter().zip(&self.scale).map(|(a, b)| a * b).collect()
    }

    /// Scaled values of a physical vector.
    pub fn rescale(&self, x: &[f64]) -> Vec<f64> {
        x.iter().zip(&self.scale).map(|(a, b)| a / b).collect()
    }

    /// The three equalities solved for θ̂_{−1}, θ̂_{n−1} and θ̂_{n+1} (scaled variables):
    /// θ̂_{−1} = θ̂_1 (25); θ̂_{n∓1} = 3θ_t* − 2θ̂_n ∓ Δt θ̇_t* (23), from
    /// θ̂_{n−1} + 4θ̂_n + θ̂_{n+1} = 6θ_t* and θ̂_{n+1} − θ̂_{n−1} = 2Δt θ̇_t*.
    pub fn substitutions(&self) -> Vec<Substitution> {
        let l = self.layout;
        let n = l.segments;
        let u = &self.release;
        let speed = u.theta_dot * self.scale[l.dt()];
        let side = |var, sign: f64| Substitution {
            var,
            constant: 3.0 * u.theta,
            terms: vec![(l.control(n + 1), -2.0), (l.dt(), sign * speed)],
        };
        vec![
            Substitution {
                var: l.control(0),
                constant: 0.0,
                terms: vec![(l.control(2), 1.0)],
            },
            side(l.control(n), -1.0),
            side(l.control(n + 2), 1.0),
        ]
    }

    /// The objective in physical units, to be maximised: ½dᵀWd, or the smallest normalised margin.
    pub fn objective_value(&self, x: &[f64]) -> f64 {
        let l = self.layout;
        if l.max_min {
            x[l.s()]
        } else {
            0.5 * (0..6)
                .map(|k| self.settings.weights[k] * x[l.margin(k)].powi(2))
                .sum::<f64>()
        }
    }

    /// (θ_t, θ̇_t) of a physical vector.
    pub fn release_state(&self, x: &[f64]) -> (f64, f64) {
        let n = self.layout.segments;
        let sp = BSpline::new(&x[..n + 3], x[self.layout.dt()]);
        let (th, w, _) = sp.at(SplinePoint::knot(n, n));
        (th, w)
    }

    fn n_point_rows(&self) -> usize {
        self.points.len() * ROWS_PER_POINT
    }
}

impl Nlp for ThrowNlp<'_> {
    fn n_var(&self) -> usize {
        self.layout.n_var()
    }

    fn n_eq(&self) -> usize {
        N_EQ
    }

    fn n_ineq(&self) -> usize {
        self.n_point_rows() + 1 + if self.layout.max_min { 6 } else { 0 }
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let l = self.layout;
        let n = l.n_var();
        let (mut lb, mut ub) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
        lb[l.dt()] = self.settings.dt_min;
        ub[l.dt()] = self.settings.dt_max;
        for k in 0..6 {
            if MARGIN_SIGN[k] > 0.0 {
                lb[l.margin(k)] = 0.0;
            } else {
                ub[l.margin(k)] = 0.0;
            }
        }
        if l.max_min {
            lb[l.s()] = 0.0;
        }
        for j in 0..n {
            lb[j] /= self.scale[j];
            ub[j] /= self.scale[j];
        }
        (lb, ub)
    }

    /// The paper objective's curvature on the margins is −W (scaled); B starts with its
    /// magnitude there, so that margins with little weight move freely. The max-min objective
    /// is linear: B is small on its margins. Elsewhere B is small too, so that the first steps
    /// go far (the solution sits where constraints, not curvature, stop it).
    fn initial_hessian(&self) -> Vec<f64> {
        let mut h = vec![INITIAL_CURVATURE; self.n_var()];
        for k in 0..6 {
            let j = self.layout.margin(k);
            h[j] = if self.layout.max_min {
                MAX_MIN_CURVATURE
            } else {
                (self.settings.weights[k] * self.scale[j] * self.scale[j] * self.f_scale).clamp(1e-6, 1.0)
            };
        }
        if self.layout.max_min {
            h[self.layout.s()] = MAX_MIN_CURVATURE;
        }
        h
    }

    /// The margins and s enter the constraints linearly and the objective separably.
    fn separable(&self) -> Vec<bool> {
        let l = self.layout;
        let mut sep = vec![false; self.n_var()];
        for k in 0..6 {
            sep[l.margin(k)] = true;
        }
        if l.max_min {
            sep[l.s()] = true;
        }
        sep
    }

    fn pattern(&self) -> Vec<(usize, usize)> {
        let l = self.layout;
        let n = l.segments;
        let mut pat = vec![(0, l.control(0)), (0, l.control(2))];
        pat.extend((0..3).map(|j| (1, l.control(n + j))));
        pat.extend([(2, l.control(n)), (2, l.control(n + 2)), (2, l.dt())]);
        let release_cols = [l.control(n), l.control(n + 1), l.control(n + 2), l.dt()];
        let mut row = N_EQ;
        for p in &self.points {
            for &mk in &ROW_MARGIN {
                pat.extend((0..4).map(|j| (row, l.control(p.segment + j))));
                pat.push((row, l.dt()));
                pat.push((row, l.margin(mk)));
                row += 1;
            }
        }
        pat.extend(release_cols.iter().map(|&c| (row, c)));
        pat.push((row, l.margin(3)));
        row += 1;
        if l.max_min {
            for k in 0..6 {
                pat.push((row, l.s()));
                pat.push((row, l.margin(k)));
                row += 1;
            }
        }
        pat
    }

    fn eval(&self, xs: &[f64], out: &mut Eval) {
        let l = self.layout;
        let n = l.segments;
        let cell = self.cell;
        let arm = &cell.arm;
        let sc = &self.scale;
        let x = self.unscale(xs);
        let dt = x[l.dt()];
        let r = self.release.radius;
        let sp = BSpline::new(&x[..n + 3], dt);
        out.jac.fill(0.0);
        out.grad.fill(0.0);

        // Objective, minimised: −½ dᵀWd (22) or −s.
        if l.max_min {
            // −(s + ε Σ normalised margins): the sum breaks the tie among the many optima
            // where one margin fixed by the goal (Δθ̇ at release) is the smallest.
            out.f = -xs[l.s()];
            out.grad[l.s()] = -1.0;
            for k in 0..6 {
                out.f -= MAX_MIN_TIE_BREAK * MARGIN_SIGN[k] * xs[l.margin(k)];
                out.grad[l.margin(k)] = -MAX_MIN_TIE_BREAK * MARGIN_SIGN[k];
            }
        } else {
            out.f = -self.objective_value(&x) * self.f_scale;
            for k in 0..6 {
                let j = l.margin(k);
                out.grad[j] = -self.settings.weights[k] * x[j] * sc[j] * self.f_scale;
            }
        }

        // (25): θ̇(0) = 0 ⇔ θ̂_1 = θ̂_{−1}.
        out.c[0] = xs[l.control(2)] - xs[l.control(0)];
        out.jac[(0, l.control(2))] = 1.0;
        out.jac[(0, l.control(0))] = -1.0;

        // (23) as u = u*. θ_t = (θ̂_{n−1} + 4θ̂_n + θ̂_{n+1})/6, θ̇_t = (θ̂_{n+1} − θ̂_{n−1})/(2Δt):
        // the speed row is written (θ̂_{n+1} − θ̂_{n−1} − 2Δt θ̇_t*)/(2Δt_max), linear in x.
        let (theta_t, theta_dot_t) = self.release_state(&x);
        let u = &self.release;
        let d_theta = [1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0];
        out.c[1] = theta_t - u.theta;
        for j in 0..3 {
            out.jac[(1, l.control(n + j))] = d_theta[j] * sc[l.control(n + j)];
        }
        let speed_scale = 2.0 * self.settings.dt_max;
        out.c[2] = (x[l.control(n + 2)] - x[l.control(n)] - 2.0 * dt * u.theta_dot) / speed_scale;
        out.jac[(2, l.control(n + 2))] = sc[l.control(n + 2)] / speed_scale;
        out.jac[(2, l.control(n))] = -sc[l.control(n)] / speed_scale;
        out.jac[(2, l.dt())] = -2.0 * u.theta_dot * sc[l.dt()] / speed_scale;
        let d_theta_dot = [-0.5 / dt, 0.0, 0.5 / dt];

        // (14)–(19) at every constraint point.
        let m = &x[l.margin(0)..l.margin(0) + 6];
        let mut row = N_EQ;
        for p in &self.points {
            let (th, w, acc) = sp.at(*p);
            let b = basis(p.s);
            let (loads, lj) = grasp::loads_with_jacobian(cell, th, w, acc, r);
            // Each row: sign·Q + Δ_k + constant, Q one of N, M_A, M_B, θ, θ̇, τ.
            let rows: [(f64, f64, [f64; 4], f64); ROWS_PER_POINT] = [
                (-1.0, loads.n, lj[0], 0.0),
                (1.0, loads.m_a, lj[1], 0.0),
                (-1.0, loads.m_b, lj[2], 0.0),
                (-1.0, th, [1.0, 0.0, 0.0, 0.0], arm.theta_min),
                (1.0, th, [1.0, 0.0, 0.0, 0.0], -arm.theta_max),
                (-1.0, w, [0.0, 1.0, 0.0, 0.0], -arm.theta_dot_max),
                (1.0, w, [0.0, 1.0, 0.0, 0.0], -arm.theta_dot_max),
                (-1.0, loads.tau, lj[3], -arm.tau_max),
                (1.0, loads.tau, lj[3], -arm.tau_max),
            ];
            for (k, &(sign, q, gq, constant)) in rows.iter().enumerate() {
                let mk = ROW_MARGIN[k];
                // M_A ≤ ΔM_A enters with −ΔM_A; every other margin with +Δ.
                let coef = if mk == 1 { -1.0 } else { 1.0 };
                let rs = self.margin_scale[mk];
                out.c[row] = (sign * q + coef * m[mk] + constant) / rs;
                for (j, ((b0, b1), b2)) in b[0].iter().zip(&b[1]).zip(&b[2]).enumerate() {
                    let col = l.control(p.segment + j);
                    let dq = gq[0] * b0 + gq[1] * b1 / dt + gq[2] * b2 / (dt * dt);
                    out.jac[(row, col)] = sign * dq * sc[col] / rs;
                }
                let dq_ddt = gq[1] * (-w / dt) + gq[2] * (-2.0 * acc / dt);
                out.jac[(row, l.dt())] = sign * dq_ddt * sc[l.dt()] / rs;
                out.jac[(row, l.margin(mk))] = coef * sc[l.margin(mk)] / rs;
                row += 1;
            }
        }

        // Braking after release stops the arm inside its angle limit.
        let a_b = self.settings.braking_deceleration;
        out.c[row] = theta_t + theta_dot_t * theta_dot_t / (2.0 * a_b) - arm.theta_max + m[3];
        let ds = theta_dot_t / a_b;
        for j in 0..3 {
            let col = l.control(n + j);
            out.jac[(row, col)] = (d_theta[j] + ds * d_theta_dot[j]) * sc[col];
        }
        out.jac[(row, l.dt())] = ds * (-theta_dot_t / dt) * sc[l.dt()];
        out.jac[(row, l.margin(3))] = sc[l.margin(3)];
        row += 1;

        // Max-min objective: s ≤ each normalised margin.
        if l.max_min {
            for k in 0..6 {
                out.c[row] = xs[l.s()] - MARGIN_SIGN[k] * xs[l.margin(k)];
                out.jac[(row, l.s())] = 1.0;
                out.jac[(row, l.margin(k))] = -MARGIN_SIGN[k];
                row += 1;
            }
        }
    }
}

/// First quasi-Newton curvature of the trajectory variables (scaled units).
const INITIAL_CURVATURE: f64 = 0.01;

/// Quasi-Newton curvature of the margins and s under the linear max-min objective.
const MAX_MIN_CURVATURE: f64 = 0.001;

/// The margin each point row uses.
const ROW_MARGIN: [usize; ROWS_PER_POINT] = [0, 1, 2, 3, 3, 4, 4, 5, 5];

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic Jacobian and gradient of the whole NLP against central differences.
    #[test]
    fn jacobian_matches_finite_differences() {
        let cell = Cell::paper();
        for objective in [Objective::PaperQuadratic, Objective::MaxMinNormalized] {
            let settings = PlannerSettings {
                intermediate_points: 1,
                objective,
                ..Default::default()
            };
            let release = FlightParams {
                theta: 0.35,
                theta_dot: 9.3,
                radius: 0.22,
                flight_time: 0.25,
            };
            let nlp = ThrowNlp::new(&cell, &settings, release);
            let n = nlp.n_var();
            let xs: Vec<f64> = (0..n)
                .map(|j| 0.3 + 0.05 * ((j * 7 % 11) as f64) - 0.2 * ((j % 3) as f64))
                .collect();
            let m = nlp.n_eq() + nlp.n_ineq();
            let mut ev = Eval::new(n, m);
            nlp.eval(&xs, &mut ev);
            let pattern = nlp.pattern();
            for j in 0..n {
                let h = 1e-6;
                let (mut xp, mut xm) = (xs.clone(), xs.clone());
                xp[j] += h;
                xm[j] -= h;
                let (mut ep, mut em) = (Eval::new(n, m), Eval::new(n, m));
                nlp.eval(&xp, &mut ep);
                nlp.eval(&xm, &mut em);
                let gfd = (ep.f - em.f) / (2.0 * h);
                assert!(
                    (ev.grad[j] - gfd).abs() < 1e-6 * (1.0 + gfd.abs()),
                    "grad {j}: {} vs {gfd}",
                    ev.grad[j]
                );
                for i in 0..m {
                    let fd = (ep.c[i] - em.c[i]) / (2.0 * h);
                    let an = ev.jac[(i, j)];
                    assert!((an - fd).abs() < 1e-5 * (1.0 + fd.abs()), "jac ({i},{j}): {an} vs {fd}");
                    if fd.abs() > 1e-9 {
                        assert!(pattern.contains(&(i, j)), "({i},{j}) missing from the pattern");
                    }
                }
            }
        }
    }
}
