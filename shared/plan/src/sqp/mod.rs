//! Sequential quadratic programming on clarabel QPs.
//!
//! Solves  min f(x)  s.t.  c_E(x) = 0,  c_I(x) ≤ 0,  lb ≤ x ≤ ub.
//! Each iteration solves the QP
//!   min_p  ∇fᵀp + ½ pᵀBp   s.t.  c_E + J_E p = 0,  c_I + J_I p ≤ 0,  lb ≤ x + p ≤ ub
//! with clarabel, on a working set of the inequalities near activity; where the
//! linearisation is inconsistent it solves the elastic form, every row relaxed by σ ≥ 0 at a
//! cost ρσ. It then takes a backtracking step on the ℓ1 merit f + μ‖c⁺‖₁ and updates B by
//! damped BFGS (Powell) on the variables that couple, which keeps B positive definite as a
//! convex QP needs — also where f is concave, as the margin objective of the throwing problem
//! is. A clarabel solver is reused, its data updated in place, while the working set stays.
//! A feasible point whose least-squares multipliers satisfy the KKT conditions ends the run
//! without the QP that would only confirm it.

mod kkt;
mod qp;

use nalgebra::{DMatrix, DVector};
use qp::QpBuilder;

/// A smooth nonlinear program with a fixed Jacobian sparsity.
pub trait Nlp {
    fn n_var(&self) -> usize;
    fn n_eq(&self) -> usize;
    fn n_ineq(&self) -> usize;
    /// Variable bounds; ±∞ where there is none.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    /// (row, column) of every Jacobian entry that may be non-zero; rows: equalities, then inequalities.
    fn pattern(&self) -> Vec<(usize, usize)>;
    /// f, ∇f, c = (c_E, c_I) and the Jacobian (dense, zero outside the pattern) at x.
    fn eval(&self, x: &[f64], out: &mut Eval);
    /// Diagonal of the first quasi-Newton matrix B (default: the identity). A good guess of the
    /// Lagrangian's curvature saves the iterations BFGS would spend learning it.
    fn initial_hessian(&self) -> Vec<f64> {
        vec![1.0; self.n_var()]
    }
    /// Variables that enter every constraint linearly and f separably (∂²L/∂x_j∂x_k = 0 for
    /// k ≠ j). B keeps its initial diagonal on them and no coupling, which makes the QPs sparser.
    fn separable(&self) -> Vec<bool> {
        vec![false; self.n_var()]
    }
}

/// One evaluation of an [`Nlp`].
#[derive(Debug, Clone)]
pub struct Eval {
    pub f: f64,
    pub grad: DVector<f64>,
    pub c: DVector<f64>,
    pub jac: DMatrix<f64>,
}

impl Eval {
    pub fn new(n_var: usize, n_con: usize) -> Self {
        Eval {
            f: 0.0,
            grad: DVector::zeros(n_var),
            c: DVector::zeros(n_con),
            jac: DMatrix::zeros(n_con, n_var),
        }
    }

    /// ‖c⁺‖₁: |c_E| plus the positive part of c_I.
    pub fn violation(&self, n_eq: usize) -> f64 {
        self.c
            .iter()
            .enumerate()
            .map(|(i, &c)| if i < n_eq { c.abs() } else { c.max(0.0) })
            .sum()
    }

    /// ‖c⁺‖∞.
    pub fn max_violation(&self, n_eq: usize) -> f64 {
        self.c
            .iter()
            .enumerate()
            .map(|(i, &c)| if i < n_eq { c.abs() } else { c.max(0.0) })
            .fold(0.0, f64::max)
    }
}

/// Settings of the SQP, with their defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpSettings {
    /// Iteration limit (default 60).
    pub max_iter: usize,
    /// Converged when the worst constraint violation is below `tol_feas` (default 1e-7,
    /// scaled units) and either the step's ∞-norm is below `tol_step` (default 1e-6) …
    pub tol_step: f64,
    pub tol_feas: f64,
    /// … or f changed by less than `tol_objective` × max(1, |f|) (default 1e-12), or — without
    /// another QP — least-squares multipliers on the constraints within `kkt_active` of their
    /// limits (default 1e-6) make ∇L vanish to `tol_kkt` relative to max(1, ‖∇f‖∞), all of
    /// the right sign (default 1e-6).
    pub tol_objective: f64,
    pub tol_kkt: f64,
    pub kkt_active: f64,
    /// Penalty ρ on the elastic variable (default 10, scaled units); raised while σ > 0.
    pub elastic_penalty: f64,
    /// Gap and feasibility tolerance of each clarabel QP (default 1e-8).
    pub qp_tolerance: f64,
    /// clarabel's iterative refinement of each linear solve (default on).
    pub qp_refinement: bool,
    /// A step may break the linearisation of an item outside the QP's working set by this much
    /// (scaled units) before the QP is solved again with it; the item joins the working set
    /// for the next iteration either way (default 0: never).
    pub working_set_slack: f64,
    /// Damped BFGS on the coupled variables (default on). Off, B keeps its first diagonal:
    /// cheaper QPs, and as fast a convergence where the solution is a vertex of the
    /// linearised constraints.
    pub quasi_newton: bool,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            max_iter: 60,
            tol_step: 1e-6,
            tol_feas: 1e-7,
            tol_objective: 1e-12,
            tol_kkt: 1e-6,
            kkt_active: 1e-6,
            elastic_penalty: 10.0,
            qp_tolerance: 1e-8,
            qp_refinement: true,
            working_set_slack: 0.0,
            quasi_newton: true,
        }
    }
}

/// How a run ended. A run that ends otherwise than `Converged` still returns its last point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SqpStatus {
    Converged,
    MaxIterations,
    /// No step along the QP's direction decreased the merit function.
    LineSearchFailed,
    /// clarabel could not solve a QP subproblem.
    QpFailed,
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct SqpResult {
    pub status: SqpStatus,
    pub x: Vec<f64>,
    pub f: f64,
    /// ‖c⁺‖∞ at x.
    pub max_violation: f64,
    pub iterations: usize,
    /// Total clarabel iterations over all subproblems.
    pub qp_iterations: u32,
}

/// Errors in setting up a run (outcomes of a run are an [`SqpStatus`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SqpError {
    #[error("initial point has {got} entries, the problem has {expected} variables")]
    WrongDimension { expected: usize, got: usize },
    #[error("initial point entry {0} is not finite")]
    NonFiniteStart(usize),
    #[error("clarabel rejected the QP: {0}")]
    QpSetup(String),
}

/// Runs SQP from `x0`.
#[allow(clippy::too_many_lines)] // a numerical kernel: the SQP iteration reads best as one loop
pub fn solve(nlp: &dyn Nlp, x0: &[f64], settings: &SqpSettings) -> Result<SqpResult, SqpError> {
    let n = nlp.n_var();
    if x0.len() != n {
        return Err(SqpError::WrongDimension {
            expected: n,
            got: x0.len(),
        });
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(SqpError::NonFiniteStart(i));
    }
    let (lb, ub) = nlp.bounds();
    let n_eq = nlp.n_eq();
    let n_con = n_eq + nlp.n_ineq();
    let mut x = DVector::from_iterator(n, x0.iter().enumerate().map(|(i, &v)| v.clamp(lb[i], ub[i])));
    let mut ev = Eval::new(n, n_con);
    nlp.eval(x.as_slice(), &mut ev);
    let mut trial = Eval::new(n, n_con);
    let mut qp = QpBuilder::new(nlp, &lb, &ub, settings);
    let mut hess = DMatrix::<f64>::from_diagonal(&DVector::from_vec(nlp.initial_hessian()));
    let coupled: Vec<usize> = if settings.quasi_newton {
        nlp.separable()
            .iter()
            .enumerate()
            .filter(|(_, &sep)| !sep)
            .map(|(j, _)| j)
            .collect()
    } else {
        Vec::new()
    };
    let mut mu = 1.0_f64;
    let mut rho = settings.elastic_penalty;
    let mut qp_iterations = 0;
    let mut status = SqpStatus::MaxIterations;
    let mut iterations = 0;

    while iterations < settings.max_iter {
        if ev.max_violation(n_eq) < settings.tol_feas {
            let k = kkt::measure(&ev, x.as_slice(), &lb, &ub, n_eq, settings.kkt_active);
            if k.holds(settings.tol_kkt) {
                status = SqpStatus::Converged;
                break;
            }
        }
        iterations += 1;
        let Some(step) = qp.solve(&ev, &hess, x.as_slice(), rho)? else {
            status = SqpStatus::QpFailed;
            break;
        };
        qp_iterations += step.iterations;
        let p = &step.p;
        let lambda = &step.lambda;
        let violation = ev.violation(n_eq);
        let feasible = ev.max_violation(n_eq) < settings.tol_feas;
        if feasible && p.amax() < settings.tol_step {
            status = SqpStatus::Converged;
            break;
        }
        if step.sigma > settings.tol_feas {
            rho = (rho * 10.0).min(1e8);
        }
        mu = mu.max(1.5 * lambda.amax());
        let merit = ev.f + mu * violation;
        let slope = ev.grad.dot(p) - mu * violation;
        // Backtracking line search on the ℓ1 merit function.
        let mut alpha = 1.0;
        let accepted = loop {
            let xt = &x + alpha * p;
            nlp.eval(xt.as_slice(), &mut trial);
            let mt = trial.f + mu * trial.violation(n_eq);
            if mt.is_finite() && mt <= merit + 1e-4 * alpha * slope.min(0.0) {
                break Some(xt);
            }
            alpha *= 0.5;
            if alpha < 1e-8 {
                break None;
            }
        };
        let Some(x_new) = accepted else {
            // Near a solution the QP's own tolerance or rounding can defeat the merit test; a
            // feasible point whose step is tiny or promises almost nothing is converged.
            let settled =
                p.amax() < 100.0 * settings.tol_step || -slope < 10.0 * settings.tol_objective * ev.f.abs().max(1.0);
            status = if feasible && settled {
                SqpStatus::Converged
            } else {
                SqpStatus::LineSearchFailed
            };
            break;
        };
        // Damped BFGS on the Lagrangian ∇L = ∇f + Jᵀλ.
        let s = &x_new - &x;
        let y = (&trial.grad + trial.jac.tr_mul(lambda)) - (&ev.grad + ev.jac.tr_mul(lambda));
        bfgs_update(&mut hess, &s, &y, &coupled);
        let f_change = (trial.f - ev.f).abs();
        x = x_new;
        std::mem::swap(&mut ev, &mut trial);
        let feasible = ev.max_violation(n_eq) < settings.tol_feas;
        if feasible && (alpha * p.amax() < settings.tol_step || f_change < settings.tol_objective * ev.f.abs().max(1.0))
        {
            status = SqpStatus::Converged;
            break;
        }
    }
    Ok(SqpResult {
        status,
        f: ev.f,
        max_violation: ev.max_violation(n_eq),
        x: x.as_slice().to_vec(),
        iterations,
        qp_iterations,
    })
}

/// Powell-damped BFGS update of the block of `b` on the variables `idx`; keeps it symmetric
/// positive definite.
fn bfgs_update(full: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>, idx: &[usize]) {
    let mut b = full.select_rows(idx).select_columns(idx);
    let s = s.select_rows(idx);
    let y = y.select_rows(idx);
    bfgs_update_block(&mut b, &s, &y);
    for (bi, &i) in idx.iter().enumerate() {
        for (bj, &j) in idx.iter().enumerate() {
            full[(i, j)] = b[(bi, bj)];
        }
    }
}

fn bfgs_update_block(b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) {
    let bs = &*b * s;
    let sbs = s.dot(&bs);
    if sbs <= 1e-16 {
        return;
    }
    let sy = s.dot(y);
    let r: DVector<f64> = if sy >= 0.2 * sbs {
        y.clone()
    } else {
        let theta = 0.8 * sbs / (sbs - sy);
        theta * y + (1.0 - theta) * &bs
    };
    let sr = s.dot(&r);
    if sr <= 1e-16 {
        return;
    }
    b.ger(1.0 / sr, &r, &r, 1.0);
    b.ger(-1.0 / sbs, &bs, &bs, 1.0);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hock–Schittkowski 71: min x1 x4 (x1+x2+x3) + x3, x1x2x3x4 ≥ 25, Σx² = 40, 1 ≤ x ≤ 5.
    /// Reference optimum f* = 17.0140173 at (1, 4.7429994, 3.8211503, 1.3794082).
    struct Hs71;

    impl Nlp for Hs71 {
        fn n_var(&self) -> usize {
            4
        }
        fn n_eq(&self) -> usize {
            1
        }
        fn n_ineq(&self) -> usize {
            1
        }
        fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
            (vec![1.0; 4], vec![5.0; 4])
        }
        fn pattern(&self) -> Vec<(usize, usize)> {
            (0..2).flat_map(|r| (0..4).map(move |c| (r, c))).collect()
        }
        fn eval(&self, x: &[f64], out: &mut Eval) {
            let (a, b, c, d) = (x[0], x[1], x[2], x[3]);
            out.f = a * d * (a + b + c) + c;
            out.grad = DVector::from_vec(vec![d * (2.0 * a + b + c), a * d, a * d + 1.0, a * (a + b + c)]);
            out.c[0] = a * a + b * b + c * c + d * d - 40.0;
            out.c[1] = 25.0 - a * b * c * d;
            for (j, xj) in x.iter().enumerate() {
                out.jac[(0, j)] = 2.0 * xj;
            }
            out.jac[(1, 0)] = -b * c * d;
            out.jac[(1, 1)] = -a * c * d;
            out.jac[(1, 2)] = -a * b * d;
            out.jac[(1, 3)] = -a * b * c;
        }
    }

    #[test]
    fn solves_hock_schittkowski_71() {
        let r = solve(
            &Hs71,
            &[1.0, 5.0, 5.0, 1.0],
            &SqpSettings {
                max_iter: 100,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(r.status, SqpStatus::Converged, "{r:?}");
        assert!((r.f - 17.0140173).abs() < 1e-5, "f = {}", r.f);
        assert!((r.x[1] - 4.7429994).abs() < 1e-4);
        assert!(r.max_violation < 1e-6);
    }

    #[test]
    fn rejects_a_bad_start() {
        assert!(matches!(
            solve(&Hs71, &[1.0, 2.0], &SqpSettings::default()),
            Err(SqpError::WrongDimension { .. })
        ));
        assert!(matches!(
            solve(&Hs71, &[1.0, f64::NAN, 1.0, 1.0], &SqpSettings::default()),
            Err(SqpError::NonFiniteStart(1))
        ));
    }
}
