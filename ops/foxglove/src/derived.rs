//! What the bridge works out of several topics: the arm's tracking of its plan with the
//! limits and margins (`arm/tracking`), and each throw's errors (`throw/errors`).

use crate::geometry::Geometry;
use crate::num::{nums, Num};
use crate::sample::Sample;
use crate::topics::seconds;
use schemars::JsonSchema;
use serde::Serialize;
use std::collections::BTreeMap;
use throwcell_bus::topics::{CellLanding, PlanStatus, PlanTrajectory, ThrowOutcome, ThrowStatus};
use throwcell_control::ThrowReference;
use throwcell_model::grasp::{arm_torque, loads};

/// `arm/tracking`: the measured θ, θ̇, τ against the plan's, with the arm's limits and the
/// margins left to them.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ArmTracking {
    /// Cell time, s.
    pub time: f64,
    /// The part being thrown; 0 between throws.
    pub part_id: u64,
    /// Measured θ (rad), θ̇ (rad/s), τ applied (N·m), τ commanded (N·m).
    pub theta: Num,
    pub theta_dot: Num,
    pub tau: Num,
    pub tau_command: Num,
    /// The plan's θ_r, θ̇_r and τ (eq 12 before release, braking after; τ by eq 20), while a
    /// throw is under way.
    pub theta_plan: Option<Num>,
    pub theta_dot_plan: Option<Num>,
    pub tau_plan: Option<Num>,
    /// θ − θ_r, rad.
    pub theta_error: Option<Num>,
    /// The plan's grasp loads while the part is on the arm: N (eq 1, > 0 holds the part),
    /// M_A and M_B (eqs 2–3), N, N·m.
    pub normal_force_plan: Option<Num>,
    pub moment_a_plan: Option<Num>,
    pub moment_b_plan: Option<Num>,
    /// θ_min, θ_max (eq 7), θ̇_max (eq 8), τ_max (eqs 9–10).
    pub theta_min: f64,
    pub theta_max: f64,
    pub theta_dot_max: f64,
    pub tau_max: f64,
    /// What is left to the limits: min(θ − θ_min, θ_max − θ), θ̇_max − |θ̇|, τ_max − |τ|.
    pub theta_margin: Num,
    pub theta_dot_margin: Num,
    pub tau_margin: Num,
}

/// One measurement's error from the goal: position (mm), angle (°, wrapped to ±180) and ẏ.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct ErrorNorms {
    /// |(x, y) − (x_d, y_d)|, mm.
    pub pos_mm: Num,
    /// φ − φ_d, degrees.
    pub phi_deg: Num,
    /// ẏ − ẏ_d, m/s.
    pub y_dot: Num,
}

impl ErrorNorms {
    fn of(z: [f64; 4], goal: [f64; 4]) -> ErrorNorms {
        let dphi = (z[2] - goal[2] + core::f64::consts::PI).rem_euclid(core::f64::consts::TAU) - core::f64::consts::PI;
        ErrorNorms {
            pos_mm: Num(1e3 * (z[0] - goal[0]).hypot(z[1] - goal[1])),
            phi_deg: Num(dphi.to_degrees()),
            y_dot: Num(z[3] - goal[3]),
        }
    }
}

/// `throw/errors`: a throw's goal, its measured and true z and their errors, and its fate.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ThrowErrors {
    /// Cell time, s.
    pub time: f64,
    pub part_id: u64,
    /// The goal planned for, z_d = (x m, y m, φ rad, ẏ m/s).
    pub goal: Option<[Num; 4]>,
    /// z measured by the camera's fit, and its error.
    pub z_measured: Option<[Num; 4]>,
    pub measured: Option<ErrorNorms>,
    /// z_true by the simulator, and its error.
    pub z_true: Option<[Num; 4]>,
    pub truth: Option<ErrorNorms>,
    /// `planned`, `caught`, `missed` or `unthrown`.
    pub fate: String,
}

/// What one throw is known by so far.
#[derive(Debug, Default, Clone, Copy)]
struct Throw {
    goal: Option<[f64; 4]>,
    plan: Option<PlanTrajectory>,
    outcome: Option<ThrowOutcome>,
    landing: Option<CellLanding>,
}

/// A derived message.
#[derive(Debug, Clone)]
pub enum Derived {
    Tracking(Box<ArmTracking>),
    Errors(Box<ThrowErrors>),
}

/// Works out the derived messages sample by sample.
#[derive(Debug)]
pub struct Deriver {
    geo: Geometry,
    throws: BTreeMap<u64, Throw>,
    /// The throw under way: its part, its reference, its start (cell ns) and kind.
    active: Option<(u64, ThrowReference, u64, u32, u32)>,
    tau_command: f64,
}

impl Deriver {
    pub fn new(geo: Geometry) -> Deriver {
        Deriver {
            geo,
            throws: BTreeMap::new(),
            active: None,
            tau_command: f64::NAN,
        }
    }

    /// Takes `sample` in; the derived message it makes, if any.
    pub fn take(&mut self, sample: &Sample) -> Option<Derived> {
        match sample {
            Sample::PlanRequest(r) => self.throw(r.part_id).goal = Some(r.goal),
            Sample::PlanTrajectory(p) if p.status() == Some(PlanStatus::Planned) && p.intent == 0 => {
                self.throw(p.part_id).plan = Some(*p);
            }
            Sample::ThrowStarted(s) => {
                let plan = self.throws.get(&s.part_id).and_then(|t| t.plan)?;
                let reference = ThrowReference {
                    control: plan.control_points()?.to_vec(),
                    dt: plan.dt,
                    braking_deceleration: plan.braking_deceleration,
                    radius: plan.release[2],
                };
                self.active = Some((s.part_id, reference, s.start_ns, s.kind, s.presentation));
            }
            Sample::ArmCommand(c) => self.tau_command = c.tau,
            Sample::ArmState(s) => {
                let t = self.tracking(s.header.time_ns, [s.theta, s.theta_dot, s.tau_applied]);
                return Some(Derived::Tracking(Box::new(t)));
            }
            Sample::ThrowOutcome(o) => {
                self.throw(o.header.throw_id).outcome = Some(*o);
                return Some(self.errors(o.header.throw_id, o.header.time_ns));
            }
            Sample::CellLanding(l) => {
                self.throw(l.part_id).landing = Some(*l);
                return Some(self.errors(l.part_id, l.header.time_ns));
            }
            _ => {}
        }
        None
    }

    fn throw(&mut self, id: u64) -> &mut Throw {
        self.throws.entry(id).or_default()
    }

    /// The tracking at cell time `ns` of the measured (θ, θ̇, τ).
    fn tracking(&mut self, ns: u64, [theta, theta_dot, tau]: [f64; 3]) -> ArmTracking {
        let arm = &self.geo.cell.arm;
        let mut t = ArmTracking {
            time: seconds(ns),
            part_id: 0,
            theta: Num(theta),
            theta_dot: Num(theta_dot),
            tau: Num(tau),
            tau_command: Num(self.tau_command),
            theta_plan: None,
            theta_dot_plan: None,
            tau_plan: None,
            theta_error: None,
            normal_force_plan: None,
            moment_a_plan: None,
            moment_b_plan: None,
            theta_min: arm.theta_min,
            theta_max: arm.theta_max,
            theta_dot_max: arm.theta_dot_max,
            tau_max: arm.tau_max,
            theta_margin: Num((theta - arm.theta_min).min(arm.theta_max - theta)),
            theta_dot_margin: Num(arm.theta_dot_max - theta_dot.abs()),
            tau_margin: Num(arm.tau_max - tau.abs()),
        };
        let Some((part, reference, start_ns, kind, presentation)) = &self.active else {
            return t;
        };
        let s = ns.saturating_sub(*start_ns) as f64 * 1e-9;
        if s > reference.release_time() + reference.braking_time() {
            self.active = None;
            return t;
        }
        let Some(p) = self.geo.presented(*kind, *presentation) else {
            return t;
        };
        let (th, w, a, on_arm) = reference.at(s);
        t.part_id = *part;
        t.theta_plan = Some(Num(th));
        t.theta_dot_plan = Some(Num(w));
        t.theta_error = Some(Num(theta - th));
        if on_arm {
            let l = loads(&p.cell, th, w, a, reference.radius);
            t.tau_plan = Some(Num(l.tau));
            t.normal_force_plan = Some(Num(l.n));
            t.moment_a_plan = Some(Num(l.m_a));
            t.moment_b_plan = Some(Num(l.m_b));
        } else {
            t.tau_plan = Some(Num(arm_torque(&p.cell, th, w, a)));
        }
        t
    }

    /// The errors of throw `id` as known at cell time `ns`.
    fn errors(&self, id: u64, ns: u64) -> Derived {
        let throw = self.throws.get(&id).copied().unwrap_or_default();
        let measured = throw
            .outcome
            .filter(|o| o.status() == Some(ThrowStatus::Fitted))
            .map(|o| o.z);
        let truth = throw.landing.and_then(|l| l.truth());
        let fate = match throw.landing {
            Some(l) if !l.was_thrown() => "unthrown",
            Some(l) if l.is_caught() => "caught",
            Some(_) => "missed",
            None => "planned",
        };
        Derived::Errors(Box::new(ThrowErrors {
            time: seconds(ns),
            part_id: id,
            goal: throw.goal.map(nums),
            z_measured: measured.map(nums),
            measured: measured.zip(throw.goal).map(|(z, g)| ErrorNorms::of(z, g)),
            z_true: truth.map(nums),
            truth: truth.zip(throw.goal).map(|(z, g)| ErrorNorms::of(z, g)),
            fate: fate.to_owned(),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_bus::topics::{ArmState, Header, PlanRequest, ThrowStarted};
    use throwcell_config::CellConfig;

    #[test]
    fn tracking_follows_the_plan_and_errors_are_taken_from_the_goal() {
        let mut d = Deriver::new(Geometry::from_config(&CellConfig::default()).unwrap());
        let goal = [-0.5, 0.05, 0.26, -2.5];
        d.take(&Sample::PlanRequest(PlanRequest {
            part_id: 3,
            goal,
            ..PlanRequest::default()
        }));
        let mut plan = PlanTrajectory {
            part_id: 3,
            dt: 0.1,
            braking_deceleration: 100.0,
            release: [0.4, 2.0, 0.24, 0.4],
            ..PlanTrajectory::default()
        };
        assert!(plan.set_control_points(&[0.0, 0.0, 0.0, 0.2, 0.4]));
        d.take(&Sample::PlanTrajectory(plan));
        d.take(&Sample::ThrowStarted(ThrowStarted {
            part_id: 3,
            start_ns: 1_000_000_000,
            ..ThrowStarted::default()
        }));
        let at = |ns, theta| {
            Sample::ArmState(ArmState {
                header: Header::new(1, ns, 3),
                theta,
                ..ArmState::default()
            })
        };
        let Some(Derived::Tracking(t)) = d.take(&at(1_100_000_000, 0.05)) else {
            panic!()
        };
        assert_eq!(t.part_id, 3);
        let theta_plan = t.theta_plan.and_then(Num::finite).unwrap();
        assert!((t.theta_error.unwrap().0 - (0.05 - theta_plan)).abs() < 1e-12);
        assert!(t.normal_force_plan.is_some() && t.tau_plan.is_some());
        assert!(t.theta_margin.0 > 0.0 && t.tau_max > 0.0);
        // Long after the braking the arm tracks no plan.
        let Some(Derived::Tracking(t)) = d.take(&at(9_000_000_000, 0.4)) else {
            panic!()
        };
        assert_eq!((t.part_id, t.theta_plan.is_none()), (0, true));

        let z = [-0.501, 0.05, 0.26 + 1f64.to_radians(), -2.4];
        let outcome = ThrowOutcome {
            header: Header::new(1, 2_000_000_000, 3),
            z,
            ..ThrowOutcome::default()
        };
        let Some(Derived::Errors(e)) = d.take(&Sample::ThrowOutcome(outcome)) else {
            panic!()
        };
        let m = e.measured.unwrap();
        assert!((m.pos_mm.0 - 1.0).abs() < 1e-9 && (m.phi_deg.0 - 1.0).abs() < 1e-9);
        assert!((m.y_dot.0 - 0.1).abs() < 1e-9);
        assert_eq!((e.fate.as_str(), e.truth.is_none()), ("planned", true));
    }
}
