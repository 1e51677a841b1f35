//! The limits a release state must keep (the part on the plate, the joint's angle and speed),
//! and the error that says which one stops a goal, or which orientations its landing point
//! can be reached with instead.

use crate::cell::Cell;
use crate::flight::FlightParams;
use crate::orientation::{describe, PhiInterval};
use std::f64::consts::FRAC_PI_2;

/// Why no admissible release state reaches a goal.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReachError {
    /// A goal coordinate is NaN or infinite.
    #[error("goal {field} is not a finite number")]
    NonFiniteGoal { field: &'static str },
    /// The nearest solution needs the part farther out than the plate allows.
    #[error("the goal needs a throwing radius of {needed:.3} m, beyond the arm's {max:.3} m")]
    RadiusBeyondArm { needed: f64, max: f64 },
    /// The nearest solution needs the part closer to the pivot than the plate allows.
    #[error("the goal needs a throwing radius of {needed:.3} m, inside the smallest {min:.3} m")]
    RadiusInsideHub { needed: f64, min: f64 },
    /// The nearest solution needs a release speed beyond θ̇_max.
    #[error("the goal needs a release speed of {needed:.2} rad/s, beyond θ̇_max = {max:.2} rad/s")]
    SpeedBeyondLimit { needed: f64, max: f64 },
    /// The nearest solution needs a release angle outside the joint's range.
    #[error("the goal needs a release angle of {needed:.3} rad, outside [{min:.3}, {max:.3}] rad")]
    AngleBeyondLimit { needed: f64, min: f64, max: f64 },
    /// No ballistic flight from the arm reaches it at all.
    #[error("no release from the arm at any speed or radius reaches this goal")]
    NoFlight,
    /// The landing point is reachable, but not with this orientation.
    #[error(
        "φ {phi_deg:.0}° is out of reach at ({x}, {y}, ẏ {y_dot}): this cell reaches {}",
        describe(intervals)
    )]
    OrientationOutOfReach {
        phi_deg: f64,
        x: f64,
        y: f64,
        y_dot: f64,
        intervals: Vec<PhiInterval>,
    },
}

impl ReachError {
    /// A stable machine-readable name.
    pub fn kind(&self) -> &'static str {
        match self {
            ReachError::NonFiniteGoal { .. } => "non_finite_goal",
            ReachError::RadiusBeyondArm { .. } => "radius_beyond_arm",
            ReachError::RadiusInsideHub { .. } => "radius_inside_hub",
            ReachError::SpeedBeyondLimit { .. } => "speed_beyond_limit",
            ReachError::AngleBeyondLimit { .. } => "angle_beyond_limit",
            ReachError::NoFlight => "no_flight",
            ReachError::OrientationOutOfReach { .. } => "orientation_out_of_reach",
        }
    }
}

/// The largest relative excess of any limit, with the error naming it; `None` if admissible.
pub(crate) fn violation(cell: &Cell, u: &FlightParams) -> Option<(f64, ReachError)> {
    let a = &cell.arm;
    let (r_min, r_max) = (cell.radius_min(), cell.radius_max());
    let mut worst: Option<(f64, ReachError)> = None;
    let mut consider = |excess: f64, e: ReachError| {
        if excess > 0.0 && worst.as_ref().is_none_or(|w| excess > w.0) {
            worst = Some((excess, e));
        }
    };
    consider(
        (u.radius - r_max) / r_max,
        ReachError::RadiusBeyondArm {
            needed: u.radius,
            max: r_max,
        },
    );
    consider(
        (r_min - u.radius) / r_max,
        ReachError::RadiusInsideHub {
            needed: u.radius,
            min: r_min,
        },
    );
    consider(
        (u.theta_dot - a.theta_dot_max) / a.theta_dot_max,
        ReachError::SpeedBeyondLimit {
            needed: u.theta_dot,
            max: a.theta_dot_max,
        },
    );
    let angle = ReachError::AngleBeyondLimit {
        needed: u.theta,
        min: a.theta_min,
        max: a.theta_max,
    };
    consider((u.theta - a.theta_max).max(a.theta_min - u.theta) / FRAC_PI_2, angle);
    worst
}
