//! `plan/request` (cell → planner) and `plan/trajectory` (planner → servo): one throw's plan.

use iceoryx2::prelude::*;

use super::wire::wire_enum;
use super::{topic, wire_struct, Header};
use crate::topic::{check_at_most, check_finite, SampleError};
use crate::Delivery;

/// Control points a trajectory sample can carry.
pub const MAX_CONTROL_POINTS: usize = 32;
/// Spline segments n a trajectory sample can carry: a cubic B-spline over n segments has n + 3
/// control points.
pub const MAX_SEGMENTS: usize = MAX_CONTROL_POINTS - 3;
/// Intervals of the reachable band a refusal for orientation can carry.
pub const MAX_REACH_INTERVALS: usize = 8;

wire_struct! {
    /// A goal to plan a throw for. Topic `plan/request`, never dropped.
    #[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::PlanRequest")]
    pub struct PlanRequest {
        pub header: Header,
        /// The part to throw.
        pub part_id: u64,
        /// Goal z_d = (x m, y m, φ rad, ẏ m/s).
        pub goal: [f64; 4],
        /// [`PlanIntent`] code: 0 a throw, 1 a preview; the plan carries it on.
        #[code(PlanIntent)]
        pub intent: u32,
        /// The part's kind, an index into the cell's kinds (`[part]`, then `[[kinds]]`); the plan
        /// carries it on.
        pub kind: u32,
        /// How the part lies on the arm, an index into its kind's presentations; the plan carries
        /// it on.
        pub presentation: u32,
        pub _pad: u32,
        /// The braking deceleration to try first, rad/s², if it is one of the planner's (the one
        /// that reaches the goal by the scheduler's prediction); 0: the planner's own order.
        pub braking: f64,
    }
}

const _: () = assert!(size_of::<PlanRequest>() == 88);
topic!(PlanRequest, "plan/request", Delivery::Lossless);

impl PlanRequest {
    fn check(&self) -> Result<(), SampleError> {
        check_finite("plan/request", "goal", &self.goal)?;
        check_finite("plan/request", "braking", &[self.braking])?;
        check_at_most(
            "plan/request",
            "intent",
            self.intent,
            PlanIntent::MAX,
            PlanIntent::RANGE,
        )
    }
}

wire_enum! {
    /// What a plan is for.
    pub enum PlanIntent: u32 {
        /// The servo throws it.
        Throw = 0,
        /// Only its release state is wanted (the scheduler places a new goal among the learned
        /// ones with it): the servo never throws it.
        Preview = 1,
    }
}

wire_enum! {
    /// How planning ended; the codes are the planner's exit codes.
    pub enum PlanStatus: i32 {
        /// A trajectory was planned; every field of the sample is valid.
        Planned = 0,
        /// The planner failed internally.
        Internal = 1,
        /// The request was invalid.
        BadInput = 2,
        /// The goal is out of reach; the sample's [`PlanRefusal`] says why.
        OutOfReach = 3,
    }
}

wire_enum! {
    /// Why the planner made no plan: the wire code of `PlanTrajectory::refusal`. Codes 1–8 are
    /// the planner's limits and failures as numbered since the first release.
    pub enum PlanRefusal: u32 {
        /// No refusal: the trajectory was planned.
        None = 0,
        /// The nearest release needs the part farther out than the plate allows.
        RadiusBeyondArm = 1,
        /// The nearest release needs the part closer to the pivot than the plate allows.
        RadiusInsideHub = 2,
        /// The nearest release needs a release speed beyond θ̇_max.
        SpeedBeyondLimit = 3,
        /// The nearest release needs a release angle outside the joint's range.
        AngleBeyondLimit = 4,
        /// No ballistic flight from the arm reaches the goal at all.
        NoFlight = 5,
        /// Release states exist, but no trajectory meets every grasp and arm constraint.
        NoFeasiblePlan = 6,
        /// The braking after release would not make the part leave the arm.
        NoSeparation = 7,
        /// A goal coordinate is NaN or infinite.
        NonFiniteGoal = 8,
        /// The landing point is reachable, but not with the goal's orientation: the sample's
        /// reachable band ([`PlanTrajectory::reach`]) lists the orientations that are.
        OrientationOutOfReach = 9,
        /// The request names a kind of part, or a way it lies, that the cell does not have. (A
        /// request that fails its check never reaches the planner: its subscriber refuses it.)
        InvalidRequest = 10,
        /// The planner failed internally (its solver could not be set up, or its own settings are
        /// unusable).
        Internal = 11,
    }
}

impl PlanRefusal {
    /// The status a plan refused for this reason carries: the limits of the cell are
    /// [`PlanStatus::OutOfReach`], a bad goal or request [`PlanStatus::BadInput`].
    pub const fn status(self) -> PlanStatus {
        match self {
            PlanRefusal::None => PlanStatus::Planned,
            PlanRefusal::RadiusBeyondArm
            | PlanRefusal::RadiusInsideHub
            | PlanRefusal::SpeedBeyondLimit
            | PlanRefusal::AngleBeyondLimit
            | PlanRefusal::NoFlight
            | PlanRefusal::NoFeasiblePlan
            | PlanRefusal::NoSeparation
            | PlanRefusal::OrientationOutOfReach => PlanStatus::OutOfReach,
            PlanRefusal::NonFiniteGoal | PlanRefusal::InvalidRequest => PlanStatus::BadInput,
            PlanRefusal::Internal => PlanStatus::Internal,
        }
    }

    /// A stable machine-readable name, e.g. `orientation_out_of_reach` (the planner's error
    /// kinds).
    pub const fn name(self) -> &'static str {
        match self {
            PlanRefusal::None => "none",
            PlanRefusal::RadiusBeyondArm => "radius_beyond_arm",
            PlanRefusal::RadiusInsideHub => "radius_inside_hub",
            PlanRefusal::SpeedBeyondLimit => "speed_beyond_limit",
            PlanRefusal::AngleBeyondLimit => "angle_beyond_limit",
            PlanRefusal::NoFlight => "no_flight",
            PlanRefusal::NoFeasiblePlan => "no_feasible_plan",
            PlanRefusal::NoSeparation => "no_separation",
            PlanRefusal::NonFiniteGoal => "non_finite_goal",
            PlanRefusal::OrientationOutOfReach => "orientation_out_of_reach",
            PlanRefusal::InvalidRequest => "invalid_request",
            PlanRefusal::Internal => "internal",
        }
    }
}

wire_struct! {
    /// The planned motion of one throw, or why there is none. Topic `plan/trajectory`, never
    /// dropped.
    #[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::PlanTrajectory")]
    pub struct PlanTrajectory {
        pub header: Header,
        /// The part the plan is for.
        pub part_id: u64,
        /// [`PlanStatus`] code: 0 planned, 1 internal failure, 2 bad input, 3 out of reach.
        #[code(PlanStatus)]
        pub status: i32,
        /// [`PlanRefusal`] code when `status` is not 0 (which limit, which input), else 0.
        #[code(PlanRefusal)]
        pub refusal: u32,
        /// Spline segments n, 1..=29; `control` holds n + 3 valid points.
        pub segments: u32,
        /// Valid intervals in `reach`, 0..=8: set when the refusal is
        /// [`PlanRefusal::OrientationOutOfReach`], else 0.
        pub reach_intervals: u32,
        /// The request's [`PlanIntent`] code: the servo throws only plans of intent 0.
        #[code(PlanIntent)]
        pub intent: u32,
        /// The request's kind of part and its presentation.
        pub kind: u32,
        pub presentation: u32,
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
        /// The orientations the goal's landing point can be reached with, (min, max) in rad with
        /// min in [−π, π) and max ≥ min, sorted by min; entries past `reach_intervals` are ignored.
        pub reach: [[f64; 2]; MAX_REACH_INTERVALS],
    }
}

const _: () = assert!(size_of::<PlanTrajectory>() == 512);
topic!(PlanTrajectory, "plan/trajectory", Delivery::Lossless);

impl PlanTrajectory {
    /// The plan's status, `None` when the code is unknown.
    pub const fn status(&self) -> Option<PlanStatus> {
        PlanStatus::from_code(self.status)
    }

    /// What the plan is for, `None` when the code is unknown.
    pub const fn intent(&self) -> Option<PlanIntent> {
        PlanIntent::from_code(self.intent)
    }

    /// Why there is no plan ([`PlanRefusal::None`] for a plan), `None` when the code is unknown.
    pub const fn refusal(&self) -> Option<PlanRefusal> {
        PlanRefusal::from_code(self.refusal)
    }

    /// A refusal: its status and code, and the reachable band (empty unless the refusal is
    /// for orientation). The band keeps its first [`MAX_REACH_INTERVALS`] intervals.
    pub fn refuse(&mut self, refusal: PlanRefusal, band: &[[f64; 2]]) {
        self.status = refusal.status().code();
        self.refusal = refusal.code();
        let n = band.len().min(MAX_REACH_INTERVALS);
        self.reach = [[0.0; 2]; MAX_REACH_INTERVALS];
        self.reach[..n].copy_from_slice(&band[..n]);
        self.reach_intervals = n as u32;
    }

    /// The valid intervals of the reachable band, (min, max) rad; `None` when
    /// `reach_intervals` exceeds [`MAX_REACH_INTERVALS`].
    pub fn reach_band(&self) -> Option<&[[f64; 2]]> {
        let n = usize::try_from(self.reach_intervals).ok()?;
        self.reach.get(..n)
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

    /// A failed plan needs a known status and refusal and a finite reachable band; a planned
    /// one needs every number finite, 1..=29 segments and Δt > 0.
    fn check(&self) -> Result<(), SampleError> {
        const T: &str = "plan/trajectory";
        let out_of_range = |field, value, allowed| SampleError::OutOfRange {
            topic: T,
            field,
            value,
            allowed,
        };
        if self.intent().is_none() {
            return Err(out_of_range("intent", i64::from(self.intent), PlanIntent::RANGE));
        }
        match self.status() {
            None => Err(out_of_range("status", i64::from(self.status), PlanStatus::RANGE)),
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
            Some(_) => {
                if self.refusal().is_none() {
                    return Err(out_of_range("refusal", i64::from(self.refusal), PlanRefusal::RANGE));
                }
                let band = self
                    .reach_band()
                    .ok_or_else(|| out_of_range("reach_intervals", i64::from(self.reach_intervals), "0..=8"))?;
                check_finite(T, "reach", band.as_flattened())
            }
        }
    }
}
