//! Why a plan could not be made.

use crate::sqp::SqpError;
use throwcell_model::{CellError, ReachError};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A planner setting is out of range; `field` names it.
    #[error("planner setting {field}: {why}")]
    Settings { field: &'static str, why: String },
    /// The cell's parameters are unusable.
    #[error(transparent)]
    Cell(#[from] CellError),
    /// No admissible release state reaches the goal.
    #[error(transparent)]
    Unreachable(#[from] ReachError),
    /// Release states exist, but no start found a trajectory meeting every constraint.
    #[error("no trajectory satisfies the grasp and arm constraints ({starts} starts, least violation {least_violation:.3e})")]
    NoFeasiblePlan { starts: usize, least_violation: f64 },
    /// The configured braking does not make the part leave the arm.
    #[error("braking at {deceleration} rad/s² leaves N = {force:.3} N ≥ 0: the part would not separate")]
    NoSeparation { deceleration: f64, force: f64 },
    /// The configured braking needs more torque than the arm has.
    #[error("braking at {deceleration} rad/s² needs {needed:.2} N·m, beyond τ_max = {max:.2} N·m")]
    BrakingTorque { deceleration: f64, needed: f64, max: f64 },
    /// The SQP could not be set up.
    #[error("SQP: {0}")]
    Sqp(#[from] SqpError),
}

impl PlanError {
    /// A stable machine-readable name.
    pub fn kind(&self) -> &'static str {
        match self {
            PlanError::Settings { .. } => "settings",
            PlanError::Cell(_) => "cell",
            PlanError::Unreachable(e) => e.kind(),
            PlanError::NoFeasiblePlan { .. } => "no_feasible_plan",
            PlanError::NoSeparation { .. } => "no_separation",
            PlanError::BrakingTorque { .. } => "braking_torque",
            PlanError::Sqp(_) => "sqp",
        }
    }

    /// True where the goal cannot be reached by this cell (as opposed to bad input).
    pub fn is_unreachable(&self) -> bool {
        matches!(self, PlanError::Unreachable(e) if !matches!(e, ReachError::NonFiniteGoal { .. }))
            || matches!(self, PlanError::NoFeasiblePlan { .. } | PlanError::NoSeparation { .. })
    }
}
