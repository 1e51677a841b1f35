//! The planner's settings: the `[planner]` section of the cell configuration
//! ([`PlannerSettings`], defined with the configuration) and the solver's internals, which are
//! not read from files ([`SolverSettings`]).

use crate::sqp::SqpSettings;
pub use throwcell_config::{Objective, PlannerSettings};
use throwcell_model::SearchOptions;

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
