//! `plan/request` (cell → planner) and `plan/trajectory` (planner → servo): one throw's plan.

use iceoryx2::prelude::*;

use super::{topic, Header};
use crate::topic::{check_finite, SampleError};
use crate::Delivery;

/// Control points a trajectory sample can carry.
pub const MAX_CONTROL_POINTS: usize = 32;
/// Spline segments n a trajectory sample can carry: a cubic B-spline over n segments has n + 3
/// control points.
pub const MAX_SEGMENTS: usize = MAX_CONTROL_POINTS - 3;

/// A goal to plan a throw for. Topic `plan/request`, never dropped.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
#[repr(C)]
#[type_name("throwcell::PlanRequest")]
pub struct PlanRequest {
    pub header: Header,
    /// The part to throw.
    pub part_id: u64,
    /// Goal z_d = (x m, y m, φ rad, ẏ m/s).
    pub goal: [f64; 4],
    /// Cell time at which the part shall be at the goal, ns.
    pub goal_time_ns: u64,
}

const _: () = assert!(size_of::<PlanRequest>() == 72);
topic!(PlanRequest, "plan/request", Delivery::Lossless);

impl PlanRequest {
    fn check(&self) -> Result<(), SampleError> {
        check_finite("plan/request", "goal", &self.goal)
    }
}

/// How planning ended; the codes are the planner's exit codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(i32)]
pub enum PlanStatus {
    /// A trajectory was planned; every field of the sample is valid.
    Planned = 0,
    /// The planner failed internally.
    Internal = 1,
    /// The request was invalid.
    BadInput = 2,
    /// The goal is out of reach; `error_kind` names the limit.
    OutOfReach = 3,
}

impl PlanStatus {
    /// The status for its wire code, `None` for an unknown code.
    pub const fn from_code(code: i32) -> Option<Self> {
        match code {
            0 => Some(PlanStatus::Planned),
            1 => Some(PlanStatus::Internal),
            2 => Some(PlanStatus::BadInput),
            3 => Some(PlanStatus::OutOfReach),
            _ => None,
        }
    }

    /// The wire code.
    pub const fn code(self) -> i32 {
        self as i32
    }
}

/// The planned motion of one throw, or why there is none. Topic `plan/trajectory`, never
/// dropped.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
#[repr(C)]
#[type_name("throwcell::PlanTrajectory")]
pub struct PlanTrajectory {
    pub header: Header,
    /// The part the plan is for.
    pub part_id: u64,
    /// [`PlanStatus`] code: 0 planned, 1 internal failure, 2 bad input, 3 out of reach.
    pub status: i32,
    /// The planner's error kind when `status` is not 0 (which limit, which input), else 0.
    pub error_kind: u32,
    /// Spline segments n, 1..=29; `control` holds n + 3 valid points.
    pub segments: u32,
    pub _pad: u32,
    /// Knot spacing Δt, s.
    pub dt: f64,
    /// Start angle θ_0, rad.
    pub theta0: f64,
    /// B-spline control points θ̂_{−1} … θ̂_{n+1}, rad; entries past n + 3 are ignored.
    pub control: [f64; MAX_CONTROL_POINTS],
    /// Release state (θ_t rad, θ̇_t rad/s, radius l_t m, flight time t_f s).
    pub release: [f64; 4],
    /// Constant deceleration of the braking after release, rad/s².
    pub braking_deceleration: f64,
    /// Release time t_t after the start of the motion, s.
    pub release_time: f64,
}

const _: () = assert!(size_of::<PlanTrajectory>() == 368);
topic!(PlanTrajectory, "plan/trajectory", Delivery::Lossless);

impl PlanTrajectory {
    /// The plan's status, `None` when the code is unknown.
    pub const fn status(&self) -> Option<PlanStatus> {
        PlanStatus::from_code(self.status)
    }

    /// The n + 3 valid control points, rad; `None` when `segments` is not in 1..=29.
    pub fn control_points(&self) -> Option<&[f64]> {
        let n = usize::try_from(self.segments).ok()?;
        if !(1..=MAX_SEGMENTS).contains(&n) {
            return None;
        }
        self.control.get(..n + 3)
    }

    /// Fills `control` (and `segments`) from n + 3 control points; `false`, leaving the sample
    /// unchanged, unless 4..=32 points are given.
    pub fn set_control_points(&mut self, points: &[f64]) -> bool {
        if !(4..=MAX_CONTROL_POINTS).contains(&points.len()) {
            return false;
        }
        self.control = [0.0; MAX_CONTROL_POINTS];
        self.control[..points.len()].copy_from_slice(points);
        self.segments = (points.len() - 3) as u32;
        true
    }

    /// A failed plan only needs a known status; a planned one needs every number finite,
    /// 1..=29 segments and Δt > 0.
    fn check(&self) -> Result<(), SampleError> {
        const T: &str = "plan/trajectory";
        let out_of_range = |field, value, allowed| SampleError::OutOfRange {
            topic: T,
            field,
            value,
            allowed,
        };
        match self.status() {
            None => Err(out_of_range("status", i64::from(self.status), "0..=3")),
            Some(PlanStatus::Planned) => {
                let control = self
                    .control_points()
                    .ok_or_else(|| out_of_range("segments", i64::from(self.segments), "1..=29"))?;
                check_finite(T, "dt", &[self.dt])?;
                if self.dt <= 0.0 {
                    return Err(SampleError::Invalid {
                        topic: T,
                        field: "dt",
                        why: "must be > 0 s",
                    });
                }
                check_finite(T, "theta0", &[self.theta0])?;
                check_finite(T, "control", control)?;
                check_finite(T, "release", &self.release)?;
                check_finite(T, "braking_deceleration", &[self.braking_deceleration])?;
                check_finite(T, "release_time", &[self.release_time])
            }
            Some(_) => Ok(()),
        }
    }
}
