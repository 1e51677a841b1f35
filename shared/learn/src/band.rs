//! The reachable set the planner reports: the orientations a landing point can be reached with.

use throwcell_model::{Goal, PhiInterval};

use crate::learner::Reach;
use crate::norms::wrap;

/// The orientations the cell reaches at the goal's landing point (x, y, ẏ), as the planner's
/// refusal lists them. A virtual goal outside them is moved to the nearest edge, `inset`
/// inside, so that the next plan is not refused on the edge.
#[derive(Debug, Clone, PartialEq)]
pub struct PhiBand {
    intervals: Vec<PhiInterval>,
    inset: f64,
}

impl PhiBand {
    /// `inset`: how far inside an edge a pulled-back orientation lands, rad (at most half of
    /// each interval's width).
    pub fn new(intervals: Vec<PhiInterval>, inset: f64) -> PhiBand {
        PhiBand { intervals, inset }
    }

    pub fn intervals(&self) -> &[PhiInterval] {
        &self.intervals
    }
}

impl Reach for PhiBand {
    fn pull_back(&self, virtual_goal: &Goal) -> Goal {
        if self.intervals.is_empty() || self.intervals.iter().any(|i| i.contains(virtual_goal.phi)) {
            return *virtual_goal;
        }
        // The nearest edge, by the wrapped distance, moved inside its interval.
        let phi = virtual_goal.phi;
        let best = self
            .intervals
            .iter()
            .flat_map(|i| {
                let inset = self.inset.min(0.5 * (i.max - i.min));
                [(i.min, i.min + inset), (i.max, i.max - inset)]
            })
            .min_by(|a, b| wrap(a.0 - phi).abs().total_cmp(&wrap(b.0 - phi).abs()));
        match best {
            Some((_, inside)) => Goal {
                phi: wrap(inside),
                ..*virtual_goal
            },
            None => *virtual_goal,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goal(phi_deg: f64) -> Goal {
        Goal {
            x: 0.0,
            y: 0.4,
            phi: phi_deg.to_radians(),
            y_dot: 0.0,
        }
    }

    fn band() -> PhiBand {
        let i = |a: f64, b: f64| PhiInterval {
            min: a.to_radians(),
            max: b.to_radians(),
        };
        PhiBand::new(vec![i(10.0, 40.0), i(60.0, 70.0)], 0.5f64.to_radians())
    }

    #[test]
    fn an_orientation_inside_stays() {
        assert_eq!(band().pull_back(&goal(35.0)), goal(35.0));
        assert_eq!(band().pull_back(&goal(65.0)), goal(65.0));
    }

    #[test]
    fn an_orientation_outside_moves_inside_the_nearest_edge() {
        let deg = |g: Goal| g.phi.to_degrees();
        assert!((deg(band().pull_back(&goal(45.0))) - 39.5).abs() < 1e-9);
        assert!((deg(band().pull_back(&goal(56.0))) - 60.5).abs() < 1e-9);
        assert!((deg(band().pull_back(&goal(80.0))) - 69.5).abs() < 1e-9);
        // −170° is 120° from 70° the short way round, nearer than any other edge.
        assert!((deg(band().pull_back(&goal(-170.0))) - 69.5).abs() < 1e-9);
        let moved = band().pull_back(&goal(45.0));
        assert_eq!((moved.x, moved.y, moved.y_dot), (0.0, 0.4, 0.0), "only φ moves");
    }
}
