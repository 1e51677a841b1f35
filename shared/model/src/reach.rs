//! Reachability: the orientations φ the cell can land a part with at a landing point.
//!
//! They are the values of φ on the admissible stretches of the landing curve
//! ([`crate::curve`]), each stretch's ends refined by bisection where a limit cuts it.

use crate::cell::Cell;
use crate::curve::{self, Branch, CurvePoint, LandingPoint};
use crate::flight::FlightModel;
use crate::inverse::{violation, InverseOptions};
use std::f64::consts::{PI, TAU};

/// An interval of arrival orientation, rad; `min` in [−π, π), `max` ≥ `min`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhiInterval {
    pub min: f64,
    pub max: f64,
}

impl PhiInterval {
    /// Does it contain `phi` (modulo 2π)?
    pub fn contains(&self, phi: f64) -> bool {
        let k = ((self.min - phi) / TAU).ceil();
        phi + k * TAU <= self.max
    }
}

/// "31°–86°" or "31°–86° and 120°–130°"; "no orientation" when empty.
pub fn describe(intervals: &[PhiInterval]) -> String {
    if intervals.is_empty() {
        return "no orientation".into();
    }
    intervals
        .iter()
        .map(|i| format!("{:.0}°–{:.0}°", i.min.to_degrees(), i.max.to_degrees()))
        .collect::<Vec<_>>()
        .join(" and ")
}

/// The orientations `model` can land the part with at `at`, within every limit of `cell`.
pub fn reachable_orientations(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    opts: &InverseOptions,
) -> Vec<PhiInterval> {
    let branches = curve::trace(model, cell, at, cell.arm.theta_dot_max, opts);
    intervals(model, cell, at, &branches, opts)
}

/// The intervals of φ over the admissible stretches of `branches`, merged.
pub(crate) fn intervals(
    model: &dyn FlightModel,
    cell: &Cell,
    at: &LandingPoint,
    branches: &[Branch],
    opts: &InverseOptions,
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
    opts: &InverseOptions,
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

fn normalise(lo: f64, hi: f64) -> PhiInterval {
    if hi - lo >= TAU {
        return PhiInterval { min: -PI, max: PI };
    }
    let shift = TAU * ((lo + PI) / TAU).floor();
    PhiInterval {
        min: lo - shift,
        max: hi - shift,
    }
}

/// The union of intervals, sorted and merged where they overlap.
pub fn merge(mut v: Vec<PhiInterval>) -> Vec<PhiInterval> {
    v.sort_by(|a, b| a.min.total_cmp(&b.min));
    let mut out: Vec<PhiInterval> = Vec::new();
    for i in v {
        match out.last_mut() {
            Some(last) if i.min <= last.max => last.max = last.max.max(i.max),
            _ => out.push(i),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_merge_and_wrap() {
        let m = merge(vec![
            normalise(0.1, 0.5),
            normalise(0.4, 0.9),
            normalise(TAU + 2.0, TAU + 2.5),
        ]);
        assert_eq!(m.len(), 2);
        assert!((m[0].min - 0.1).abs() < 1e-12 && (m[0].max - 0.9).abs() < 1e-12);
        assert!((m[1].min - 2.0).abs() < 1e-12);
        assert!(m[1].contains(2.2 - TAU) && !m[1].contains(1.0));
        assert_eq!(normalise(0.0, 7.0), PhiInterval { min: -PI, max: PI });
        assert_eq!(describe(&m[..1]), "6°–52°");
    }
}
