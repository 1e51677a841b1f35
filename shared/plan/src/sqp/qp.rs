//! The QP subproblem of one SQP iteration, solved by clarabel on a working set.

use super::{Eval, Nlp, SqpError, SqpSettings};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

/// Distance from activity (scaled units) within which an item joins the working set. On the
/// planner's benchmark goals every value from 0.12 to 0.2 plans in 14–18 ms (2 threads, 32
/// starts); 0.1 takes 18–20 ms, 0.25 and more 18–25 ms.
const SCREEN: f64 = 0.15;

pub(super) struct QpStep {
    pub(super) p: DVector<f64>,
    /// The elastic relaxation used (0 when the linearisation was consistent).
    pub(super) sigma: f64,
    /// Multipliers of (c_E, c_I), signed so that ∇L = ∇f + Jᵀλ; zero off the working set.
    pub(super) lambda: DVector<f64>,
    pub(super) iterations: u32,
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
/// Only a working set of the inequalities and bounds enters it: those within [`SCREEN`] of being
/// active (scaled units), kept until they are three times as far. Items left out whose
/// linearisation the step would break by more than `slack` are added and the QP solved again;
/// with no slack the step honours every linearised constraint. The QP is first solved as it is (equalities exact); only if
/// clarabel finds it infeasible is it solved in elastic form with σ ≥ 0 relaxing every row
/// and ρσ added to the objective.
pub(super) struct QpBuilder {
    n: usize,
    n_eq: usize,
    n_con: usize,
    /// Jacobian pattern by row.
    row_cols: Vec<Vec<usize>>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    settings: DefaultSettings<f64>,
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
    pub(super) fn new(nlp: &dyn Nlp, lb: &[f64], ub: &[f64], settings: &SqpSettings) -> Self {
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
            slack: settings.working_set_slack,
            // The first step from a guess is long: the first working set takes every item within
            // three screens, as if all had been in it before.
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

    pub(super) fn solve(
        &mut self,
        ev: &Eval,
        hess: &DMatrix<f64>,
        x: &[f64],
        rho: f64,
    ) -> Result<Option<QpStep>, SqpError> {
        for k in 0..self.items.len() {
            let c = self.value(self.items[k], ev, x);
            self.sticky[k] = c >= -SCREEN || (self.sticky[k] && c >= -3.0 * SCREEN);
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
    #[allow(clippy::too_many_lines)] // a numerical kernel: the QP's assembly and solve read best as one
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
                let cones = if elastic || n_eq == 0 {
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
