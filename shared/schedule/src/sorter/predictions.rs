//! The sorter's prediction cache: each nest point's landing curves, traced once per kind, and
//! each goal's release state, flight and braking predicted from them.

use std::collections::{BTreeMap, BTreeSet};
use throwcell_model::{FlightModel, Goal, PhiInterval, SearchOptions, TracedCurves};

use super::kinds::Kind;
use crate::clearance::PoseAt;
use crate::layout::Layout;
use crate::predictor::{descent_angle, sample_flight, Curves};
use crate::symmetry::equivalent_in_band;

/// How flights are predicted.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionOptions {
    /// The candidate ẏ of every goal, m/s.
    pub y_dots: Vec<f64>,
    /// Samples of each predicted flight.
    pub samples: usize,
    /// How much more steeply than its nest's floor a part must come down, rad.
    pub approach: f64,
    pub search: SearchOptions,
}

/// A goal's release state (θ_t, θ̇_t, l_t, t_f), its flight when it comes down steeply enough
/// into its nest, and the braking that reaches it, rad/s²; `None`s when none does.
type Prediction = (Option<[f64; 4]>, Option<Vec<PoseAt>>, Option<f64>);

/// The landing curves and predictions computed so far.
pub(crate) struct Predictions<'a> {
    options: PredictionOptions,
    /// The landing curves at each (kind traced, nest point x, y bits) planned for, and their
    /// band; and each (kind, x, y bits) whose goals' flights are predicted.
    curves: BTreeMap<(usize, u64, u64), (Curves<'a>, Vec<PhiInterval>)>,
    prepared: BTreeSet<(usize, u64, u64)>,
    /// Each (kind, goal bits) predicted.
    predictions: BTreeMap<(usize, [u64; 4]), Prediction>,
    /// Curves traced before, taken instead of tracing them.
    traced: TracedCurves,
}

/// The key of kind `k`'s goal `g` among the predictions: its exact coordinates.
fn goal_key(k: usize, g: &Goal) -> (usize, [u64; 4]) {
    (k, [g.x, g.y, g.phi, g.y_dot].map(f64::to_bits))
}

impl<'a> Predictions<'a> {
    pub(crate) fn new(options: PredictionOptions) -> Self {
        Predictions {
            options,
            curves: BTreeMap::new(),
            prepared: BTreeSet::new(),
            predictions: BTreeMap::new(),
            traced: TracedCurves::default(),
        }
    }

    /// The same cache, taking the curves `traced` has instead of tracing them.
    pub(crate) fn with_traced(self, traced: TracedCurves) -> Self {
        Predictions { traced, ..self }
    }

    /// Whether kind `k`'s goals at `goal`'s point are predicted.
    pub(crate) fn is_prepared(&self, k: usize, goal: &Goal) -> bool {
        self.prepared.contains(&(k, goal.x.to_bits(), goal.y.to_bits()))
    }

    /// The reachable band at `goal`'s point for kind `k`, and the prediction of every goal
    /// the sort may try there (the symmetric orientation in the band, at each candidate ẏ),
    /// computed once per kind and nest point: its landing curves over the candidate ẏ and
    /// brakings are traced then. They depend on the nest and the kind alone, so later parts
    /// reuse them; only the obstacles they are checked against change.
    pub(crate) fn prepare(&mut self, kinds: &[Kind<'a>], layout: &Layout, k: usize, goal: &Goal) -> Vec<PhiInterval> {
        // A presentation of the same shape as an earlier one has its curves.
        let traced_as = kinds[k].traced_as;
        let point = (traced_as, goal.x.to_bits(), goal.y.to_bits());
        if !self.curves.contains_key(&point) {
            let traced = &kinds[traced_as].presented;
            let (o, xy) = (&self.options, [goal.x, goal.y]);
            let given = (&self.traced, traced.lying);
            let curves = Curves::from_traced(&traced.brakings, traced.cell, xy, &o.y_dots, &o.search, given)
                .unwrap_or_else(|| {
                    let models: Vec<&'a dyn FlightModel> = traced.brakings.iter().map(|&(_, m)| m).collect();
                    Curves::trace(&models, traced.cell, xy, &o.y_dots, &o.search)
                });
            let band = curves.reach();
            self.curves.insert(point, (curves, band));
        }
        let (curves, band) = &self.curves[&point];
        if !self.prepared.insert((k, goal.x.to_bits(), goal.y.to_bits())) {
            return band.clone();
        }
        // The nest's floor tilt, and how much more steeply the part must come down onto it.
        let tilt = (layout.nests())
            .find(|n| n.pose[0] == goal.x && n.pose[1] == goal.y)
            .map_or(0.0, |n| n.floor_tilt);
        let traced = &kinds[traced_as];
        if let Ok(phi) = equivalent_in_band(goal.phi, kinds[k].presented.symmetry, band) {
            for &y_dot in &self.options.y_dots {
                let g = Goal { phi, y_dot, ..*goal };
                let prediction = match curves.release(&g) {
                    Some((m, u)) => {
                        let flight = sample_flight(m, &u, self.options.samples);
                        let steep = descent_angle(&flight, y_dot).is_some_and(|d| d >= tilt + self.options.approach);
                        (
                            Some([u.theta, u.theta_dot, u.radius, u.flight_time]),
                            steep.then_some(flight),
                            traced.braking_of(m),
                        )
                    }
                    None => (None, None, None),
                };
                self.predictions.insert(goal_key(k, &g), prediction);
            }
        }
        band.clone()
    }

    /// The orientations kind `k` reaches `goal`'s point with, once prepared there.
    pub(crate) fn band(&self, kinds: &[Kind<'a>], k: usize, goal: &Goal) -> Option<Vec<PhiInterval>> {
        let point = (kinds[k].traced_as, goal.x.to_bits(), goal.y.to_bits());
        self.curves.get(&point).map(|(_, band)| band.clone())
    }

    /// The release state predicted for kind `k` thrown to `goal`.
    pub(crate) fn release(&self, k: usize, goal: &Goal) -> Option<[f64; 4]> {
        self.predictions.get(&goal_key(k, goal)).and_then(|(u, ..)| *u)
    }

    /// The flight predicted for kind `k` thrown to `goal`, if it comes down steeply enough.
    pub(crate) fn flight(&self, k: usize, goal: &Goal) -> Option<Vec<PoseAt>> {
        (self.predictions.get(&goal_key(k, goal))).and_then(|(_, flight, _)| flight.clone())
    }

    /// The braking predicted for kind `k` thrown to `goal`, rad/s².
    pub(crate) fn braking(&self, k: usize, goal: &Goal) -> Option<f64> {
        self.predictions.get(&goal_key(k, goal)).and_then(|(.., b)| *b)
    }

    /// The braking and release state with which kind `k` lands on `goal` by the landing
    /// curves traced under its own index at the goal's point, if they were and reach it.
    pub(crate) fn curve_release(&self, kinds: &[Kind<'a>], k: usize, goal: &Goal) -> Option<(Option<f64>, [f64; 4])> {
        let (curves, _) = self.curves.get(&(k, goal.x.to_bits(), goal.y.to_bits()))?;
        let (m, u) = curves.release(goal)?;
        Some((kinds[k].braking_of(m), [u.theta, u.theta_dot, u.radius, u.flight_time]))
    }
}
