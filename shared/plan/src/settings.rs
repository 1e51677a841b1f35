//! Planner settings, with the defaults that reproduce the paper.

use crate::sqp::SqpSettings;
use serde::{Deserialize, Serialize};
use throwcell_model::InverseOptions;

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

/// Everything the planner needs beyond the cell. Deserialised (the `[planner]` section of the
/// cell configuration) with the defaults for missing fields; the solver internals are not
/// read from files.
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
    /// SQP of every start: loose, enough to rank the starts (default [`PlannerSettings::coarse_sqp`]).
    #[serde(skip)]
    pub sqp: SqpSettings,
    /// SQP that polishes the best start to full accuracy (default [`SqpSettings::default`]).
    #[serde(skip)]
    pub polish: SqpSettings,
    #[serde(skip)]
    pub inverse: InverseOptions,
}

impl PlannerSettings {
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
            sqp: PlannerSettings::coarse_sqp(),
            polish: SqpSettings::default(),
            inverse: InverseOptions::default(),
        }
    }
}
