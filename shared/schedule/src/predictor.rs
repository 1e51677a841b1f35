//! Predicted flights from the cell's own flight model, for the clearance checks: the release
//! state that reaches a goal (the model's inverse), then the part's pose along eq (11).

use crate::clearance::PoseAt;
use throwcell_model::orientation::merge;
use throwcell_model::{
    Cell, FlightModel, FlightParams, Goal, LandingCurve, LandingPoint, Lying, PhiInterval, SearchOptions, TracedCurves,
};

/// The part's pose at `samples` + 1 evenly spaced times from release (t = 0) to the goal time
/// t_f, each z = g(u) with t_f replaced by that time (eq 11): x, y, and φ unwrapped, turning
/// with the spin. For [`throwcell_model::ReleaseFlight`] the poses before the part leaves the
/// stopper (about the first 10 ms) are its free flight extrapolated back from the separation
/// (for the paper's block, the first some 0.4 mm from the part on the arm); the contact phase
/// is integrated once for the whole flight ([`FlightModel::path`]).
pub fn sample_flight(model: &dyn FlightModel, u: &FlightParams, samples: usize) -> Vec<PoseAt> {
    let n = samples.max(1);
    let times: Vec<f64> = (0..=n).map(|i| u.flight_time * i as f64 / n as f64).collect();
    let path = model.path(u, &times);
    times
        .iter()
        .zip(path)
        .map(|(&t, z)| PoseAt {
            t,
            x: z[0],
            y: z[1],
            phi: z[2],
        })
        .collect()
}

/// The landing curves of one landing point (x, y) at each candidate ẏ under each of the
/// planner's brakings, traced once (the costly part: for the planner process, not a control
/// loop): the orientations the cell reaches the point with, and for a goal there the release
/// state of the first braking that reaches it, the one the planner would start from.
pub struct Curves<'a> {
    by_y_dot: Vec<(f64, Vec<Braked<'a>>)>,
}

/// A landing curve and the flight model (braking) it was traced under.
type Braked<'a> = (&'a dyn FlightModel, LandingCurve<'a>);

impl<'a> Curves<'a> {
    /// Traces the curves of (`x`, `y`) at every ẏ of `y_dots` under each of `models`, in the
    /// order the brakings are tried.
    pub fn trace(
        models: &[&'a dyn FlightModel],
        cell: &'a Cell,
        [x, y]: [f64; 2],
        y_dots: &[f64],
        search: &SearchOptions,
    ) -> Self {
        let by_y_dot = y_dots
            .iter()
            .map(|&y_dot| {
                let at = LandingPoint { x, y, y_dot };
                let curves = models
                    .iter()
                    .map(|&m| (m, LandingCurve::trace(m, cell, &at, search)))
                    .collect();
                (y_dot, curves)
            })
            .collect();
        Curves { by_y_dot }
    }

    /// The curves [`Curves::trace`] traces, taken from `traced` (those of the kind lying as
    /// `lying`, each model found by its braking, rad/s²); `None` unless every one is there.
    pub fn from_traced(
        models: &[(f64, &'a dyn FlightModel)],
        cell: &'a Cell,
        [x, y]: [f64; 2],
        y_dots: &[f64],
        search: &SearchOptions,
        (traced, lying): (&TracedCurves, Lying),
    ) -> Option<Self> {
        let by_y_dot = y_dots
            .iter()
            .map(|&y_dot| {
                let at = LandingPoint { x, y, y_dot };
                let curves = models
                    .iter()
                    .map(|&(braking, m)| {
                        let branches = traced.branches(lying, braking, &at)?.to_vec();
                        Some((m, LandingCurve::from_branches(m, cell, &at, search, branches)))
                    })
                    .collect::<Option<Vec<_>>>()?;
                Some((y_dot, curves))
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Curves { by_y_dot })
    }

    /// The orientations the part can land with at the point, at any of the ẏ and brakings.
    pub fn reach(&self) -> Vec<PhiInterval> {
        let all = self
            .by_y_dot
            .iter()
            .flat_map(|(_, curves)| curves.iter().flat_map(|(_, c)| c.reach()))
            .collect();
        merge(all)
    }

    /// The model and release state of the first braking that reaches `goal`, whose ẏ must be
    /// one the curves were traced at; `None` if none does.
    pub fn release(&self, goal: &Goal) -> Option<(&'a dyn FlightModel, FlightParams)> {
        let (_, curves) = self.by_y_dot.iter().find(|(y_dot, _)| *y_dot == goal.y_dot)?;
        curves.iter().find_map(|(m, c)| {
            let at = c.at();
            if at.x != goal.x || at.y != goal.y {
                return None;
            }
            c.release_states(goal.phi).first().map(|s| (*m, s.u))
        })
    }
}

/// The angle below the horizontal at which a flight ending with vertical velocity `y_dot`
/// comes down, from its last two poses, rad; `None` unless the part then moves towards −x (the
/// nests lie on the far side of the arm) or the flight has fewer than two poses.
pub fn descent_angle(flight: &[PoseAt], y_dot: f64) -> Option<f64> {
    let [a, b] = flight.get(flight.len().checked_sub(2)?..)? else {
        return None;
    };
    let x_dot = (b.x - a.x) / (b.t - a.t);
    (x_dot < 0.0).then(|| (-y_dot).atan2(-x_dot))
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_model::{IdealFlight, PartShape, ReleaseFlight, ReleaseParams};

    #[test]
    fn the_ideal_model_flies_from_the_arm_to_the_goal() {
        let cell = Cell::paper();
        let model = IdealFlight::new(&cell);
        let search = SearchOptions {
            threads: 1,
            ..SearchOptions::default()
        };
        let goal = Goal {
            x: 0.0,
            y: 0.4,
            phi: 150f64.to_radians(),
            y_dot: 0.0,
        };
        let curves = Curves::trace(&[&model], &cell, [goal.x, goal.y], &[0.0, -1.0], &search);
        let (m, u) = curves.release(&goal).expect("the paper's goal is reachable");
        let f = sample_flight(m, &u, 20);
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
        // The band holds the goal's orientation; a ẏ not traced, or another point, is refused.
        let band = curves.reach();
        let phi = goal.phi.rem_euclid(std::f64::consts::TAU);
        assert!(
            band.iter()
                .any(|i| i.contains(phi) || i.contains(phi - std::f64::consts::TAU)),
            "{band:?}"
        );
        assert!(curves.release(&Goal { y_dot: -0.5, ..goal }).is_none());
        assert!(curves.release(&Goal { y: 3.0, ..goal }).is_none());
        // Out of reach: 3 m up.
        let high = Curves::trace(&[&model], &cell, [0.0, 3.0], &[0.0], &search);
        assert!(high.reach().is_empty());
        assert!(high.release(&Goal { y: 3.0, ..goal }).is_none());
    }

    #[test]
    fn a_flight_coming_down_towards_the_nests_has_its_descent_angle() {
        let pose = |t: f64, x: f64| PoseAt { t, x, y: 0.0, phi: 0.0 };
        let flight = [pose(0.0, 0.0), pose(0.1, -0.1)];
        assert!((descent_angle(&flight, -1.0).unwrap() - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert_eq!(descent_angle(&[pose(0.0, 0.0), pose(0.1, 0.1)], -1.0), None);
        assert_eq!(descent_angle(&flight[..1], -1.0), None);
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
