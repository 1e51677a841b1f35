//! The planner: release states from the goal, then the margin NLP from many random starts in
//! parallel; the best objective wins.

use crate::braking::{braking, Braking};
use crate::bspline::BSpline;
use crate::error::PlanError;
use crate::margins::{dense_margins, Margins};
use crate::problem::ThrowNlp;
use crate::settings::PlannerSettingsError;
use crate::settings::{PlannerSettings, SolverSettings};
use crate::sqp::{self, SqpStatus};
use crate::start::{initial_guess, rng_for};
use crate::substitute::Substituted;
use nalgebra::Vector4;
use std::collections::VecDeque;
use std::sync::Mutex;
use throwcell_model::curve::Branch;
use throwcell_model::{
    check_goal, parallel, reachable_orientations, release_states, Cell, FlightModel, FlightParams, Goal, LandingCurve,
    LandingPoint, PhiInterval, ReachError, ReleaseSolution,
};

/// A planned throw.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The goal it was planned for (a real or a virtual goal).
    pub goal: Goal,
    /// Which flight model planned it.
    pub flight_model: &'static str,
    /// u = (θ_t, θ̇_t, l_t, t_f).
    pub release: FlightParams,
    /// Extra turns k of φ in flight.
    pub turns: i32,
    /// The branch of release states it was planned on: "rising" where the outcome's φ grows
    /// with θ̇_t along the landing curve (learning is well conditioned), else "falling".
    pub branch: &'static str,
    /// dφ/dθ̇_t along the landing curve at the release state, rad per rad/s.
    pub branch_slope: f64,
    /// θ̂_{−1} … θ̂_{n+1}, rad.
    pub control_points: Vec<f64>,
    /// Δt, s.
    pub dt: f64,
    /// θ_0 = θ(0), rad.
    pub theta0: f64,
    /// t_t = n Δt, s.
    pub release_time: f64,
    /// The margin variables d at the optimum (they bound the constraints at the constraint points).
    pub margins: Margins,
    /// The worst margins found densely between the knots.
    pub dense_margins: Margins,
    /// The objective's value (maximised).
    pub objective: f64,
    /// |g(u) − z_d|∞ of the plan (m, rad, m/s).
    pub goal_residual: f64,
    pub braking: Braking,
    /// Starts run, and those that converged to a feasible point.
    pub starts: usize,
    pub successful_starts: usize,
    /// Objective of every successful start, by start index (NaN for the others).
    pub start_objectives: Vec<f64>,
    /// SQP iterations and clarabel iterations, summed over all starts.
    pub sqp_iterations: usize,
    pub qp_iterations: u64,
}

impl Plan {
    /// The arm trajectory before release.
    pub fn spline(&self) -> BSpline<'_> {
        BSpline::new(&self.control_points, self.dt)
    }
}

/// What one start ended with.
#[derive(Debug, Clone)]
struct StartOutcome {
    branch: usize,
    status: SqpStatus,
    feasible: bool,
    objective: f64,
    violation: f64,
    iterations: usize,
    qp_iterations: u32,
    x: Vec<f64>,
}

/// Plans throws for one cell with one flight model.
pub struct Planner<'a> {
    cell: &'a Cell,
    model: &'a dyn FlightModel,
    settings: PlannerSettings,
    solver: SolverSettings,
    /// The landing curves traced last, newest last: a goal planned again at a braking (a sort
    /// asks again for the virtual goal of a nest its learning left as it was) is planned on
    /// the curve traced for it, which a trace would give again.
    curves: Mutex<VecDeque<Traced>>,
    /// Landing points a goal near them is solved on ([`Planner::with_anchors`]), and the curves
    /// traced at them, kept for the planner's life.
    anchors: Vec<LandingPoint>,
    anchored: Mutex<Vec<Traced>>,
    /// The plans made last, newest last, by the bits of (goal, braking tried first): a goal
    /// asked again (a nest whose virtual goal learning left as it was) gets the same plan.
    plans: Mutex<VecDeque<Kept>>,
}

/// A plan kept: the bits of (goal, braking tried first), and what planning it gave.
type Kept = ([u64; 5], Result<Plan, PlanError>);

/// The curves, and the plans, [`Planner`] keeps.
const CURVES_KEPT: usize = 64;

/// How near an anchor a goal's landing point must be to be solved on its curve: in x and y, m,
/// and in ẏ, m/s.
pub const ANCHOR_REACH: (f64, f64) = (5e-3, 0.05);

/// A landing curve traced at a braking: the bits of (braking, x, y, ẏ), and its branches.
struct Traced {
    key: [u64; 4],
    branches: Vec<Branch>,
}

impl<'a> Planner<'a> {
    /// Checks the cell and the settings; the solvers work as [`SolverSettings::default`].
    pub fn new(cell: &'a Cell, model: &'a dyn FlightModel, settings: PlannerSettings) -> Result<Self, PlanError> {
        Planner::with_solver(cell, model, settings, SolverSettings::default())
    }

    /// Checks the cell and the settings ([`PlannerSettings::check`], and that the flight model
    /// brakes as the settings say); the solvers work as `solver` says.
    pub fn with_solver(
        cell: &'a Cell,
        model: &'a dyn FlightModel,
        settings: PlannerSettings,
        solver: SolverSettings,
    ) -> Result<Self, PlanError> {
        cell.validate()?;
        settings.check(cell).map_err(|e| match e {
            PlannerSettingsError::Invalid { field, why } => PlanError::Settings {
                field,
                why: why.to_string(),
            },
            PlannerSettingsError::BrakingTorque {
                deceleration,
                needed,
                max,
            } => PlanError::BrakingTorque {
                deceleration,
                needed,
                max,
            },
        })?;
        if model.braking().is_some_and(|b| b != settings.braking_deceleration) {
            return Err(PlanError::Settings {
                field: "braking_deceleration",
                why: "differs from the braking the flight model assumes".to_string(),
            });
        }
        Ok(Planner {
            cell,
            model,
            settings,
            solver,
            curves: Mutex::new(VecDeque::new()),
            anchors: Vec::new(),
            anchored: Mutex::new(Vec::new()),
            plans: Mutex::new(VecDeque::new()),
        })
    }

    /// The same planner solving a goal within [`ANCHOR_REACH`] of one of `anchors` (the cell's
    /// nests at each ẏ the sort may choose) on the anchor's landing curve, traced once: its
    /// crossings of the goal's φ are solved again at the goal's own landing point (a learned
    /// virtual goal lies a few millimetres from its nest). Which curve a goal is solved on
    /// depends on the goal alone, never on what was planned before; a goal on which the
    /// anchor's curve finds no release state is solved on its own curve.
    pub fn with_anchors(mut self, anchors: Vec<LandingPoint>) -> Self {
        self.anchors = anchors;
        self
    }

    /// The same planner with the anchors' curves traced before: (braking, anchor, branches),
    /// as [`Planner::trace_anchors`] gives them, for this planner's cell and model.
    pub fn with_traced(self, traced: impl IntoIterator<Item = (f64, LandingPoint, Vec<Branch>)>) -> Self {
        if let Ok(mut anchored) = self.anchored.lock() {
            for (braking, at, branches) in traced {
                let key = [braking, at.x, at.y, at.y_dot].map(f64::to_bits);
                if !anchored.iter().any(|t| t.key == key) {
                    anchored.push(Traced { key, branches });
                }
            }
        }
        self
    }

    /// The curve of every anchor at every braking, traced now if not before: (braking,
    /// anchor, branches).
    pub fn trace_anchors(&self) -> Vec<(f64, LandingPoint, Vec<Branch>)> {
        let brakings = self.brakings();
        let mut traced = Vec::new();
        for anchor in &self.anchors {
            for (braking, owned) in &brakings {
                let model = owned.as_deref().unwrap_or(self.model);
                traced.push((*braking, *anchor, self.anchor_curve(model, *braking, anchor)));
            }
        }
        traced
    }

    /// The anchor `at` is solved on, if it is near one: the nearest in x and y, the first on a
    /// tie.
    fn anchor_of(&self, at: &LandingPoint) -> Option<LandingPoint> {
        let (reach, reach_y_dot) = ANCHOR_REACH;
        let offset = |a: &LandingPoint| (a.x - at.x).hypot(a.y - at.y);
        self.anchors
            .iter()
            .filter(|a| offset(a) <= reach && (a.y_dot - at.y_dot).abs() <= reach_y_dot)
            .min_by(|a, b| offset(a).total_cmp(&offset(b)))
            .copied()
    }

    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    pub fn solver(&self) -> &SolverSettings {
        &self.solver
    }

    /// The admissible release states for a goal (the branches the starts are spread over).
    pub fn release_states(&self, goal: &Goal) -> Result<Vec<ReleaseSolution>, PlanError> {
        Ok(release_states(self.model, self.cell, goal, &self.search_options())?)
    }

    /// The search options, on the planner's threads.
    fn search_options(&self) -> throwcell_model::SearchOptions {
        throwcell_model::SearchOptions {
            threads: self.settings.threads,
            ..self.solver.search
        }
    }

    /// The braking decelerations a plan may use, in the order they are tried, each with the
    /// flight model braking so (`None`: the planner's own model; one, the configured, if the
    /// model does not depend on it).
    pub fn brakings(&self) -> Vec<(f64, Option<Box<dyn FlightModel>>)> {
        let s = &self.settings;
        if self.model.braking().is_none() {
            return vec![(s.braking_deceleration, None)];
        }
        crate::braking::candidates(
            self.cell,
            s.braking_deceleration,
            s.braking_min,
            s.braking_torque_fraction,
            s.braking_steps,
        )
        .into_iter()
        .map(|b| {
            (
                b,
                (b != s.braking_deceleration)
                    .then(|| self.model.with_braking(b))
                    .flatten(),
            )
        })
        .collect()
    }

    /// The orientations the cell can land a part with at `at`, within every arm limit and at
    /// any of the brakings it may use; at an anchor, on its curves.
    pub fn reach(&self, at: &LandingPoint) -> Vec<PhiInterval> {
        let opts = self.search_options();
        let all = self
            .brakings()
            .iter()
            .flat_map(|(braking, m)| {
                let model = m.as_deref().unwrap_or(self.model);
                match self.anchors.contains(at) {
                    true => {
                        let branches = self.anchor_curve(model, *braking, at);
                        LandingCurve::from_branches(model, self.cell, at, &opts, branches).reach()
                    }
                    false => reachable_orientations(model, self.cell, at, &opts),
                }
            })
            .collect();
        throwcell_model::orientation::merge(all)
    }

    /// Plans a throw to `goal`: at the first braking whose release reaches it, on the release
    /// states whose outcome turns with the command if there are any.
    pub fn plan(&self, goal: &Goal) -> Result<Plan, PlanError> {
        self.plan_trying_first(goal, None)
    }

    /// [`Planner::plan`], trying the braking `first` (rad/s², if it is one of
    /// [`Planner::brakings`]) before the others, in their order: a caller that knows which
    /// braking reaches the goal spares the searches of those that do not.
    pub fn plan_trying_first(&self, goal: &Goal, first: Option<f64>) -> Result<Plan, PlanError> {
        let key = [goal.x, goal.y, goal.phi, goal.y_dot, first.unwrap_or(f64::NAN)].map(f64::to_bits);
        let kept =
            (self.plans.lock().ok()).and_then(|plans| plans.iter().find(|(k, _)| *k == key).map(|(_, p)| p.clone()));
        if let Some(plan) = kept {
            return plan;
        }
        let plan = self.plan_anew(goal, first);
        if let Ok(mut plans) = self.plans.lock() {
            if plans.len() == CURVES_KEPT {
                plans.pop_front();
            }
            plans.push_back((key, plan.clone()));
        }
        plan
    }

    /// [`Planner::plan_trying_first`], planned now.
    fn plan_anew(&self, goal: &Goal, first: Option<f64>) -> Result<Plan, PlanError> {
        let mut brakings = self.brakings();
        if let Some(k) = first.and_then(|b| brakings.iter().position(|(d, _)| (d - b).abs() < 1e-9)) {
            let hinted = brakings.remove(k);
            brakings.insert(0, hinted);
        }
        let mut bands = Vec::new();
        for (deceleration, owned) in brakings {
            let model = owned.as_deref().unwrap_or(self.model);
            match self.release_states_at(model, deceleration, goal) {
                Ok(branches) => {
                    let settings = PlannerSettings {
                        braking_deceleration: deceleration,
                        ..self.settings.clone()
                    };
                    return self.plan_on(goal, model, &settings, branches);
                }
                Err(ReachError::OrientationOutOfReach { intervals, .. }) => bands.extend(intervals),
                // The landing point itself out of reach at the first braking: so it is at all.
                Err(e) if bands.is_empty() => return Err(e.into()),
                Err(_) => {}
            }
        }
        Err(ReachError::OrientationOutOfReach {
            phi_deg: goal.phi.to_degrees(),
            x: goal.x,
            y: goal.y,
            y_dot: goal.y_dot,
            intervals: throwcell_model::orientation::merge(bands),
        }
        .into())
    }

    /// The release states reaching `goal` under `model`, which brakes at `braking`: on the
    /// curve of its anchor if it has one and that curve gives any, else on the curve of its
    /// own landing point, each traced once and kept.
    fn release_states_at(
        &self,
        model: &dyn FlightModel,
        braking: f64,
        goal: &Goal,
    ) -> Result<Vec<ReleaseSolution>, ReachError> {
        check_goal(goal)?;
        let (at, opts) = (goal.landing_point(), self.search_options());
        if let Some(anchor) = self.anchor_of(&at) {
            // An anchor's crossings are solved again at another point only from a curve
            // traced with a rougher tracer (see `LandingCurve::from_branches`).
            if anchor == at || model.tracer().is_some() {
                let branches = self.anchor_curve(model, braking, &anchor);
                let curve = LandingCurve::from_branches(model, self.cell, &at, &opts, branches);
                if anchor == at {
                    return curve.solutions(goal);
                }
                let solved = curve.release_states(goal.phi);
                if !solved.is_empty() {
                    return Ok(solved);
                }
            }
        }
        let key = [braking, at.x, at.y, at.y_dot].map(f64::to_bits);
        let kept = (self.curves.lock().ok())
            .and_then(|curves| curves.iter().find(|t| t.key == key).map(|t| t.branches.clone()));
        let curve = match kept {
            Some(branches) => LandingCurve::from_branches(model, self.cell, &at, &opts, branches),
            None => {
                let curve = LandingCurve::trace(model, self.cell, &at, &opts);
                if let Ok(mut curves) = self.curves.lock() {
                    if curves.len() == CURVES_KEPT {
                        curves.pop_front();
                    }
                    let branches = curve.branches().to_vec();
                    curves.push_back(Traced { key, branches });
                }
                curve
            }
        };
        curve.solutions(goal)
    }

    /// The branches of `anchor`'s landing curve under `model` (braking at `braking`), traced
    /// the first time they are asked for.
    fn anchor_curve(&self, model: &dyn FlightModel, braking: f64, anchor: &LandingPoint) -> Vec<Branch> {
        let key = [braking, anchor.x, anchor.y, anchor.y_dot].map(f64::to_bits);
        let kept = (self.anchored.lock().ok())
            .and_then(|curves| curves.iter().find(|t| t.key == key).map(|t| t.branches.clone()));
        kept.unwrap_or_else(|| {
            let branches = LandingCurve::trace(model, self.cell, anchor, &self.search_options())
                .branches()
                .to_vec();
            if let Ok(mut curves) = self.anchored.lock() {
                curves.push(Traced {
                    key,
                    branches: branches.clone(),
                });
            }
            branches
        })
    }

    /// Plans a throw to `goal` with `model` and `settings` over its release states.
    fn plan_on(
        &self,
        goal: &Goal,
        model: &dyn FlightModel,
        s: &PlannerSettings,
        mut branches: Vec<ReleaseSolution>,
    ) -> Result<Plan, PlanError> {
        if branches.iter().any(|b| b.rising()) {
            branches.retain(|b| b.rising());
        }
        let nlps: Vec<ThrowNlp> = branches.iter().map(|b| ThrowNlp::new(self.cell, s, b.u)).collect();
        let outcomes = self.run_starts(&branches, &nlps)?;

        let successful = outcomes
            .iter()
            .filter(|o| o.feasible && o.status == SqpStatus::Converged)
            .count();
        // The best converged feasible start; failing that, the best feasible one. Ties go to the lower index.
        let pick = |converged_only: bool| {
            outcomes
                .iter()
                .enumerate()
                .filter(|(_, o)| o.feasible && (!converged_only || o.status == SqpStatus::Converged))
                .max_by(|(i, a), (j, b)| a.objective.total_cmp(&b.objective).then(j.cmp(i)))
                .map(|(_, o)| o)
        };
        let Some(best) = pick(true).or_else(|| pick(false)) else {
            let least_violation = outcomes.iter().map(|o| o.violation).fold(f64::INFINITY, f64::min);
            return Err(PlanError::NoFeasiblePlan {
                starts: s.starts,
                least_violation,
            });
        };
        let nlp = &nlps[best.branch];
        let l = nlp.layout;
        // Polish the winner; keep the coarse point should polishing fail to stay feasible.
        let reduced = Substituted::new(nlp, nlp.substitutions());
        let polished = sqp::solve(&reduced, &reduced.reduce(&nlp.rescale(&best.x)), &self.solver.polish)?;
        let mut sqp_iterations: usize = outcomes.iter().map(|o| o.iterations).sum();
        let mut qp_iterations: u64 = outcomes.iter().map(|o| u64::from(o.qp_iterations)).sum();
        sqp_iterations += polished.iterations;
        qp_iterations += u64::from(polished.qp_iterations);
        let polished_x = nlp.unscale(&reduced.expand(&polished.x));
        let x = if polished.max_violation <= 10.0 * self.solver.polish.tol_feas
            && nlp.objective_value(&polished_x) >= best.objective
        {
            &polished_x
        } else {
            &best.x
        };
        let (theta_t, theta_dot_t) = nlp.release_state(x);
        let release = FlightParams {
            theta: theta_t,
            theta_dot: theta_dot_t,
            radius: branches[best.branch].u.radius,
            flight_time: branches[best.branch].u.flight_time,
        };
        let control_points = x[..l.n_control()].to_vec();
        let dt = x[l.dt()];
        let spline = BSpline::new(&control_points, dt);
        let dense = dense_margins(self.cell, &spline, release.radius, s.dense_samples);
        let brake = braking(self.cell, theta_t, theta_dot_t, release.radius, s.braking_deceleration);
        if brake.separation_force >= 0.0 {
            return Err(PlanError::NoSeparation {
                deceleration: s.braking_deceleration,
                force: brake.separation_force,
            });
        }
        let z = model.value(&release);
        let target = Vector4::new(
            goal.x,
            goal.y,
            goal.phi + std::f64::consts::TAU * branches[best.branch].turns as f64,
            goal.y_dot,
        );
        let margins = Margins::from_array(std::array::from_fn(|k| x[l.margin(k)]));
        Ok(Plan {
            goal: *goal,
            flight_model: model.name(),
            release,
            turns: branches[best.branch].turns,
            branch: branches[best.branch].branch_name(),
            branch_slope: branches[best.branch].slope,
            theta0: spline.eval(0.0).0,
            release_time: spline.duration(),
            control_points,
            dt,
            margins,
            dense_margins: dense,
            objective: nlp.objective_value(x),
            goal_residual: (z - target).amax(),
            braking: brake,
            starts: s.starts,
            successful_starts: successful,
            start_objectives: outcomes
                .iter()
                .map(|o| {
                    if o.feasible && o.status == SqpStatus::Converged {
                        o.objective
                    } else {
                        f64::NAN
                    }
                })
                .collect(),
            sqp_iterations,
            qp_iterations,
        })
    }

    /// Runs every start on the planner's threads. Start k uses branch k mod (number of
    /// branches) and its own random generator; results are in start order.
    fn run_starts(&self, branches: &[ReleaseSolution], nlps: &[ThrowNlp]) -> Result<Vec<StartOutcome>, PlanError> {
        let starts: Vec<usize> = (0..self.settings.starts).collect();
        parallel::map(&starts, self.settings.threads, |&k| self.run_start(k, branches, nlps))
            .into_iter()
            .collect()
    }

    fn run_start(&self, k: usize, branches: &[ReleaseSolution], nlps: &[ThrowNlp]) -> Result<StartOutcome, PlanError> {
        let branch = k % branches.len();
        let nlp = &nlps[branch];
        let mut rng = rng_for(self.settings.seed, k);
        let x0 = initial_guess(&nlp.layout, self.cell, &self.settings, &branches[branch], &mut rng);
        let reduced = Substituted::new(nlp, nlp.substitutions());
        let result = sqp::solve(&reduced, &reduced.reduce(&nlp.rescale(&x0)), &self.solver.sqp)?;
        let x = nlp.unscale(&reduced.expand(&result.x));
        let feasible = result.max_violation <= 10.0 * self.solver.sqp.tol_feas;
        Ok(StartOutcome {
            branch,
            status: result.status,
            feasible,
            objective: nlp.objective_value(&x),
            violation: result.max_violation,
            iterations: result.iterations,
            qp_iterations: result.qp_iterations,
            x,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_model::IdealFlight;

    #[test]
    fn a_goal_planned_again_is_planned_on_the_curve_kept_for_it() {
        let cell = Cell::paper();
        let model = IdealFlight::new(&cell);
        let settings = PlannerSettings {
            starts: 4,
            ..PlannerSettings::default()
        };
        let planner = Planner::new(&cell, &model, settings).unwrap();
        let goal = Goal {
            x: 0.0,
            y: 0.4,
            phi: 150f64.to_radians(),
            y_dot: 0.0,
        };
        let first = planner.plan(&goal).unwrap();
        assert_eq!(planner.curves.lock().unwrap().len(), 1);
        assert_eq!(
            planner.plan(&goal).unwrap(),
            first,
            "the kept curve gives the traced one's plan"
        );
        assert_eq!(planner.curves.lock().unwrap().len(), 1);
        // Another landing point is traced and kept beside it; a NaN goal is refused first.
        let near = Goal { x: 0.001, ..goal };
        assert_ne!(planner.plan(&near).unwrap().release, first.release);
        assert_eq!(planner.curves.lock().unwrap().len(), 2);
        let nan = Goal {
            y_dot: f64::NAN,
            ..goal
        };
        assert!(planner.plan(&nan).is_err());
        assert_eq!(planner.curves.lock().unwrap().len(), 2);
    }

    #[test]
    fn a_goal_near_an_anchor_is_solved_on_the_anchor_curve_alone() {
        use throwcell_model::{PartShape, ReleaseFlight, ReleaseParams};
        let cell = Cell::paper();
        let settings = PlannerSettings {
            starts: 2,
            ..PlannerSettings::default()
        };
        let shape = PartShape::Rectangle {
            width: 0.06,
            height: 0.03,
        };
        let model =
            ReleaseFlight::new(&cell, &shape, &ReleaseParams::default(), settings.braking_deceleration).unwrap();
        let anchor = LandingPoint {
            x: 0.0,
            y: 0.4,
            y_dot: 0.0,
        };
        let planner = Planner::new(&cell, &model, settings)
            .unwrap()
            .with_anchors(vec![anchor]);
        let goal = Goal {
            x: 0.002,
            y: 0.398,
            phi: 50f64.to_radians(),
            y_dot: 0.0,
        };
        planner.plan_trying_first(&goal, Some(250.0)).unwrap();
        planner
            .plan_trying_first(&Goal { x: 0.001, ..goal }, Some(250.0))
            .unwrap();
        let at_anchor = Goal {
            x: anchor.x,
            y: anchor.y,
            ..goal
        };
        let planned = planner.plan_trying_first(&at_anchor, Some(250.0)).unwrap();
        // Asked again, the same goal gets the plan kept, the same to the bit.
        assert_eq!(planner.plans.lock().unwrap().len(), 3);
        assert_eq!(planner.plan_trying_first(&at_anchor, Some(250.0)), Ok(planned));
        assert_eq!(planner.plans.lock().unwrap().len(), 3);
        assert_eq!(
            planner.anchored.lock().unwrap().len(),
            1,
            "one curve traced, at the anchor"
        );
        assert!(planner.curves.lock().unwrap().is_empty(), "none at the goals");
        // A planner given the anchor's curves traced by another plans the same throw to the
        // bit, and traces none of its own.
        let traced = planner.trace_anchors();
        assert_eq!(traced.len(), planner.brakings().len());
        let given = Planner::new(&cell, &model, planner.settings.clone())
            .unwrap()
            .with_anchors(vec![anchor])
            .with_traced(traced);
        let (a, b) = (planner.plan(&goal).unwrap(), given.plan(&goal).unwrap());
        assert_eq!(a.control_points, b.control_points);
        assert_eq!(a.release.theta_dot.to_bits(), b.release.theta_dot.to_bits());
        assert!(given.curves.lock().unwrap().is_empty());
        assert_eq!(given.anchored.lock().unwrap().len(), planner.brakings().len());
    }
}
