//! Reachability: the orientations φ the cell can land a part with at a landing point.
//!
//! They are the values of φ on the admissible stretches of the landing curve
//! ([`crate::curve`]), each stretch's ends refined by bisection where a limit cuts it.

use crate::cell::Cell;
use crate::curve::{self, Branch, CurvePoint, LandingPoint};
use crate::flight::FlightModel;
use crate::limits::violation;
use crate::orientation::{merge, normalise, PhiInterval};
use crate::search::SearchOptions;

/// The orientations `model` can land the part with at `at`, within every limit of `cell`.
pub fn reachable_orientations(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    opts: &SearchOptions,
) -> Vec<PhiInterval> {
    // The model's tracer, if it has one, is accurate enough for the bounds of φ.
    crate::inverse::LandingCurve::trace(model, cell, at, opts).reach()
}

/// The intervals of φ over the admissible stretches of `branches`, merged.
pub(crate) fn intervals(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    branches: &[Branch],
    opts: &SearchOptions,
) -> Vec<PhiInterval> {
    let ok = |p: &CurvePoint| violation(cell, &p.u).is_none();
    let mut raw = Vec::new();
    for branch in branches {
        let mut k = 0;
        while k < branch.len() {
            if !ok(&branch[k]) {
                k += 1;
                continue;
            }
            let start = k;
            while k < branch.len() && ok(&branch[k]) {
                k += 1;
            }
            let mut phis: Vec<f64> = branch[start..k].iter().map(|p| p.phi).collect();
            if start > 0 {
                phis.extend(boundary(model, cell, at, &branch[start], &branch[start - 1], opts));
            }
            if k < branch.len() {
                phis.extend(boundary(model, cell, at, &branch[k - 1], &branch[k], opts));
            }
            let lo = phis.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = phis.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            raw.push(normalise(lo, hi));
        }
    }
    merge(raw)
}

/// φ where a limit cuts the branch between an admissible point and an inadmissible one.
fn boundary(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    inside: &CurvePoint,
    outside: &CurvePoint,
    opts: &SearchOptions,
) -> Option<f64> {
    let (mut a, mut b) = (*inside, *outside);
    for _ in 0..8 {
        let w = 0.5 * (a.u.theta_dot + b.u.theta_dot);
        let c = curve::point_near(model, cell, at, w, &a.u, opts)?;
        if violation(cell, &c.u).is_none() {
            a = c;
        } else {
            b = c;
        }
    }
    Some(a.phi)
}
