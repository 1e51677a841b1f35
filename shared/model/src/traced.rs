//! Landing curves traced once and used again: tracing a curve integrates the release model at
//! every point of it, and a sort's processes all need the curves of the same nests. The
//! launcher traces them while it checks the nests' reach, and the planner and the scheduler
//! start from them ([`TracedCurves`]) instead of tracing each its own.

use crate::curve::{Branch, LandingPoint};
use crate::lying::Lying;
use serde::{Deserialize, Serialize};

/// One landing curve: its branches at one landing point, traced under the flight model of one
/// braking of the planner, for the ways a kind of part lies that throw alike (the same cell and
/// the same outline as it lies).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TracedCurve {
    pub lyings: Vec<Lying>,
    /// The arm's deceleration after release of the flight model traced, rad/s².
    pub braking: f64,
    pub at: LandingPoint,
    pub branches: Vec<Branch>,
}

/// Landing curves traced before, found by lying, braking and landing point.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TracedCurves {
    pub curves: Vec<TracedCurve>,
}

impl TracedCurves {
    /// The branches traced for `lying` at `at` braking at `braking`, matched exactly (the same
    /// numbers give the same curve).
    pub fn branches(&self, lying: Lying, braking: f64, at: &LandingPoint) -> Option<&[Branch]> {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        self.curves
            .iter()
            .find(|c| {
                c.lyings.contains(&lying)
                    && same(c.braking, braking)
                    && same(c.at.x, at.x)
                    && same(c.at.y, at.y)
                    && same(c.at.y_dot, at.y_dot)
            })
            .map(|c| c.branches.as_slice())
    }

    /// The curves traced for `lying`.
    pub fn of(&self, lying: Lying) -> impl Iterator<Item = &TracedCurve> {
        self.curves.iter().filter(move |c| c.lyings.contains(&lying))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::CurvePoint;
    use crate::flight::FlightParams;

    #[test]
    fn a_curve_is_found_by_its_exact_lying_braking_and_point() {
        let at = LandingPoint {
            x: -0.45,
            y: 0.41,
            y_dot: -1.5,
        };
        let point = CurvePoint {
            u: FlightParams {
                theta: 0.1,
                theta_dot: 9.0,
                radius: 0.2,
                flight_time: 0.3,
            },
            phi: 1.0 / 3.0,
        };
        let traced = TracedCurves {
            curves: vec![TracedCurve {
                lyings: vec![Lying::new(0, 1), Lying::new(0, 2)],
                braking: 250.0,
                at,
                branches: vec![vec![point]],
            }],
        };
        assert!(traced.branches(Lying::new(0, 1), 250.0, &at).is_some());
        assert!(traced.branches(Lying::new(1, 0), 250.0, &at).is_none());
        assert!(traced.branches(Lying::new(0, 0), 250.0, &at).is_none());
        assert!(traced.branches(Lying::new(0, 1), 200.0, &at).is_none());
        let moved = LandingPoint {
            x: at.x + f64::EPSILON,
            ..at
        };
        assert!(traced.branches(Lying::new(0, 1), 250.0, &moved).is_none());
        assert_eq!(traced.of(Lying::new(0, 1)).count(), 1);
        assert!(traced.branches(Lying::new(0, 2), 250.0, &at).is_some());
        // Written and read back, every number is the same to the bit.
        let text = serde_json::to_string(&traced).unwrap();
        let back: TracedCurves = serde_json::from_str(&text).unwrap();
        assert_eq!(back, traced);
        assert_eq!(back.curves[0].branches[0][0].phi.to_bits(), point.phi.to_bits());
    }
}
