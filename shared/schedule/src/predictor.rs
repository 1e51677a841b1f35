//! Predicted flights from the cell's own flight model, for the clearance checks: the release
//! state that reaches a goal (the model's inverse), then the part's pose along eq (11).

use crate::clearance::PoseAt;
use throwcell_model::{release_states, Cell, FlightModel, FlightParams, Goal, SearchOptions};

/// The part's pose at `samples` + 1 evenly spaced times from release (t = 0) to the goal time
/// t_f, each z = g(u) with t_f replaced by that time (eq 11): x, y, and φ unwrapped, turning
/// with the spin. For [`throwcell_model::ReleaseFlight`] the poses before the part leaves the
/// stopper (about the first 10 ms) are its free flight extrapolated back from the separation
/// (for the paper's block, the first some 0.4 mm from the part on the arm); each pose costs
/// one integration of the contact phase.
pub fn sample_flight(model: &dyn FlightModel, u: &FlightParams, samples: usize) -> Vec<PoseAt> {
    let n = samples.max(1);
    (0..=n)
        .map(|i| {
            let t = u.flight_time * i as f64 / n as f64;
            let z = model.value(&FlightParams { flight_time: t, ..*u });
            PoseAt {
                t,
                x: z[0],
                y: z[1],
                phi: z[2],
            }
        })
        .collect()
}

/// A predictor for [`crate::choose_y_dot`]: the flight of the first admissible release state
/// [`release_states`] finds for the goal (the one the planner would start from), or `None`
/// when the goal is out of reach. It searches as the planner does, so one call costs a landing
/// curve's trace: for the planner process, not a control loop.
#[derive(Clone, Copy)]
pub struct ModelPredictor<'a> {
    pub model: &'a dyn FlightModel,
    pub cell: &'a Cell,
    pub search: SearchOptions,
    /// Flight samples; the clearance check interpolates between them.
    pub samples: usize,
}

impl ModelPredictor<'_> {
    pub fn predict(&self, goal: &Goal) -> Option<Vec<PoseAt>> {
        let solutions = release_states(self.model, self.cell, goal, &self.search).ok()?;
        let best = solutions.first()?;
        Some(sample_flight(self.model, &best.u, self.samples))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_model::{IdealFlight, PartShape, ReleaseFlight, ReleaseParams};

    #[test]
    fn the_ideal_model_flies_from_the_arm_to_the_goal() {
        let cell = Cell::paper();
        let model = IdealFlight::new(&cell);
        let p = ModelPredictor {
            model: &model,
            cell: &cell,
            search: SearchOptions {
                threads: 1,
                ..SearchOptions::default()
            },
            samples: 20,
        };
        let goal = Goal {
            x: 0.0,
            y: 0.4,
            phi: 150f64.to_radians(),
            y_dot: 0.0,
        };
        let f = p.predict(&goal).expect("the paper's goal is reachable");
        assert_eq!(f.len(), 21);
        let end = f.last().unwrap();
        assert!((end.x - goal.x).abs() < 1e-6 && (end.y - goal.y).abs() < 1e-6);
        let turns = (end.phi - goal.phi) / std::f64::consts::TAU;
        assert!((turns - turns.round()).abs() < 1e-6);
        // The first pose is on the arm: at distance ≤ √(r_max² + d²) from the joint, φ = θ_t.
        let start = f[0];
        let on_arm = cell.radius_max().hypot(cell.part.d) + 1e-9;
        assert!(start.x.hypot(start.y) <= on_arm, "{start:?}");
        assert!(f.windows(2).all(|w| w[1].t > w[0].t));
        // Out of reach: 3 m up.
        assert_eq!(p.predict(&Goal { y: 3.0, ..goal }), None);
    }

    #[test]
    fn the_release_model_flies_with_the_spin_the_stopper_leaves() {
        let cell = Cell::paper();
        let shape = PartShape::Rectangle {
            width: 0.06,
            height: 0.03,
        };
        let model = ReleaseFlight::new(&cell, &shape, &ReleaseParams::default(), 250.0).unwrap();
        let u = FlightParams {
            theta: 0.3636,
            theta_dot: 9.319,
            radius: 0.2782,
            flight_time: 0.2,
        };
        let f = sample_flight(&model, &u, 10);
        let z = model.value(&u);
        let end = f.last().unwrap();
        assert_eq!([end.x, end.y, end.phi], [z[0], z[1], z[2]]);
        // Free flight: the spin is constant and below the arm's (the stopper robs some of it).
        let spins: Vec<f64> = f
            .windows(2)
            .map(|w| (w[1].phi - w[0].phi) / (w[1].t - w[0].t))
            .collect();
        assert!(
            spins.iter().all(|w| (w - spins[0]).abs() < 1e-9 && *w < u.theta_dot),
            "{spins:?}"
        );
        // The first pose, extrapolated back from the separation, is near the part on the arm.
        let (s, c) = u.theta.sin_cos();
        let on_arm = [u.radius * c - cell.part.d * s, u.radius * s + cell.part.d * c];
        let off = (f[0].x - on_arm[0]).hypot(f[0].y - on_arm[1]);
        assert!(off < 0.002, "{off} m from the arm");
    }
}
