//! The plant: one arm, at most one part, the nests, the floor and the camera, advanced one
//! control tick at a time.

use crate::camera::{Camera, MarkerFrame};
use crate::error::PlantError;
use crate::flight::FlightEvents;
use crate::motor::Motor;
use crate::params::PlantParams;
use crate::reading::ArmReading;
use crate::record::Trajectory;
use crate::scene::{Placement, Scene};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The simulated cell. Time starts at 0 and advances only through [`Plant::step`].
pub struct Plant {
    params: PlantParams,
    pub(crate) scene: Scene,
    motor: Motor,
    camera: Camera,
    pub(crate) frame: Option<MarkerFrame>,
    ticks: u64,
    theta: f64,
    pub(crate) phi: f64,
    pub(crate) events: Option<FlightEvents>,
    pub(crate) trajectory: Trajectory,
    pub(crate) last: ArmReading,
    pub(crate) invalid_commands: u64,
}

impl std::fmt::Debug for Plant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Plant")
            .field("time", &self.time())
            .field("arm", &self.last)
            .field("part", &self.part_state())
            .field("released_at", &self.released_at())
            .field("landing", &self.landing())
            .finish_non_exhaustive()
    }
}

/// `angle` moved to within π of `near`, rad.
fn unwrap(angle: f64, near: f64) -> f64 {
    let d = (angle - near + PI).rem_euclid(TAU) - PI;
    near + d
}

impl Plant {
    /// A cell with the arm at rest at θ = 0 and no part. Fails if a parameter is invalid.
    pub fn new(params: &PlantParams) -> Result<Plant, PlantError> {
        params.validate()?;
        let params = params.clone();
        let scene = Scene::build(&params, 0.0, None);
        let motor = Motor {
            tau_max: params.arm.tau_max,
            torque_constant_error: params.arm.torque_constant_error,
        };
        let camera = Camera::new(&params.camera, params.seed);
        Ok(Plant {
            params,
            scene,
            motor,
            camera,
            frame: None,
            ticks: 0,
            theta: 0.0,
            phi: 0.0,
            events: None,
            trajectory: Trajectory::default(),
            last: ArmReading {
                time: 0.0,
                theta: 0.0,
                theta_dot: 0.0,
                tau_applied: 0.0,
                saturated: false,
                invalid_command: false,
            },
            invalid_commands: 0,
        })
    }

    /// The parameters the plant was built with.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.ticks as f64 * self.params.solver.tick
    }

    /// Radii at which [`Plant::load_part`] accepts a part, m: the part's outer end on the plate
    /// (the outer stopper may sit on the plate's end) and the inner stopper on the plate.
    pub fn radius_range(&self) -> (f64, f64) {
        let (p, s, reach) = (&self.params.part, &self.params.stoppers, self.params.arm.reach());
        let max = reach - 0.5 * p.length - s.outer_clearance;
        let min = -reach + 0.5 * p.length + s.inner_clearance + s.width;
        (min, max)
    }

    /// Puts the arm at rest at `theta0`, rad, with the part at rest on the plate, its centre of
    /// mass at `radius`, m, along the arm and its outer end against the outer stopper. Any
    /// previous part and its events are forgotten; the whole physics state is rebuilt, so equal
    /// throws give equal results whatever came before.
    pub fn load_part(&mut self, radius: f64, theta0: f64) -> Result<(), PlantError> {
        let (min, max) = self.radius_range();
        if !(radius.is_finite() && (min..=max).contains(&radius)) {
            return Err(PlantError::RadiusOutOfRange { radius, min, max });
        }
        self.rebuild(theta0, Some(Placement { radius }))?;
        self.events = Some(FlightEvents::new(self.time()));
        Ok(())
    }

    /// Puts the arm at rest at `theta0`, rad, without a part.
    pub fn reset(&mut self, theta0: f64) -> Result<(), PlantError> {
        self.rebuild(theta0, None)
    }

    /// Takes the part out of the cell (the arm keeps moving) and forgets its events.
    pub fn remove_part(&mut self) {
        self.scene.remove_part();
        self.events = None;
        self.trajectory.clear();
        self.frame = None;
    }

    fn rebuild(&mut self, theta0: f64, placement: Option<Placement>) -> Result<(), PlantError> {
        if !(theta0.is_finite() && theta0.abs() <= FRAC_PI_2) {
            return Err(PlantError::InvalidAngle { theta0 });
        }
        self.scene = Scene::build(&self.params, theta0, placement);
        self.theta = theta0;
        self.phi = theta0;
        self.events = None;
        self.trajectory.clear();
        self.frame = None;
        self.last = ArmReading {
            time: self.time(),
            theta: theta0,
            theta_dot: 0.0,
            tau_applied: 0.0,
            saturated: false,
            invalid_command: false,
        };
        if placement.is_some() {
            if let Some(state) = self.part_state() {
                self.trajectory.push(state);
            }
        }
        Ok(())
    }

    /// Advances one control tick holding the torque command `tau_command`, N·m, in
    /// [`SolverParams::steps_per_tick`](crate::SolverParams) physics steps, or in the finer
    /// `release_steps_per_tick` while the part leaves the arm, refined to
    /// `edge_steps_per_tick` while a corner of the part passes a stopper's edge. A NaN or infinite command is
    /// treated as 0 and flagged in the reading; the command saturates at the drive's limit.
    pub fn step(&mut self, tau_command: f64) -> ArmReading {
        let out = self.motor.apply(tau_command);
        self.invalid_commands += u64::from(out.invalid);
        let start = self.time();
        let solver = &self.params.solver;
        let leaving = self
            .events
            .as_ref()
            .is_some_and(|e| e.leaving_arm(start, solver.physics_dt()));
        // The tick in units of the finest step; a step is `coarse` units, or one near a
        // stopper's edge while the part leaves the arm.
        let (units, coarse, band) = match leaving {
            true => {
                let fine = solver.edge_steps_per_tick.max(1);
                (fine, fine / solver.release_steps_per_tick.max(1), solver.edge_band)
            }
            false => (solver.steps_per_tick.max(1), 1, f64::NEG_INFINITY),
        };
        let unit_dt = solver.tick / f64::from(units);
        let friction = self.params.arm.viscous_friction;
        let mut done = 0;
        while done < units {
            let near_edge = band > 0.0 && self.scene.stopper_edge_gap().is_some_and(|gap| gap < band);
            let n = if near_edge { 1 } else { coarse.max(1).min(units - done) };
            self.scene.world.integration_parameters.dt = f64::from(n) * unit_dt;
            let arm = &mut self.scene.world.bodies[self.scene.arm];
            let torque = out.torque - friction * arm.angvel();
            arm.reset_torques(false);
            arm.add_torque(torque, true);
            self.scene.world.step();
            done += n;
            if let Some(events) = self.events.as_mut() {
                events.physics_step(&self.scene.part_contacts(), start + f64::from(done) * unit_dt);
            }
        }
        self.ticks += 1;
        let time = self.time();
        let arm = &self.scene.world.bodies[self.scene.arm];
        self.theta = unwrap(f64::from(arm.rotation().angle()), self.theta);
        let theta_dot = f64::from(arm.angvel());
        if let Some((body, _)) = self.scene.part {
            self.phi = unwrap(f64::from(self.scene.world.bodies[body].rotation().angle()), self.phi);
        }
        self.frame = None;
        if let (Some(state), Some(mut events)) = (self.part_state(), self.events.take()) {
            if events.landing.is_none() {
                self.trajectory.push(state);
            }
            let reach = 0.5 * self.params.part.length.hypot(self.params.part.height);
            events.tick(&state, &self.params.nests, reach);
            if events.in_flight() && self.camera.frame_due(time) {
                let p = state.pose;
                self.frame = Some(self.camera.capture(time, p.x, p.y, p.phi));
            }
            self.events = Some(events);
        }
        self.last = ArmReading {
            time,
            theta: self.theta,
            theta_dot,
            tau_applied: out.torque,
            saturated: out.saturated,
            invalid_command: out.invalid,
        };
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::unwrap;
    use std::f64::consts::TAU;

    #[test]
    fn unwrap_keeps_angles_continuous() {
        assert!((unwrap(-3.1, 3.1) - (TAU - 3.1)).abs() < 1e-12);
        assert!((unwrap(3.1, -3.1) - (3.1 - TAU)).abs() < 1e-12);
        assert!((unwrap(0.5, 4.0 * TAU) - (4.0 * TAU + 0.5)).abs() < 1e-9);
    }
}
