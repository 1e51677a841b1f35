//! A throw driven open loop, as a calibrated servo would drive it: feed-forward on the plant's
//! true inertia, torque constant and friction plus PD, accelerating uniformly from rest to the
//! release state and then braking at a constant deceleration. For comparing models of the
//! part's release against the plant without the tracking errors of the cell's servo.

use crate::params::PlantParams;
use crate::plant::Plant;
use crate::reading::PartState;

/// Position and speed gains of the drive's PD, N·m/rad and N·m·s/rad.
const GAINS: (f64, f64) = (400.0, 12.0);

/// One throw: the release state it brakes from, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivenThrow {
    /// θ_t, arm angle at the start of braking, rad.
    pub theta: f64,
    /// θ̇_t, arm speed at the start of braking, rad/s.
    pub theta_dot: f64,
    /// Radius of the part's centre of mass, m.
    pub radius: f64,
    /// Braking deceleration, rad/s².
    pub braking: f64,
    /// Acceleration from rest up to the release state, rad/s².
    pub accel: f64,
}

/// What the plant did in one throw; times from the start of braking.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivenOutcome {
    /// The arm's angle and speed when braking started.
    pub theta: f64,
    pub theta_dot: f64,
    /// When the part left the arm, s.
    pub separation: f64,
    /// Its spin 2 ms later, rad/s.
    pub spin: f64,
    /// When `state` was taken, s: the requested flight time, or just before the part touched
    /// something if it did earlier.
    pub compare_time: f64,
    /// The part's true state then.
    pub state: PartState,
    /// The arm's mean deceleration from the start of braking to separation, rad/s².
    pub achieved_braking: f64,
}

impl DrivenThrow {
    /// Runs the throw on a fresh plant until `flight_time` s after the start of braking; `None`
    /// if the part cannot be loaded there or never leaves the arm.
    pub fn run(&self, params: &PlantParams, flight_time: f64) -> Option<DrivenOutcome> {
        let mut plant = Plant::new(params).ok()?;
        let tick = params.solver.tick;
        // Braking starts on a tick: the acceleration is adjusted to reach θ̇_t there.
        let brake_tick = (self.theta_dot / self.accel / tick).round().max(1.0) as usize;
        let t_brake = brake_tick as f64 * tick;
        let a = self.theta_dot / t_brake;
        let theta0 = self.theta - 0.5 * a * t_brake * t_brake;
        plant.load_part(self.radius, theta0).ok()?;
        let stop = self.theta_dot / self.braking;
        let reference = |t: f64| -> (f64, f64) {
            if t <= t_brake {
                (theta0 + 0.5 * a * t * t, a * t)
            } else {
                let s = (t - t_brake).min(stop);
                (
                    self.theta + self.theta_dot * s - 0.5 * self.braking * s * s,
                    self.theta_dot - self.braking * s,
                )
            }
        };
        let (m, d) = (params.part.mass, params.part.com_height());
        let inertia_part = params.part.inertia() + m * (self.radius * self.radius + d * d);
        let gain = 1.0 + params.arm.torque_constant_error;
        let mut reading = plant.arm();
        let mut at_brake = None;
        let mut speeds = Vec::new();
        let total = brake_tick + ((flight_time + 0.01) / tick).ceil() as usize;
        for k in 0..total {
            let t = k as f64 * tick;
            if k == brake_tick {
                at_brake = Some((reading.theta, reading.theta_dot, reading.time));
            }
            let (th, w) = reference(t);
            let alpha = (reference(t + tick).1 - w) / tick;
            let on_arm = plant.released_at().is_none();
            let (inertia, gravity) = if on_arm {
                let g = m * params.gravity * (self.radius * th.cos() - d * th.sin());
                (params.arm.inertia() + inertia_part, g)
            } else {
                (params.arm.inertia(), 0.0)
            };
            let ff = inertia * alpha + gravity + params.arm.viscous_friction * w;
            let tau = ff / gain + GAINS.0 * (th - reading.theta) + GAINS.1 * (w - reading.theta_dot);
            reading = plant.step(tau);
            speeds.push((reading.time, reading.theta_dot));
        }
        let (theta, theta_dot, t0) = at_brake?;
        let released = plant.released_at()?;
        let spin = plant.true_state_at_time(released + 2e-3)?.velocity.phi_dot;
        let compare_at = plant
            .touchdown_at()
            .map_or(t0 + flight_time, |t| (t - 2e-3).min(t0 + flight_time));
        let state = plant.true_state_at_time(compare_at)?;
        let &(t_sep, w_sep) = speeds.iter().find(|(t, _)| *t >= released)?;
        Some(DrivenOutcome {
            theta,
            theta_dot,
            separation: released - t0,
            spin,
            compare_time: compare_at - t0,
            state,
            achieved_braking: (theta_dot - w_sep) / (t_sep - t0),
        })
    }
}
