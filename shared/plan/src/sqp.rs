//! Sequential quadratic programming on clarabel QPs.
//!
//! Solves  min f(x)  s.t.  c_E(x) = 0,  c_I(x) ≤ 0,  lb ≤ x ≤ ub.
//! Each iteration solves the QP
//!   min_p,σ  ∇fᵀp + ½ pᵀBp + ρσ   s.t.  |c_E + J_E p| ≤ σ,  c_I + J_I p ≤ σ,  lb ≤ x + p ≤ ub,  σ ≥ 0
//! with clarabel (the elastic σ keeps it feasible when the linearisation is not), takes a
//! backtracking step on the ℓ1 merit f + μ‖c⁺‖₁ and updates B by damped BFGS (Powell), which
//! keeps B positive definite as a convex QP needs — also where f is concave, as the margin
//! objective of the throwing problem is. The clarabel solver is set up once per run and its
//! data updated in place, so the symbolic factorisation is done once.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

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
    /// … or f changed by less than `tol_objective` × max(1, |f|) (default 1e-12).
    pub tol_objective: f64,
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

struct QpStep {
    p: DVector<f64>,
    /// The elastic relaxation used (0 when the linearisation was consistent).
    sigma: f64,
    /// Multipliers of (c_E, c_I), signed so that ∇L = ∇f + Jᵀλ; zero off the working set.
    lambda: DVector<f64>,
    iterations: u32,
}

/// A linearised inequality that may enter the QP: a constraint row or a variable bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Item {
    Row(usize),
    Upper(usize),
    Lower(usize),
}

/// The QP subproblem in clarabel's form  min ½vᵀPv + qᵀv  s.t.  Av + s = b, s ∈ K.
///
/// Only a working set of the inequalities and bounds enters it: those within `screen` of being
/// active (scaled units), kept until they are three times as far. Items left out whose
/// linearisation the step would break are added and the QP solved again, so the step honours
/// every linearised constraint. The QP is first solved as it is (equalities exact); only if
/// clarabel finds it infeasible is it solved in elastic form with σ ≥ 0 relaxing every row
/// and ρσ added to the objective.
struct QpBuilder {
    n: usize,
    n_eq: usize,
    n_con: usize,
    /// Jacobian pattern by row.
    row_cols: Vec<Vec<usize>>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    settings: DefaultSettings<f64>,
    screen: f64,
    /// Predicted violations of items outside the working set accepted without a new solve.
    slack: f64,
    /// Every item that may enter, and whether it is in the working set now.
    items: Vec<Item>,
    sticky: Vec<bool>,
    /// Variables with a diagonal block in B (see [`Nlp::separable`]).
    separable: Vec<bool>,
    /// The last solver and what it was built for (elastic?, working set): reused with its data
    /// updated in place while neither changes.
    cache: Option<(bool, Vec<Item>, DefaultSolver<f64>)>,
}

impl QpBuilder {
    fn new(nlp: &dyn Nlp, lb: &[f64], ub: &[f64], settings: &SqpSettings) -> Self {
        let n = nlp.n_var();
        let n_eq = nlp.n_eq();
        let n_con = n_eq + nlp.n_ineq();
        let mut row_cols = vec![Vec::new(); n_con];
        for (r, c) in nlp.pattern() {
            row_cols[r].push(c);
        }
        for cols in &mut row_cols {
            cols.sort_unstable();
            cols.dedup();
        }
        let mut items: Vec<Item> = (n_eq..n_con).map(Item::Row).collect();
        items.extend((0..n).filter(|&j| ub[j].is_finite()).map(Item::Upper));
        items.extend((0..n).filter(|&j| lb[j].is_finite()).map(Item::Lower));
        let qp = DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            equilibrate_enable: false,
            max_iter: 100,
            tol_gap_abs: settings.qp_tolerance,
            tol_gap_rel: settings.qp_tolerance,
            tol_feas: settings.qp_tolerance,
            iterative_refinement_enable: settings.qp_refinement,
            ..DefaultSettings::default()
        };
        QpBuilder {
            n,
            n_eq,
            n_con,
            row_cols,
            lb: lb.to_vec(),
            ub: ub.to_vec(),
            settings: qp,
            screen: 0.1,
            slack: settings.working_set_slack,
            // The first step from a guess is long: start with every item in the working set.
            sticky: vec![true; items.len()],
            items,
            separable: if settings.quasi_newton {
                nlp.separable()
            } else {
                vec![true; n]
            },
            cache: None,
        }
    }

    /// c of an item at x (≤ 0 where it holds).
    fn value(&self, item: Item, ev: &Eval, x: &[f64]) -> f64 {
        match item {
            Item::Row(r) => ev.c[r],
            Item::Upper(j) => x[j] - self.ub[j],
            Item::Lower(j) => self.lb[j] - x[j],
        }
    }

    /// The item's gradient, as (column, value).
    fn gradient(&self, item: Item, ev: &Eval) -> Vec<(usize, f64)> {
        match item {
            Item::Row(r) => self.row_cols[r].iter().map(|&c| (c, ev.jac[(r, c)])).collect(),
            Item::Upper(j) => vec![(j, 1.0)],
            Item::Lower(j) => vec![(j, -1.0)],
        }
    }

    fn solve(&mut self, ev: &Eval, hess: &DMatrix<f64>, x: &[f64], rho: f64) -> Result<Option<QpStep>, SqpError> {
        for k in 0..self.items.len() {
            let c = self.value(self.items[k], ev, x);
            self.sticky[k] = c >= -self.screen || (self.sticky[k] && c >= -3.0 * self.screen);
        }
        let mut iterations = 0;
        let mut elastic = false;
        for round in 0..8 {
            if round == 6 {
                // The screening keeps missing rows: take them all.
                self.sticky.fill(true);
            }
            let working: Vec<Item> = self
                .items
                .iter()
                .zip(&self.sticky)
                .filter(|(_, &on)| on)
                .map(|(&it, _)| it)
                .collect();
            let step = match self.solve_on(ev, hess, x, rho, &working, elastic)? {
                Some(step) => step,
                None if !elastic => {
                    elastic = true;
                    continue;
                }
                None => return Ok(None),
            };
            iterations += step.iterations;
            let mut worst = 0.0_f64;
            for k in 0..self.items.len() {
                if self.sticky[k] {
                    continue;
                }
                let item = self.items[k];
                let lin =
                    self.value(item, ev, x) + self.gradient(item, ev).iter().map(|&(c, g)| g * step.p[c]).sum::<f64>();
                if lin > step.sigma + 1e-9 {
                    self.sticky[k] = true;
                    worst = worst.max(lin - step.sigma);
                }
            }
            if worst <= self.slack {
                return Ok(Some(QpStep { iterations, ..step }));
            }
        }
        Ok(None)
    }

    /// One clarabel solve on a working set; `None` if it found no solution.
    fn solve_on(
        &mut self,
        ev: &Eval,
        hess: &DMatrix<f64>,
        x: &[f64],
        rho: f64,
        working: &[Item],
        elastic: bool,
    ) -> Result<Option<QpStep>, SqpError> {
        let (n, n_eq) = (self.n, self.n_eq);
        let nv = n + usize::from(elastic);
        // Rows of A as (entries, b). Exact form: J_E p = −c_E (zero cone), then the working
        // items g·p ≤ −c. Elastic form: ±J_E p − σ ≤ ∓c_E, g·p − σ ≤ −c, −σ ≤ 0.
        let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::with_capacity(2 * n_eq + working.len() + 1);
        let with_sigma = |mut e: Vec<(usize, f64)>| {
            if elastic {
                e.push((n, -1.0));
            }
            e
        };
        for r in 0..n_eq {
            let g = self.gradient(Item::Row(r), ev);
            if elastic {
                let neg = g.iter().map(|&(c, v)| (c, -v)).collect();
                rows.push((with_sigma(g), -ev.c[r]));
                rows.push((with_sigma(neg), ev.c[r]));
            } else {
                rows.push((g, -ev.c[r]));
            }
        }
        for &item in working {
            rows.push((with_sigma(self.gradient(item, ev)), -self.value(item, ev, x)));
        }
        if elastic {
            rows.push((vec![(n, -1.0)], 0.0));
        }
        let m = rows.len();
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nv];
        let mut b = Vec::with_capacity(m);
        for (i, (entries, bi)) in rows.iter().enumerate() {
            for &(c, v) in entries {
                cols[c].push((i, v));
            }
            b.push(*bi);
        }
        let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
        for col in &cols {
            for &(r, v) in col {
                rowval.push(r);
                nzval.push(v);
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, nv, colptr, rowval, nzval);
        let (mut pc, mut pr, mut pv) = (vec![0], Vec::new(), Vec::new());
        for j in 0..n {
            for i in 0..=j {
                if i == j || !(self.separable[i] || self.separable[j]) {
                    pr.push(i);
                    pv.push(hess[(i, j)]);
                }
            }
            pc.push(pr.len());
        }
        let mut q = ev.grad.as_slice().to_vec();
        if elastic {
            pr.push(n);
            pv.push(1e-8);
            pc.push(pr.len());
            q.push(rho);
        }
        let p = CscMatrix::new(nv, nv, pc, pr, pv);
        let reuse = matches!(&self.cache, Some((e, w, _)) if *e == elastic && w.as_slice() == working);
        let solver = match self.cache.as_mut() {
            Some((_, _, solver)) if reuse => {
                solver
                    .update_data(&p.nzval, &q, &a.nzval, &b)
                    .map_err(|e| SqpError::QpSetup(e.to_string()))?;
                solver
            }
            _ => {
                let n_in = if elastic { m } else { m - n_eq };
                let cones = if elastic {
                    vec![SupportedConeT::NonnegativeConeT(n_in)]
                } else {
                    vec![SupportedConeT::ZeroConeT(n_eq), SupportedConeT::NonnegativeConeT(n_in)]
                };
                let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, self.settings.clone())
                    .map_err(|e| SqpError::QpSetup(e.to_string()))?;
                &mut self.cache.insert((elastic, working.to_vec(), solver)).2
            }
        };
        solver.solve();
        let sol = &solver.solution;
        if !matches!(sol.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            return Ok(None);
        }
        let z = &sol.z;
        let mut lambda = DVector::zeros(self.n_con);
        let first = if elastic { 2 * n_eq } else { n_eq };
        for r in 0..n_eq {
            // clarabel's z for a zero-cone row is the multiplier of J p + c = 0 as written.
            lambda[r] = if elastic { z[2 * r] - z[2 * r + 1] } else { z[r] };
        }
        for (k, &item) in working.iter().enumerate() {
            if let Item::Row(r) = item {
                lambda[r] = z[first + k];
            }
        }
        let sigma = if elastic { sol.x[n] } else { 0.0 };
        Ok(Some(QpStep {
            p: DVector::from_column_slice(&sol.x[..n]),
            sigma,
            lambda,
            iterations: sol.iterations,
        }))
    }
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
