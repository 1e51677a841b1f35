//! The release: the part's lift-off against the outer stopper, then free flight.
//!
//! The paper's model (eq 11) lets the part leave at the release instant with the arm's
//! velocity field and spin θ̇_t. On a real arm the part leaves because the arm brakes: the
//! plate drops away at once, but the part's lower outer edge still bears on the outer stopper.
//! The stopper pushes it below its centre of mass, with about the centripetal force m r θ̇²,
//! and robs it of spin until the part's corner clears the stopper's top, some 10 ms later.
//!
//! [`ReleaseFlight`] integrates that contact phase ([`contact`]): the part is a rigid body, the
//! arm follows the planned braking θ̈ = −β from (θ_t, θ̇_t) until it stops, and the plate and
//! both stoppers push on the part through stiff unilateral contacts with Coulomb friction. The
//! stoppers' top edges are rounded (a fraction of a millimetre), so that the outcome is a
//! smooth function of the release state. Once nothing has touched the part for a while it
//! flies ballistically, exactly as in eq (11). Its Jacobian is the ballistic flight's analytic
//! derivative in t_f and central differences of the contact phase in θ_t, θ̇_t and l_t.
//!
//! The fixed-step integration leaves a ripple of about 0.003° (rms, at most 0.01°) in φ as
//! the release state varies, and some 1e-6 m in position; [`FlightModel::resolution`] reports
//! about its largest: the landing curve's Newton stops there, and the inverse, which converges
//! in φ past it, accepts a crossing within it. Landing curves are traced on the plain step
//! grid ([`ReleaseFlight::plain_grid`], the model's [`FlightModel::tracer`]), at about 60% of the
//! cost and with about 0.1° (rms) of ripple; the inverse solves their crossings again under
//! the model itself.

mod contact;

pub use contact::PartBody;

use contact::ContactPhase;

use crate::cell::Cell;
use crate::flight::{FlightModel, FlightParams, Prediction};
use crate::shape::{PartShape, ShapeError};
use nalgebra::{Matrix4, Vector4};
use serde::{Deserialize, Serialize};

/// Central-difference steps of the Jacobian in θ_t (rad), θ̇_t (rad/s) and l_t (m).
pub const FD_STEPS: [f64; 3] = [5e-3, 5e-2, 2.5e-3];

/// `[release]` of the cell config: the stoppers and surfaces the part leaves from, and how
/// finely the contact phase is integrated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReleaseParams {
    /// Height of both stoppers above the plate, m (0.002). 0 gives the paper's instantaneous release.
    pub stopper_height: f64,
    /// Width of the stoppers along the arm, m (0.002).
    pub stopper_width: f64,
    /// Radius of the stoppers' top edges, m (2.5e-5): nearly sharp.
    pub stopper_edge_radius: f64,
    /// Coulomb friction of the stoppers against the part (0.4).
    pub stopper_friction: f64,
    /// Coulomb friction of the plate against the part (0.4).
    pub plate_friction: f64,
    /// Gap between the part's outer end and the outer stopper, m (0).
    pub outer_clearance: f64,
    /// Gap between the part's inner end and the inner stopper, m (0.001).
    pub inner_clearance: f64,
    /// Integration step of the contact phase, s (2e-5).
    pub step: f64,
    /// Natural frequency of a contact carrying the part's mass, Hz (2000): sets the stiffness.
    pub contact_frequency: f64,
    /// How long without contact ends the contact phase, s (0.001).
    pub quiet_time: f64,
    /// Longest contact phase integrated, s (0.1); a part still touching then has not separated.
    pub max_contact_time: f64,
}

impl Default for ReleaseParams {
    fn default() -> Self {
        ReleaseParams {
            stopper_height: 0.002,
            stopper_width: 0.002,
            stopper_edge_radius: 2.5e-5,
            stopper_friction: 0.4,
            plate_friction: 0.4,
            outer_clearance: 0.0,
            inner_clearance: 0.001,
            step: 2e-5,
            contact_frequency: 2000.0,
            quiet_time: 1e-3,
            max_contact_time: 0.1,
        }
    }
}

/// A release parameter no cell can have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReleaseError {
    /// The named parameter is NaN, infinite or outside its range.
    #[error("release.{name} = {value} is invalid: {why}")]
    Invalid {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
    /// The part's outline is unusable.
    #[error("part shape: {0}")]
    Shape(#[from] ShapeError),
    /// The part's convex hull has more corners than the contact phase handles.
    #[error("part shape: its convex hull has {0} vertices, at most {max} are supported", max = contact::MAX_VERTICES)]
    TooManyVertices(usize),
}

impl ReleaseParams {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ReleaseError> {
        let bad = |name, value, why| Err(ReleaseError::Invalid { name, value, why });
        let fields = [
            ("stopper_height", self.stopper_height),
            ("stopper_width", self.stopper_width),
            ("stopper_edge_radius", self.stopper_edge_radius),
            ("stopper_friction", self.stopper_friction),
            ("plate_friction", self.plate_friction),
            ("outer_clearance", self.outer_clearance),
            ("inner_clearance", self.inner_clearance),
        ];
        for (name, value) in fields {
            if !(value.is_finite() && value >= 0.0) {
                return bad(name, value, "must be a finite number ≥ 0");
            }
        }
        if self.stopper_height > 0.0 && self.stopper_edge_radius > 0.5 * self.stopper_height.min(self.stopper_width) {
            return bad(
                "stopper_edge_radius",
                self.stopper_edge_radius,
                "must be at most half the stopper's height and width",
            );
        }
        for (name, value, lo, hi) in [
            ("step", self.step, 1e-7, 1e-3),
            ("contact_frequency", self.contact_frequency, 10.0, 1e5),
            ("quiet_time", self.quiet_time, 1e-5, 0.1),
            ("max_contact_time", self.max_contact_time, 1e-3, 1.0),
        ] {
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return bad(name, value, "is outside its numerical range");
            }
        }
        if 2.0 * std::f64::consts::PI * self.contact_frequency * self.step > 0.3 {
            return bad(
                "step",
                self.step,
                "must keep 2π · contact_frequency · step ≤ 0.3 to integrate the contacts",
            );
        }
        Ok(())
    }
}

/// What the contact phase ended with, times from the release instant (braking onset).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// End of the last step in which the arm pushed on the part, s.
    pub time: f64,
    /// Did the part leave the arm within [`ReleaseParams::max_contact_time`]?
    pub separated: bool,
    /// The part when integration stopped, in free flight if `separated`.
    pub body: PartBody,
    /// When integration stopped, s.
    pub body_time: f64,
    /// Impulse the outer stopper gave the part, N·s.
    pub stopper_impulse: f64,
}

impl Separation {
    /// The part's spin once free, rad/s.
    pub fn spin(&self) -> f64 {
        self.body.omega
    }
}

/// The release model: contact phase against the stopper, then ballistic flight (eq 11).
#[derive(Debug, Clone, PartialEq)]
pub struct ReleaseFlight {
    phase: ContactPhase,
}

impl ReleaseFlight {
    /// The release of `cell`'s part, outline `shape`, braking at `braking` rad/s² after release.
    pub fn new(cell: &Cell, shape: &PartShape, params: &ReleaseParams, braking: f64) -> Result<Self, ReleaseError> {
        params.validate()?;
        if !(braking.is_finite() && braking > 0.0) {
            return Err(ReleaseError::Invalid {
                name: "braking",
                value: braking,
                why: "the braking deceleration must be a positive number",
            });
        }
        let phase = ContactPhase::new(cell, &shape.outline_about_com()?, params, braking)?;
        Ok(ReleaseFlight { phase })
    }

    /// The same model integrated on the plain step grid, without the finer parts of the steps
    /// in which a corner meets a stopper's edge: about 60% of the cost, with the grid's ripple in
    /// the outcome (about 0.1° rms, 0.3° peak to peak in φ).
    pub fn plain_grid(&self) -> ReleaseFlight {
        let mut m = self.clone();
        m.phase.substeps = 1;
        m
    }

    /// The contact phase from release state (θ_t, θ̇_t) with the part at `radius`.
    pub fn separation(&self, theta: f64, theta_dot: f64, radius: f64) -> Separation {
        self.phase.run(theta, theta_dot, radius)
    }

    /// z at `flight_time` after release, flying ballistically from the state that ended the
    /// contact phase (11).
    fn ballistic(&self, sep: &Separation, flight_time: f64) -> Vector4<f64> {
        let b = &sep.body;
        let t = flight_time - sep.body_time;
        let g = self.phase.gravity;
        Vector4::new(
            b.x + b.vx * t,
            b.y + b.vy * t - 0.5 * g * t * t,
            b.phi + b.omega * t,
            b.vy - g * t,
        )
    }
}

impl FlightModel for ReleaseFlight {
    fn name(&self) -> &'static str {
        "release"
    }

    fn predict(&self, u: &FlightParams) -> Prediction {
        let sep = self.separation(u.theta, u.theta_dot, u.radius);
        let z = self.ballistic(&sep, u.flight_time);
        let mut dz_du = Matrix4::zeros();
        // Central differences over the contact phase, with steps wide enough that the ripple
        // the fixed-step integration of the contacts leaves in the outcome does not show.
        for (k, h) in FD_STEPS.into_iter().enumerate() {
            let at = |sign: f64| {
                let mut v = [u.theta, u.theta_dot, u.radius];
                v[k] += sign * h;
                self.ballistic(&self.separation(v[0], v[1], v[2]), u.flight_time)
            };
            dz_du.set_column(k, &((at(1.0) - at(-1.0)) / (2.0 * h)));
        }
        let b = &sep.body;
        let t = u.flight_time - sep.body_time;
        dz_du.set_column(
            3,
            &Vector4::new(b.vx, b.vy - self.phase.gravity * t, b.omega, -self.phase.gravity),
        );
        Prediction { z, dz_du }
    }

    fn tracer(&self) -> Option<Box<dyn FlightModel>> {
        (self.phase.substeps > 1).then(|| Box::new(self.plain_grid()) as Box<dyn FlightModel>)
    }

    fn braking(&self) -> Option<f64> {
        Some(self.phase.braking)
    }

    fn with_braking(&self, deceleration: f64) -> Option<Box<dyn FlightModel>> {
        if !(deceleration.is_finite() && deceleration > 0.0) {
            return None;
        }
        let mut m = self.clone();
        m.phase.braking = deceleration;
        Some(Box::new(m))
    }

    fn value(&self, u: &FlightParams) -> Vector4<f64> {
        self.ballistic(&self.separation(u.theta, u.theta_dot, u.radius), u.flight_time)
    }

    fn path(&self, u: &FlightParams, times: &[f64]) -> Vec<Vector4<f64>> {
        // The contact phase does not depend on t_f: integrated once for the whole path.
        let sep = self.separation(u.theta, u.theta_dot, u.radius);
        times.iter().map(|&t| self.ballistic(&sep, t)).collect()
    }

    fn resolution(&self) -> Vector4<f64> {
        if self.phase.substeps > 1 {
            // About the integration's largest ripple: 2 µm, 2 µm, 0.02°, 0.01 mm/s.
            Vector4::new(2e-6, 2e-6, 0.02f64.to_radians(), 1e-5)
        } else {
            // A few times the plain grid's ripple: 0.05 mm, 0.05 mm, 0.3°, 0.5 mm/s.
            Vector4::new(5e-5, 5e-5, 0.3f64.to_radians(), 5e-4)
        }
    }
}

#[cfg(test)]
mod tests;
