//! First-order optimality (KKT) of a point, from least-squares multipliers on its active set.
//!
//! SQP usually learns that it has converged by solving one more QP and finding its step zero.
//! Where the point already is feasible, that QP can be spared: estimate the multipliers of the
//! constraints active there by least squares on ∇f + Jᵀλ = 0 and check that the residual
//! vanishes and every inequality's multiplier has the right sign. At a vertex of the
//! constraints, where the throwing problem's optima lie, the estimate is exact.

use super::Eval;
use nalgebra::{DMatrix, DVector};

/// How far a point is from first-order optimality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Kkt {
    /// ‖∇f + Jᵀλ‖∞ over the active set, relative to max(1, ‖∇f‖∞).
    pub(super) stationarity: f64,
    /// The most negative multiplier of an active inequality or bound (0 when none is).
    pub(super) worst_sign: f64,
}

impl Kkt {
    /// Whether both measures are within `tol`.
    pub(super) fn holds(&self, tol: f64) -> bool {
        self.stationarity <= tol && self.worst_sign >= -tol
    }
}

/// The KKT measures at x; `ev` is the evaluation at x, rows equalities first. A constraint or
/// bound counts as active within `active` of its limit (scaled units).
pub(super) fn measure(ev: &Eval, x: &[f64], lb: &[f64], ub: &[f64], n_eq: usize, active: f64) -> Kkt {
    let n = x.len();
    // Active constraints as gradient columns, with whether they are inequalities.
    let mut columns: Vec<(DVector<f64>, bool)> = Vec::new();
    for r in 0..ev.c.len() {
        let inequality = r >= n_eq;
        if !inequality || ev.c[r] >= -active {
            columns.push((ev.jac.row(r).transpose(), inequality));
        }
    }
    for j in 0..n {
        let unit = |sign: f64| DVector::from_fn(n, |i, _| if i == j { sign } else { 0.0 });
        if x[j] - ub[j] >= -active {
            columns.push((unit(1.0), true));
        }
        if lb[j] - x[j] >= -active {
            columns.push((unit(-1.0), true));
        }
    }
    let scale = ev.grad.amax().max(1.0);
    if columns.is_empty() {
        return Kkt {
            stationarity: ev.grad.amax() / scale,
            worst_sign: 0.0,
        };
    }
    let g = DMatrix::from_columns(&columns.iter().map(|(c, _)| c.clone()).collect::<Vec<_>>());
    let Ok(lambda) = g.clone().svd(true, true).solve(&(-&ev.grad), 1e-12) else {
        return Kkt {
            stationarity: f64::INFINITY,
            worst_sign: 0.0,
        };
    };
    let residual = &ev.grad + &g * &lambda;
    let worst_sign = columns
        .iter()
        .zip(lambda.iter())
        .filter(|((_, inequality), _)| *inequality)
        .map(|(_, &l)| l / scale)
        .fold(0.0, f64::min);
    Kkt {
        stationarity: residual.amax() / scale,
        worst_sign,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(f_grad: &[f64], c: &[f64], jac: &[&[f64]]) -> Eval {
        let mut ev = Eval::new(f_grad.len(), c.len());
        ev.grad = DVector::from_column_slice(f_grad);
        ev.c = DVector::from_column_slice(c);
        for (r, row) in jac.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                ev.jac[(r, j)] = v;
            }
        }
        ev
    }

    /// min −x − y s.t. x + y ≤ 1 (active), x ≤ 2 (inactive): optimal where x + y = 1, λ = 1.
    #[test]
    fn an_optimal_point_holds() {
        let ev = eval(&[-1.0, -1.0], &[0.0, -1.5], &[&[1.0, 1.0], &[1.0, 0.0]]);
        let inf = f64::INFINITY;
        let kkt = measure(&ev, &[0.5, 0.5], &[-inf, -inf], &[inf, inf], 0, 1e-9);
        assert!(kkt.holds(1e-10), "{kkt:?}");
    }

    /// Same problem with the gradient turned round: the active row's multiplier is negative,
    /// so moving off the constraint improves f.
    #[test]
    fn a_wrong_sign_fails() {
        let ev = eval(&[1.0, 1.0], &[0.0, -1.5], &[&[1.0, 1.0], &[1.0, 0.0]]);
        let inf = f64::INFINITY;
        let kkt = measure(&ev, &[0.5, 0.5], &[-inf, -inf], &[inf, inf], 0, 1e-9);
        assert!(kkt.worst_sign < -0.5 && !kkt.holds(1e-6), "{kkt:?}");
    }

    /// min −x − 2y s.t. x + y ≤ 1: at (0.5, 0.5) no multiplier makes ∇L vanish.
    #[test]
    fn a_non_stationary_point_fails() {
        let ev = eval(&[-1.0, -2.0], &[0.0], &[&[1.0, 1.0]]);
        let inf = f64::INFINITY;
        let kkt = measure(&ev, &[0.5, 0.5], &[-inf, -inf], &[inf, inf], 0, 1e-9);
        assert!(kkt.stationarity > 0.1, "{kkt:?}");
    }

    /// A bound counts like a constraint: min x s.t. x ≥ 0 is optimal at 0.
    #[test]
    fn an_active_bound_holds() {
        let ev = eval(&[1.0], &[], &[]);
        let kkt = measure(&ev, &[0.0], &[0.0], &[f64::INFINITY], 0, 1e-9);
        assert!(kkt.holds(1e-12), "{kkt:?}");
    }
}
