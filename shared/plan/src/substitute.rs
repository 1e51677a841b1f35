//! An NLP with its linear equalities solved for some of its variables.
//!
//! Where every equality of a problem can be solved for one variable each, as an affine
//! function of the others, substituting those variables leaves a problem with fewer variables
//! and no equalities at all: smaller QPs for the SQP, and no equality it could break. The
//! substituted problem evaluates the original at the expanded point and folds the columns of
//! the eliminated variables into those they depend on (chain rule), which keeps the Jacobian
//! as sparse as the substitutions are.

use core::cell::RefCell;

use crate::sqp::{Eval, Nlp};

/// x_var = constant + Σ coefficient · x_term (all in the NLP's own, scaled variables; the
/// terms are variables that stay).
#[derive(Debug, Clone, PartialEq)]
pub struct Substitution {
    pub var: usize,
    pub constant: f64,
    pub terms: Vec<(usize, f64)>,
}

/// `inner` over the variables the substitutions keep. Every equality of `inner` must hold
/// identically under the substitutions; they are dropped.
pub struct Substituted<'a> {
    inner: &'a dyn Nlp,
    subs: Vec<Substitution>,
    /// Variables of `inner` that stay, in order.
    keep: Vec<usize>,
    /// Where each column of `inner` lands, with its factor: itself, or what it depends on.
    columns: Vec<Vec<(usize, f64)>>,
    /// The evaluation of `inner`, kept between calls.
    full: RefCell<Eval>,
}

impl<'a> Substituted<'a> {
    /// Panics if a substitution depends on an eliminated variable or eliminates a bounded
    /// one: both are mistakes in the program, not in its input.
    pub fn new(inner: &'a dyn Nlp, subs: Vec<Substitution>) -> Self {
        let n = inner.n_var();
        let mut position = vec![Some(0); n];
        for s in &subs {
            position[s.var] = None;
        }
        let keep: Vec<usize> = (0..n).filter(|&j| position[j].is_some()).collect();
        for (i, &j) in keep.iter().enumerate() {
            position[j] = Some(i);
        }
        let (lb, ub) = inner.bounds();
        for s in &subs {
            assert!(
                s.terms.iter().all(|&(k, _)| position[k].is_some()),
                "substitution of {} depends on an eliminated variable",
                s.var
            );
            assert!(
                lb[s.var] == f64::NEG_INFINITY && ub[s.var] == f64::INFINITY,
                "variable {} is bounded and cannot be substituted",
                s.var
            );
        }
        let columns = (0..n)
            .map(|j| match position[j] {
                Some(i) => vec![(i, 1.0)],
                None => subs
                    .iter()
                    .filter(|s| s.var == j)
                    .flat_map(|s| s.terms.iter().filter_map(|&(k, c)| position[k].map(|i| (i, c))))
                    .collect(),
            })
            .collect();
        let full = RefCell::new(Eval::new(n, inner.n_eq() + inner.n_ineq()));
        Substituted {
            inner,
            subs,
            keep,
            columns,
            full,
        }
    }

    /// The point of `inner` that `xs` stands for.
    pub fn expand(&self, xs: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; self.inner.n_var()];
        for (i, &j) in self.keep.iter().enumerate() {
            x[j] = xs[i];
        }
        for s in &self.subs {
            x[s.var] = s.constant + s.terms.iter().map(|&(k, c)| c * x[k]).sum::<f64>();
        }
        x
    }

    /// The kept variables of a point of `inner`.
    pub fn reduce(&self, x: &[f64]) -> Vec<f64> {
        self.keep.iter().map(|&j| x[j]).collect()
    }
}

impl Nlp for Substituted<'_> {
    fn n_var(&self) -> usize {
        self.keep.len()
    }

    fn n_eq(&self) -> usize {
        0
    }

    fn n_ineq(&self) -> usize {
        self.inner.n_ineq()
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let (lb, ub) = self.inner.bounds();
        (self.reduce(&lb), self.reduce(&ub))
    }

    fn pattern(&self) -> Vec<(usize, usize)> {
        let n_eq = self.inner.n_eq();
        self.inner
            .pattern()
            .into_iter()
            .filter(|&(r, _)| r >= n_eq)
            .flat_map(|(r, j)| self.columns[j].iter().map(move |&(i, _)| (r - n_eq, i)))
            .collect()
    }

    fn eval(&self, xs: &[f64], out: &mut Eval) {
        let n_eq = self.inner.n_eq();
        let full = &mut *self.full.borrow_mut();
        self.inner.eval(&self.expand(xs), full);
        out.f = full.f;
        out.grad.fill(0.0);
        out.jac.fill(0.0);
        // Both Jacobians are column-major: fold column j of the full one into column i.
        let (rows, full_rows) = (out.c.len(), full.c.len());
        for (j, columns) in self.columns.iter().enumerate() {
            let from = &full.jac.as_slice()[j * full_rows + n_eq..(j + 1) * full_rows];
            for &(i, c) in columns {
                out.grad[i] += c * full.grad[j];
                let to = &mut out.jac.as_mut_slice()[i * rows..(i + 1) * rows];
                for (t, f) in to.iter_mut().zip(from) {
                    *t += c * f;
                }
            }
        }
        out.c.copy_from(&full.c.rows(n_eq, rows));
    }

    fn initial_hessian(&self) -> Vec<f64> {
        self.reduce(&self.inner.initial_hessian())
    }

    fn separable(&self) -> Vec<bool> {
        let sep = self.inner.separable();
        self.keep.iter().map(|&j| sep[j]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    /// min (x0 − 1)² + (x1 − 2)² + x2² s.t. x0 − x2 = 0 (eq), x1 + x2 ≤ 1.
    struct Small;

    impl Nlp for Small {
        fn n_var(&self) -> usize {
            3
        }
        fn n_eq(&self) -> usize {
            1
        }
        fn n_ineq(&self) -> usize {
            1
        }
        fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
            (vec![f64::NEG_INFINITY; 3], vec![f64::INFINITY; 3])
        }
        fn pattern(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (0, 2), (1, 1), (1, 2)]
        }
        fn eval(&self, x: &[f64], out: &mut Eval) {
            out.f = (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2) + x[2] * x[2];
            out.grad = DVector::from_vec(vec![2.0 * (x[0] - 1.0), 2.0 * (x[1] - 2.0), 2.0 * x[2]]);
            out.c[0] = x[0] - x[2];
            out.c[1] = x[1] + x[2] - 1.0;
            out.jac.fill(0.0);
            out.jac[(0, 0)] = 1.0;
            out.jac[(0, 2)] = -1.0;
            out.jac[(1, 1)] = 1.0;
            out.jac[(1, 2)] = 1.0;
        }
    }

    fn substituted() -> Substituted<'static> {
        // x0 = x2.
        Substituted::new(
            &Small,
            vec![Substitution {
                var: 0,
                constant: 0.0,
                terms: vec![(2, 1.0)],
            }],
        )
    }

    #[test]
    fn the_chain_rule_folds_the_eliminated_column() {
        let s = substituted();
        assert_eq!((s.n_var(), s.n_eq(), s.n_ineq()), (2, 0, 1));
        let mut ev = Eval::new(2, 1);
        s.eval(&[0.5, 0.25], &mut ev);
        // f(x2, x1) = (x2 − 1)² + (x1 − 2)² + x2² at x1 = 0.5, x2 = 0.25.
        assert!((ev.f - (0.5625 + 2.25 + 0.0625)).abs() < 1e-12);
        assert!((ev.grad[0] - (-3.0)).abs() < 1e-12, "∂f/∂x1");
        assert!((ev.grad[1] - (2.0 * (0.25 - 1.0) + 0.5)).abs() < 1e-12, "∂f/∂x2");
        assert_eq!((ev.jac[(0, 0)], ev.jac[(0, 1)]), (1.0, 1.0));
        assert_eq!(s.pattern(), vec![(0, 0), (0, 1)]);
        assert_eq!(s.expand(&[0.5, 0.25]), vec![0.25, 0.5, 0.25]);
        assert_eq!(s.reduce(&[9.0, 0.5, 0.25]), vec![0.5, 0.25]);
    }

    #[test]
    fn sqp_on_the_substituted_problem_finds_the_original_optimum() {
        // With x1 = 1 − x2 on the active row, f = 3 x2² + 2: the optimum is x = (0, 1, 0), f = 2.
        let s = substituted();
        let r = crate::sqp::solve(&s, &[0.3, 0.3], &Default::default()).unwrap();
        let x = s.expand(&r.x);
        for (got, want) in x.iter().zip([0.0, 1.0, 0.0]) {
            assert!((got - want).abs() < 1e-6, "{x:?}");
        }
        assert!((r.f - 2.0).abs() < 1e-9, "f = {}", r.f);
    }
}
