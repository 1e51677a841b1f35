//! Every bus topic as a JSON message: one `Serialize + JsonSchema` struct per topic, field by
//! field, with the paper's names and SI units (s, m, rad, rad/s, N·m). Codes come as their
//! names too (`mode`, `status`, `route`, …) so that a panel can show them.

use crate::num::{nums, Num};
use schemars::JsonSchema;
use serde::Serialize;
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmState, CameraMarkers, CellLanding, CellStatus, ConveyorPart, ConveyorRoute, FrameAck,
    Header, PalletSwapped, PlanRequest, PlanTrajectory, RecordAck, ThrowOutcome, ThrowStarted,
};

/// Nanoseconds as seconds.
pub fn seconds(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// The header every sample starts with.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct HeaderJson {
    /// The publisher's count of its samples, from 1.
    pub seq: u64,
    /// Cell time the sample was made, s.
    pub time: f64,
    /// Cell time the sample was made, ns.
    pub time_ns: u64,
    /// The throw (part id) the sample belongs to; 0 for none.
    pub throw_id: u64,
}

impl From<&Header> for HeaderJson {
    fn from(h: &Header) -> Self {
        HeaderJson {
            seq: h.seq,
            time: seconds(h.time_ns),
            time_ns: h.time_ns,
            throw_id: h.throw_id,
        }
    }
}

/// The name of a wire code, `"unknown"` when the code is none.
fn named<T: core::fmt::Debug>(code: Option<T>) -> String {
    code.map_or_else(|| "unknown".to_owned(), |c| format!("{c:?}"))
}

/// `arm/state`: the joint's measured state at one servo tick.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ArmStateJson {
    pub header: HeaderJson,
    pub tick: u64,
    /// θ, rad.
    pub theta: Num,
    /// θ̇, rad/s.
    pub theta_dot: Num,
    /// τ acting on the joint during the last tick, N·m.
    pub tau_applied: Num,
}

impl From<&ArmState> for ArmStateJson {
    fn from(s: &ArmState) -> Self {
        ArmStateJson {
            header: (&s.header).into(),
            tick: s.tick,
            theta: s.theta.into(),
            theta_dot: s.theta_dot.into(),
            tau_applied: s.tau_applied.into(),
        }
    }
}

/// `arm/command`: the torque the servo commands for one tick.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ArmCommandJson {
    pub header: HeaderJson,
    pub tick: u64,
    /// Commanded τ, N·m.
    pub tau: Num,
    /// Mode code: 0 hold, 1 tracking, 2 braking, 3 returning, 4 safe stop.
    pub mode_code: u32,
    pub mode: String,
}

impl From<&ArmCommand> for ArmCommandJson {
    fn from(s: &ArmCommand) -> Self {
        ArmCommandJson {
            header: (&s.header).into(),
            tick: s.tick,
            tau: s.tau.into(),
            mode_code: s.mode,
            mode: named(s.mode()),
        }
    }
}

/// `arm/load`: the next part loaded onto the arm.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ArmLoadJson {
    pub header: HeaderJson,
    pub part_id: u64,
    /// Radius of the part's centre of mass along the arm, m.
    pub radius: Num,
}

impl From<&ArmLoad> for ArmLoadJson {
    fn from(s: &ArmLoad) -> Self {
        ArmLoadJson {
            header: (&s.header).into(),
            part_id: s.part_id,
            radius: s.radius.into(),
        }
    }
}

/// `camera/markers`: the part's markers seen in one frame, cell frame, m.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct CameraMarkersJson {
    pub header: HeaderJson,
    pub frame: u64,
    /// The valid markers (x, y), m.
    pub markers: Vec<[Num; 2]>,
}

impl From<&CameraMarkers> for CameraMarkersJson {
    fn from(s: &CameraMarkers) -> Self {
        CameraMarkersJson {
            header: (&s.header).into(),
            frame: s.frame,
            markers: s.valid_markers().unwrap_or_default().iter().map(|m| nums(*m)).collect(),
        }
    }
}

/// `camera/ack`: the newest camera frame vision has taken in.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct FrameAckJson {
    pub header: HeaderJson,
    pub frame: u64,
}

impl From<&FrameAck> for FrameAckJson {
    fn from(s: &FrameAck) -> Self {
        FrameAckJson {
            header: (&s.header).into(),
            frame: s.frame,
        }
    }
}

/// `record/ack`: how far the recorder has read the fast topics, cell time, s.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct RecordAckJson {
    pub header: HeaderJson,
    pub state: f64,
    pub command: f64,
    pub markers: f64,
    pub frame_ack: f64,
}

impl From<&RecordAck> for RecordAckJson {
    fn from(s: &RecordAck) -> Self {
        RecordAckJson {
            header: (&s.header).into(),
            state: seconds(s.state_ns),
            command: seconds(s.command_ns),
            markers: seconds(s.markers_ns),
            frame_ack: seconds(s.frame_ack_ns),
        }
    }
}

/// `cell/status`: a process announces its state.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct CellStatusJson {
    pub header: HeaderJson,
    pub process: String,
    /// State code: 0 starting, 1 ready, 2 stopping, 3 done.
    pub state_code: u32,
    pub state: String,
}

impl From<&CellStatus> for CellStatusJson {
    fn from(s: &CellStatus) -> Self {
        CellStatusJson {
            header: (&s.header).into(),
            process: s.process_name().unwrap_or("?").to_owned(),
            state_code: s.state,
            state: named(s.state()),
        }
    }
}

/// `cell/landing`: the simulator's truth of one throw.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct CellLandingJson {
    pub header: HeaderJson,
    pub part_id: u64,
    pub thrown: bool,
    pub caught: bool,
    /// The nest it rests in (when caught).
    pub nest: u32,
    /// True z = (x m, y m, φ rad, ẏ m/s) at the goal time, when known.
    pub z_true: Option<[Num; 4]>,
    /// Rest pose (x m, y m, φ rad), φ of the kind's own frame.
    pub rest_pose: [Num; 3],
    pub frames_published: u32,
    /// Least clearance of the flight to everything in its way, m, when anything was.
    pub min_clearance: Option<Num>,
}

impl From<&CellLanding> for CellLandingJson {
    fn from(s: &CellLanding) -> Self {
        CellLandingJson {
            header: (&s.header).into(),
            part_id: s.part_id,
            thrown: s.was_thrown(),
            caught: s.is_caught(),
            nest: s.nest,
            z_true: s.truth().map(nums),
            rest_pose: nums(s.rest_pose),
            frames_published: s.frames_published,
            min_clearance: s.clearance().map(Num),
        }
    }
}

/// `conveyor/part`: a part reached the pick position.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ConveyorPartJson {
    pub header: HeaderJson,
    pub part_id: u64,
    pub kind: u32,
    pub presentation: u32,
    /// When it came onto the conveyor, cell time, s.
    pub on_conveyor: f64,
}

impl From<&ConveyorPart> for ConveyorPartJson {
    fn from(s: &ConveyorPart) -> Self {
        ConveyorPartJson {
            header: (&s.header).into(),
            part_id: s.part_id,
            kind: s.kind,
            presentation: s.presentation,
            on_conveyor: seconds(s.on_conveyor_ns),
        }
    }
}

/// `conveyor/route`: the scheduler's decision on a part.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ConveyorRouteJson {
    pub header: HeaderJson,
    pub part_id: u64,
    /// Route code: 0 throw, 1 recirculate, 2 reject.
    pub route_code: u32,
    pub route: String,
    /// The nest it is aimed at, if any.
    pub nest: Option<u32>,
}

impl From<&ConveyorRoute> for ConveyorRouteJson {
    fn from(s: &ConveyorRoute) -> Self {
        ConveyorRouteJson {
            header: (&s.header).into(),
            part_id: s.part_id,
            route_code: s.route,
            route: named(s.route()),
            nest: s.nest(),
        }
    }
}

/// `cell/pallet`: a full pallet was replaced by an empty one.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct PalletSwappedJson {
    pub header: HeaderJson,
    pub pallet_id: u32,
}

impl From<&PalletSwapped> for PalletSwappedJson {
    fn from(s: &PalletSwapped) -> Self {
        PalletSwappedJson {
            header: (&s.header).into(),
            pallet_id: s.pallet_id,
        }
    }
}

/// `plan/request`: a goal to plan a throw for.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct PlanRequestJson {
    pub header: HeaderJson,
    pub part_id: u64,
    /// Goal z_d = (x m, y m, φ rad, ẏ m/s).
    pub goal: [Num; 4],
    /// Intent code: 0 throw, 1 preview.
    pub intent: u32,
    pub kind: u32,
    pub presentation: u32,
    /// Braking deceleration to try first, rad/s² (0: the planner's order).
    pub braking: Num,
}

impl From<&PlanRequest> for PlanRequestJson {
    fn from(s: &PlanRequest) -> Self {
        PlanRequestJson {
            header: (&s.header).into(),
            part_id: s.part_id,
            goal: nums(s.goal),
            intent: s.intent,
            kind: s.kind,
            presentation: s.presentation,
            braking: s.braking.into(),
        }
    }
}

/// `plan/trajectory`: the planned motion of one throw, or why there is none.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct PlanTrajectoryJson {
    pub header: HeaderJson,
    pub part_id: u64,
    /// Status code: 0 planned, 1 internal, 2 bad input, 3 out of reach.
    pub status_code: i32,
    pub status: String,
    /// Why there is no plan (`none` for a plan).
    pub refusal: String,
    pub intent: u32,
    pub kind: u32,
    pub presentation: u32,
    /// Knot spacing Δt, s.
    pub dt: Num,
    /// Start angle θ_0, rad.
    pub theta0: Num,
    /// B-spline control points θ̂_{−1} … θ̂_{n+1}, rad (eq 12).
    pub control: Vec<Num>,
    /// Release angle θ_t, rad.
    pub theta_t: Num,
    /// Release speed θ̇_t, rad/s.
    pub theta_dot_t: Num,
    /// Release radius l_t, m.
    pub l_t: Num,
    /// Flight time t_f, s.
    pub t_f: Num,
    /// Braking deceleration after release, rad/s².
    pub braking_deceleration: Num,
    /// Release time t_t after the start of the motion, s.
    pub release_time: Num,
    /// Orientations the landing point can be reached with, (min, max) rad.
    pub reach: Vec<[Num; 2]>,
}

impl From<&PlanTrajectory> for PlanTrajectoryJson {
    fn from(s: &PlanTrajectory) -> Self {
        let [theta_t, theta_dot_t, l_t, t_f] = nums(s.release);
        PlanTrajectoryJson {
            header: (&s.header).into(),
            part_id: s.part_id,
            status_code: s.status,
            status: named(s.status()),
            refusal: s.refusal().map_or("unknown", |r| r.name()).to_owned(),
            intent: s.intent,
            kind: s.kind,
            presentation: s.presentation,
            dt: s.dt.into(),
            theta0: s.theta0.into(),
            control: s.control_points().unwrap_or_default().iter().map(|&c| Num(c)).collect(),
            theta_t,
            theta_dot_t,
            l_t,
            t_f,
            braking_deceleration: s.braking_deceleration.into(),
            release_time: s.release_time.into(),
            reach: s.reach_band().unwrap_or_default().iter().map(|r| nums(*r)).collect(),
        }
    }
}

/// `throw/started`: the servo began a throw.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ThrowStartedJson {
    pub header: HeaderJson,
    pub part_id: u64,
    /// Cell times of the motion's start, the release and the goal, s.
    pub start: f64,
    pub release: f64,
    pub goal: f64,
    pub kind: u32,
    pub presentation: u32,
}

impl From<&ThrowStarted> for ThrowStartedJson {
    fn from(s: &ThrowStarted) -> Self {
        ThrowStartedJson {
            header: (&s.header).into(),
            part_id: s.part_id,
            start: seconds(s.start_ns),
            release: seconds(s.release_ns),
            goal: seconds(s.goal_ns),
            kind: s.kind,
            presentation: s.presentation,
        }
    }
}

/// `throw/outcome`: the state z measured from the camera for one throw.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ThrowOutcomeJson {
    pub header: HeaderJson,
    /// Measured z = (x m, y m, φ rad, ẏ m/s) at the goal time (null unless fitted).
    pub z: [Num; 4],
    /// RMS position residual of the flight fit, m.
    pub residual_pos: Num,
    /// RMS angle residual of the flight fit, rad.
    pub residual_phi: Num,
    pub samples: u32,
    /// Status code: 0 fitted, 1 too few samples, 2 fit failed, 3 lost.
    pub status_code: u32,
    pub status: String,
    pub frames_received: u32,
}

impl From<&ThrowOutcome> for ThrowOutcomeJson {
    fn from(s: &ThrowOutcome) -> Self {
        ThrowOutcomeJson {
            header: (&s.header).into(),
            z: nums(s.z),
            residual_pos: s.residual_pos.into(),
            residual_phi: s.residual_phi.into(),
            samples: s.samples,
            status_code: s.status,
            status: named(s.status()),
            frames_received: s.frames_received,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_bus::topics::ThrowStatus;

    #[test]
    fn fields_keep_their_names_units_and_codes() {
        let s = ArmState {
            header: Header::new(3, 1_500_000_000, 7),
            tick: 1500,
            theta: -0.5,
            theta_dot: 2.0,
            tau_applied: 0.25,
        };
        let v = serde_json::to_value(ArmStateJson::from(&s)).unwrap();
        assert_eq!(v["header"]["time"], 1.5);
        assert_eq!(v["header"]["throw_id"], 7);
        assert_eq!(v["theta"], -0.5);
        assert_eq!(v["theta_dot"], 2.0);
        let o = ThrowOutcome {
            status: ThrowStatus::TooFewSamples.code(),
            z: [f64::NAN; 4],
            ..ThrowOutcome::default()
        };
        let v = serde_json::to_value(ThrowOutcomeJson::from(&o)).unwrap();
        assert_eq!(v["status"], "TooFewSamples");
        assert!(v["z"][0].is_null());
        let c = ArmCommand {
            mode: 99,
            ..ArmCommand::default()
        };
        assert_eq!(
            serde_json::to_value(ArmCommandJson::from(&c)).unwrap()["mode"],
            "unknown"
        );
    }

    #[test]
    fn a_plan_names_its_release_state() {
        let mut p = PlanTrajectory {
            release: [0.36, 9.32, 0.278, 0.24],
            dt: 0.05,
            ..PlanTrajectory::default()
        };
        assert!(p.set_control_points(&[0.0, 0.1, 0.2, 0.3, 0.4]));
        let v = serde_json::to_value(PlanTrajectoryJson::from(&p)).unwrap();
        assert_eq!(v["theta_dot_t"], 9.32);
        assert_eq!(v["control"].as_array().unwrap().len(), 5);
        assert_eq!(v["refusal"], "none");
    }
}
