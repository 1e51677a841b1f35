//! The planner's settings: the `[planner]` section of the cell configuration
//! ([`PlannerSettings`], with the checks it must pass for a cell) and the solver's internals,
//! which are not read from files ([`SolverSettings`]).

use crate::sqp::SqpSettings;
use serde::{Deserialize, Serialize};
use throwcell_model::grasp::{braking_torque_needed, hardest_braking};
use throwcell_model::{Cell, SearchOptions};

/// How the planner's solvers work: fixed in code, with defaults that reproduce the paper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// SQP of every start: loose, enough to rank the starts (default [`SolverSettings::coarse_sqp`]).
    pub sqp: SqpSettings,
    /// SQP that polishes the best start to full accuracy (default [`SqpSettings::default`]).
    pub polish: SqpSettings,
    /// How hard the release states for a goal are searched (default [`SearchOptions::default`]);
    /// its thread count is the planner's.
    pub search: SearchOptions,
}

impl SolverSettings {
    /// The SQP settings of the starts: f settled to 1e-6, steps to 1e-4, QPs to 1e-4 without
    /// iterative refinement, B diagonal (the margin problem's optima are vertices), no second
    /// QP for rows a step breaks by less than 0.5 (they join the next iteration), and rows
    /// within 1e-4 of their limits counted active in the KKT test that spares the last QP.
    pub fn coarse_sqp() -> SqpSettings {
        SqpSettings {
            tol_step: 1e-4,
            tol_objective: 1e-6,
            kkt_active: 1e-4,
            qp_tolerance: 1e-4,
            qp_refinement: false,
            working_set_slack: 0.5,
            quasi_newton: false,
            ..SqpSettings::default()
        }
    }
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            sqp: SolverSettings::coarse_sqp(),
            polish: SqpSettings::default(),
            search: SearchOptions::default(),
        }
    }
}

/// Which objective the planner maximises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// The paper's ½ dᵀ W d (eq 22). A convex function maximised: its optimum sits at the
    /// extreme that W favours (with W = I in SI units, the torque and speed margins).
    PaperQuadratic,
    /// The smallest of the six margins, each divided by its natural scale (m g for ΔN,
    /// m g max(l_A, l_B) for ΔM_A and ΔM_B, half the angle range, θ̇_max, τ_max): a well-posed
    /// robust choice. The speed margin at release is fixed by the goal and often the smallest,
    /// so 1% of the sum of the normalised margins is added to choose among the optima.
    MaxMinNormalized,
}

impl Objective {
    pub fn name(&self) -> &'static str {
        match self {
            Objective::PaperQuadratic => "paper_quadratic",
            Objective::MaxMinNormalized => "max_min_normalized",
        }
    }
}

/// `[planner]`: everything the planner needs beyond the cell, with the defaults for missing
/// fields. The solver's internals are not read from files ([`SolverSettings`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerSettings {
    /// n, number of B-spline segments (default 10).
    pub segments: usize,
    /// Δt_max, s (default 0.02).
    pub dt_max: f64,
    /// Smallest Δt considered, s (default 0.002).
    pub dt_min: f64,
    /// Diagonal of W for (ΔN, ΔM_A, ΔM_B, Δθ, Δθ̇, Δτ), SI units (default all 1).
    pub weights: [f64; 6],
    /// Default [`Objective::PaperQuadratic`].
    pub objective: Objective,
    /// Random initial guesses (default 32).
    pub starts: usize,
    /// Seed of the initial guesses (default 0).
    pub seed: u64,
    /// Worker threads; 0 takes the machine's parallelism (default 0). The result does not depend on it.
    pub threads: usize,
    /// Extra constraint points inside each segment, beyond the paper's knots (default 0).
    pub intermediate_points: usize,
    /// Samples per segment of the dense check between knots (default 40).
    pub dense_samples: usize,
    /// Deceleration of the arm after release, rad/s², tried first (default 250).
    pub braking_deceleration: f64,
    /// Where the release depends on the braking and the goal is out of reach at
    /// `braking_deceleration`: how many other decelerations to try, from the hardest within
    /// `braking_torque_fraction` of τ_max down to `braking_min` (default 4; 0 brakes only at
    /// `braking_deceleration`).
    pub braking_steps: usize,
    /// Softest of those decelerations, rad/s² (default 150).
    pub braking_min: f64,
    /// Share of τ_max the hardest braking may take (default 0.95).
    pub braking_torque_fraction: f64,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings {
            segments: 10,
            dt_max: 0.02,
            dt_min: 0.002,
            weights: [1.0; 6],
            objective: Objective::PaperQuadratic,
            starts: 32,
            seed: 0,
            threads: 0,
            intermediate_points: 0,
            dense_samples: 40,
            braking_deceleration: 250.0,
            braking_steps: 4,
            braking_min: 150.0,
            braking_torque_fraction: 0.95,
        }
    }
}

/// Why planner settings are unusable for a cell.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlannerSettingsError {
    /// A setting out of range; `field` names it (without the `planner.` prefix).
    #[error("{field}: {why}")]
    Invalid { field: &'static str, why: &'static str },
    /// `braking_deceleration` needs more torque than the arm has.
    #[error("braking at {deceleration} rad/s² needs {needed:.2} N·m, beyond τ_max = {max:.2} N·m")]
    BrakingTorque { deceleration: f64, needed: f64, max: f64 },
}

impl PlannerSettings {
    /// Checks every setting, and the brakings against `cell`'s torque limit.
    pub fn check(&self, cell: &Cell) -> Result<(), PlannerSettingsError> {
        let bad = |field, why| Err(PlannerSettingsError::Invalid { field, why });
        if self.segments < 2 {
            return bad("segments", "needs at least 2 segments");
        }
        if !(self.dt_max.is_finite() && self.dt_min.is_finite() && 0.0 < self.dt_min && self.dt_min < self.dt_max) {
            return bad("dt_max", "needs 0 < dt_min < dt_max");
        }
        if self.weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || self.weights.iter().all(|w| *w == 0.0) {
            return bad("weights", "must be finite, non-negative and not all zero");
        }
        if self.starts == 0 {
            return bad("starts", "needs at least one start");
        }
        if !(self.braking_deceleration.is_finite() && self.braking_deceleration > 0.0) {
            return bad("braking_deceleration", "must be a positive number");
        }
        if !(self.braking_min.is_finite() && self.braking_min > 0.0) {
            return bad("braking_min", "must be a positive number");
        }
        if !(self.braking_torque_fraction > 0.0 && self.braking_torque_fraction <= 1.0) {
            return bad("braking_torque_fraction", "must be in (0, 1]");
        }
        if self.braking_steps > 0 && self.braking_min > hardest_braking(cell, self.braking_torque_fraction) {
            return bad("braking_min", "exceeds the hardest braking the torque limit allows");
        }
        let needed = braking_torque_needed(cell, self.braking_deceleration);
        if needed > cell.arm.tau_max {
            return Err(PlannerSettingsError::BrakingTorque {
                deceleration: self.braking_deceleration,
                needed,
                max: cell.arm.tau_max,
            });
        }
        Ok(())
    }
}
