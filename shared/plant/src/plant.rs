//! The plant: one arm, at most one part in play (a part in the air may go on in a plant of its
//! own, see `handover`), the nests and pallets with the parts placed in them, the floor and
//! the camera, advanced one control tick at a time.

use crate::camera::{Camera, MarkerFrame};
use crate::error::PlantError;
use crate::flight::FlightEvents;
use crate::kinds::PartBody;
use crate::motor::Motor;
use crate::nest::NestParams;
use crate::outline::Presentation;
use crate::params::{PartParams, PlantParams};
use crate::reading::ArmReading;
use crate::record::Trajectory;
use crate::scene::{PlacedPart, Placement, Scene};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The simulated cell. Time starts at 0 and advances only through [`Plant::step`].
pub struct Plant {
    pub(crate) params: PlantParams,
    pub(crate) scene: Scene,
    motor: Motor,
    pub(crate) camera: Camera,
    pub(crate) frame: Option<MarkerFrame>,
    pub(crate) ticks: u64,
    pub(crate) theta: f64,
    pub(crate) phi: f64,
    pub(crate) events: Option<FlightEvents>,
    pub(crate) trajectory: Trajectory,
    pub(crate) last: ArmReading,
    pub(crate) invalid_commands: u64,
    /// All nests, flat numbering.
    pub(crate) nests: Vec<NestParams>,
    /// The part in play (its body and its symmetry), once one was loaded or launched.
    pub(crate) kind: Option<(PartBody, u32)>,
    /// The parts resting in pallet nests.
    pub(crate) placed: Vec<PlacedPart>,
    /// The drive's last command, N·m, and since when it has had none, s.
    pub(crate) held: (f64, Option<f64>),
    /// Times the drive's watchdog stopped the arm.
    pub(crate) watchdog_stops: u64,
    /// Physics steps the last tick took.
    pub(crate) last_tick_steps: u32,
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

/// The steps of a tick in which the part leaves the arm, in units of the finest step (a tick
/// is `edge_steps_per_tick` units): `fine` while the part lifts off the plate, `touch` while
/// the plate then only touches it, one near a stopper's edge, and up to `slide` between, cut
/// as the part's corner approaches an edge.
struct ReleaseSteps {
    fine: u32,
    touch: u32,
    slide: u32,
    /// Length of a unit, s.
    unit_dt: f64,
    band: f64,
    liftoff: f64,
}

impl ReleaseSteps {
    fn new(solver: &crate::SolverParams, units: u32) -> Self {
        let fine = (units / solver.release_steps_per_tick.max(1)).max(1);
        ReleaseSteps {
            fine,
            touch: (units / solver.touch_steps_per_tick.max(1)).max(fine),
            slide: (units / solver.slide_steps_per_tick.max(1)).max(fine),
            unit_dt: solver.tick / f64::from(units),
            band: solver.edge_band,
            liftoff: solver.liftoff_time,
        }
    }
}

/// `angle` moved to within π of `near`, rad. The plant keeps its own: it is checked against
/// the planner's model (throwcell-model), so it does not depend on it.
fn unwrap(angle: f64, near: f64) -> f64 {
    let d = (angle - near + PI).rem_euclid(TAU) - PI;
    near + d
}

impl Plant {
    /// A cell with the arm at rest at θ = 0 and no part. Fails if a parameter is invalid.
    pub fn new(params: &PlantParams) -> Result<Plant, PlantError> {
        params.validate()?;
        let scene = Scene::build(params, 0.0, None, &[]);
        let camera = Camera::new(&params.camera, params.seed);
        Ok(Plant::assemble(params.clone(), scene, camera))
    }

    /// The plant of (checked) `params` holding `scene`, filmed by `camera`, at time 0 with the
    /// arm at rest at θ = 0, before any part, placement or command.
    pub(crate) fn assemble(params: PlantParams, scene: Scene, camera: Camera) -> Plant {
        let motor = Motor {
            tau_max: params.arm.tau_max,
            torque_constant_error: params.arm.torque_constant_error,
        };
        Plant {
            nests: params.all_nests(),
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
            kind: None,
            placed: Vec::new(),
            held: (0.0, None),
            watchdog_stops: 0,
            last_tick_steps: 0,
        }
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
        let body = self.params.part.body(Presentation::Upright);
        body.map_or((0.0, 0.0), |b| self.radius_range_of(&b))
    }

    /// [`Plant::radius_range`] for the part `body`.
    pub(crate) fn radius_range_of(&self, body: &PartBody) -> (f64, f64) {
        let (s, reach) = (&self.params.stoppers, self.params.arm.reach());
        let (lo, hi) = body.outline.resting_edge();
        let max = reach - hi - s.outer_clearance;
        let min = -reach - lo + s.inner_clearance + s.width;
        (min, max)
    }

    /// Puts the arm at rest at `theta0`, rad, with the part of [`PlantParams::part`] at rest
    /// on the plate, its centre of mass at `radius`, m, along the arm and its outer end against
    /// the outer stopper. Any previous part and its events are forgotten; the whole physics
    /// state is rebuilt (with the parts placed in pallet nests as fixed obstacles), so equal
    /// throws into equal cells give equal results whatever came before.
    pub fn load_part(&mut self, radius: f64, theta0: f64) -> Result<(), PlantError> {
        let part = self.params.part.clone();
        self.load_part_as(&part, Presentation::Upright, radius, theta0, None)
    }

    /// [`Plant::load_part`] with the part `part` (any kind) presented as `presentation`, thrown
    /// at the nest `target_nest` (flat index, [`PlantParams::all_nests`]), if given: the
    /// clearance is watched until the part enters that nest's mouth.
    pub fn load_part_as(
        &mut self,
        part: &PartParams,
        presentation: Presentation,
        radius: f64,
        theta0: f64,
        target_nest: Option<usize>,
    ) -> Result<(), PlantError> {
        let body = self.checked_part(part, presentation, target_nest)?;
        let (min, max) = self.radius_range_of(&body);
        if !(radius.is_finite() && (min..=max).contains(&radius)) {
            return Err(PlantError::RadiusOutOfRange { radius, min, max });
        }
        self.rebuild(theta0, Some((body, part.symmetry, Placement::Arm { radius })))?;
        self.events = Some(FlightEvents::new(self.time(), target_nest));
        Ok(())
    }

    /// `part` as presented, after checking it and the target nest's index.
    pub(crate) fn checked_part(
        &self,
        part: &PartParams,
        presentation: Presentation,
        target_nest: Option<usize>,
    ) -> Result<PartBody, PlantError> {
        crate::validate::check_part(part, &self.params, "part")?;
        if let Some(k) = target_nest.filter(|&k| k >= self.nests.len()) {
            let why = format!("there are {} nests", self.nests.len());
            return Err(PlantError::param("target_nest", k as f64, why));
        }
        part.body(presentation)
    }

    /// Puts the arm at rest at `theta0`, rad, without a part.
    pub fn reset(&mut self, theta0: f64) -> Result<(), PlantError> {
        self.rebuild(theta0, None)
    }

    /// Takes the part out of the cell (the arm keeps moving) and forgets its events; a part
    /// placed in a pallet nest stays there.
    pub fn remove_part(&mut self) {
        match self
            .scene
            .part
            .is_some_and(|(b, _)| self.scene.placed.iter().any(|(_, p)| *p == b))
        {
            true => self.scene.part = None,
            false => self.scene.remove_part(),
        }
        self.events = None;
        self.trajectory.clear();
        self.frame = None;
    }

    pub(crate) fn rebuild(&mut self, theta0: f64, part: Option<(PartBody, u32, Placement)>) -> Result<(), PlantError> {
        if !(theta0.is_finite() && theta0.abs() <= FRAC_PI_2) {
            return Err(PlantError::InvalidAngle { theta0 });
        }
        let placement = part.as_ref().map(|(_, _, p)| *p);
        self.scene = Scene::build(
            &self.params,
            theta0,
            part.as_ref().map(|(b, _, p)| (b, *p)),
            &self.placed,
        );
        self.kind = part.map(|(b, n, _)| (b, n));
        self.theta = theta0;
        self.phi = match placement {
            Some(Placement::Free { pose, .. }) => pose.rotation.angle(),
            _ => theta0,
        };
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

    /// Can the plate let go of the part on the arm within this tick, with the arm driven by
    /// `torque`, N·m? True when the plate's push that would keep the part on it, predicted from
    /// the arm's angular acceleration under `torque` (and the part's and the joint's loads),
    /// is no longer positive: the arm brakes so hard that the part's centre of mass would have
    /// to be pulled down onto the plate, so the part pivots on the outer stopper and lifts off.
    /// The stopper's friction may hold it a little longer, never less. The tick in which
    /// braking starts is thus taken in the finer steps of the release (see the crate's
    /// "Time stepping").
    fn plate_may_let_go(&self, torque: f64) -> bool {
        let Some((body, _)) = self.scene.part else {
            return false;
        };
        let arm = &self.scene.world.bodies[self.scene.arm];
        let (theta, theta_dot) = (arm.rotation().angle(), arm.angvel());
        let part = &self.scene.world.bodies[body];
        let (m, c) = (part.mass(), part.center_of_mass());
        let (sn, cs) = theta.sin_cos();
        // The part's centre of mass along the arm (u) and above the plate (w).
        let (u, w) = (cs * c.x + sn * c.y, -sn * c.x + cs * c.y);
        let g = self.params.gravity;
        let load = m * g * c.x + self.params.arm.viscous_friction * theta_dot;
        let theta_ddot = (torque - load) / (self.params.arm.inertia() + m * (u * u + w * w));
        // Along the plate's normal: the part's acceleration on the arm plus gravity's pull.
        theta_ddot * u - theta_dot * theta_dot * w + g * cs <= 0.0
    }

    /// Advances one control tick holding the torque command `tau_command`, N·m, in
    /// [`SolverParams::steps_per_tick`](crate::SolverParams) physics steps, or, while the part
    /// leaves the arm (from the tick in which the plate may let go of it under the braking
    /// torque until it is released), in steps that adapt to its contacts (see the crate's
    /// "Time stepping"): refined to `edge_steps_per_tick` while a corner of the part passes a
    /// stopper's edge and the contact there may still end; in a plant of its own
    /// ([`Plant::take_flight`]) whose part was still at the end of the last tick, in
    /// `rest_steps_per_tick`. A NaN or infinite command is treated as 0 and flagged in the
    /// reading; the command saturates at the drive's limit.
    pub fn step(&mut self, tau_command: f64) -> ArmReading {
        self.held = (tau_command, None);
        self.advance(tau_command)
    }

    /// Advances one control tick in which the drive got no command: it holds its last one
    /// until [`ArmParams::watchdog`](crate::ArmParams) has passed without any, then brakes the
    /// arm to rest at `watchdog_deceleration` (within the torque limit) and applies no torque
    /// once it rests ([`Plant::watchdog_stops`] counts the stops).
    pub fn step_uncommanded(&mut self) -> ArmReading {
        let a = &self.params.arm;
        let now = self.time();
        let since = *self.held.1.get_or_insert(now);
        if a.watchdog <= 0.0 || now + self.params.solver.tick - since < a.watchdog - 1e-12 {
            return self.advance(self.held.0);
        }
        if now - since < a.watchdog - 1e-12 {
            self.watchdog_stops += 1;
        }
        let w = self.last.theta_dot;
        let tick = self.params.solver.tick;
        // Brakes at the deceleration, or less in the last tick so as to end at rest.
        let decel = a.watchdog_deceleration.min(w.abs() / tick);
        let tau = -w.signum() * decel * a.inertia() + a.viscous_friction * w;
        self.advance(tau.clamp(-a.tau_max, a.tau_max))
    }

    /// The length of the next physics step while the part leaves the arm, in units of the
    /// finest step, at time `now`, s, `done` units into the tick, after a step in which a
    /// stopper pushed on the part or not (`stopper_pushed`).
    fn release_step(&self, s: &ReleaseSteps, now: f64, done: u32, stopper_pushed: bool) -> u32 {
        let within = |t: Option<f64>| t.is_none_or(|t| now - t < s.liftoff - 1e-12);
        let lifting = within(self.events.as_ref().and_then(|e| e.pressed));
        let touching = within(self.events.as_ref().and_then(|e| e.separation.plate));
        match self.scene.stopper_edge_approach() {
            // In the band while the contact may still end: the corner closes in, or the stopper
            // pushed in the last step. Past the edge it is free.
            Some((gap, closing)) if s.band > 0.0 && gap < s.band && (stopper_pushed || closing > 0.0) => 1,
            _ if lifting => s.fine,
            // On the tick's grid of these steps, so that none is cut short at its end (a shorter
            // step on a touching contact kicks the part).
            _ if touching => match done % s.touch {
                0 => s.touch,
                r => (s.touch - r).min(s.fine),
            },
            // Half the way to the band at the closing speed, at least one unit.
            Some((gap, closing)) if closing > 0.0 => {
                let room = 0.5 * (gap - s.band) / (closing * s.unit_dt);
                room.floor().clamp(1.0, f64::from(s.slide)) as u32
            }
            _ => s.slide,
        }
    }

    fn advance(&mut self, tau_command: f64) -> ArmReading {
        let out = self.motor.apply(tau_command);
        self.invalid_commands += u64::from(out.invalid);
        let start = self.time();
        let solver = &self.params.solver;
        let leaving = self.events.as_ref().is_some_and(|e| {
            e.leaving_arm(start, solver.physics_dt()) || (e.released_at.is_none() && self.plate_may_let_go(out.torque))
        });
        // A plant of its own (the arm fixed) whose part rests takes fewer, longer steps.
        let resting =
            self.scene.world.bodies[self.scene.arm].is_fixed() && self.events.as_ref().is_some_and(|e| e.still());
        let units = match (leaving, resting) {
            (true, _) => solver.edge_steps_per_tick.max(1),
            (false, true) => solver.rest_steps_per_tick.max(1),
            (false, false) => solver.steps_per_tick.max(1),
        };
        let steps = ReleaseSteps::new(solver, units);
        // A firm push of the plate, N (times a step's length: its impulse).
        let weight = self.scene.part.map_or(0.0, |(b, _)| self.scene.world.bodies[b].mass()) * self.params.gravity;
        let firm = solver.liftoff_push * weight;
        let unit_dt = steps.unit_dt;
        let friction = self.params.arm.viscous_friction;
        // Did a stopper push on the part in the last step (at the tick's start: taken so)?
        let mut stopper_pushed = true;
        let mut done = 0;
        self.last_tick_steps = 0;
        while done < units {
            let n = match leaving {
                false => 1,
                true => self.release_step(&steps, start + f64::from(done) * unit_dt, done, stopper_pushed),
            }
            .min(units - done);
            // The contact impulses of the last step start the solve of this one: scaled by the
            // ratio of the steps, they carry the contact forces over a change of step instead
            // of applying the last step's impulse over a step several times shorter or longer.
            let dt = f64::from(n) * unit_dt;
            let ip = &mut self.scene.world.integration_parameters;
            ip.warmstart_coefficient = dt / ip.dt;
            ip.dt = dt;
            let arm = &mut self.scene.world.bodies[self.scene.arm];
            let torque = out.torque - friction * arm.angvel();
            arm.reset_torques(false);
            arm.add_torque(torque, true);
            self.scene.world.step();
            done += n;
            self.last_tick_steps += 1;
            if let Some(events) = self.events.as_mut() {
                let contacts = self.scene.part_contacts(events.target);
                stopper_pushed = contacts.stopper;
                if let Some(gap) = contacts.obstacle_gap.filter(|_| events.watching()) {
                    events.note_clearance(gap);
                }
                events.physics_step(&contacts, start + f64::from(done) * unit_dt, firm * dt);
            }
        }
        self.ticks += 1;
        let time = self.time();
        let arm = &self.scene.world.bodies[self.scene.arm];
        self.theta = unwrap(arm.rotation().angle(), self.theta);
        let theta_dot = arm.angvel();
        if let Some((body, _)) = self.scene.part {
            self.phi = unwrap(self.scene.world.bodies[body].rotation().angle(), self.phi);
        }
        self.frame = None;
        if let (Some(state), Some(mut events)) = (self.part_state(), self.events.take()) {
            if events.landing.is_none() {
                self.trajectory.push(state);
            }
            let (reach, symmetry) = self.kind.as_ref().map_or((0.0, 1), |(b, n)| (b.outline.reach(), *n));
            if events.watching() {
                if let Some(gap) = self.scene.clearance(events.target) {
                    events.note_clearance(gap);
                }
                let (x, y) = (state.pose.x, state.pose.y);
                events.in_mouth = events.target.is_some_and(|k| self.nests[k].in_mouth(x, y, reach));
            }
            let landed = events.landing.is_some();
            events.tick(&state, &self.nests, reach, symmetry);
            if let Some(k) = events.landing.filter(|_| !landed).and_then(|l| l.nest()) {
                self.place(k);
            }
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
    use super::{unwrap, Plant};
    use crate::PlantParams;
    use std::f64::consts::TAU;

    #[test]
    fn without_commands_the_drive_holds_the_last_then_its_watchdog_stops_the_arm() {
        let params = PlantParams::default();
        let mut plant = Plant::new(&params).unwrap();
        plant.reset(-0.5).unwrap();
        for _ in 0..100 {
            plant.step(6.0);
        }
        let w0 = plant.arm().theta_dot;
        assert!(w0 > 5.0, "spun up to {w0} rad/s");
        // 19 ticks without a command: the last one holds, and the arm speeds up.
        for _ in 0..19 {
            plant.step_uncommanded();
        }
        assert!(plant.arm().theta_dot > w0 && plant.watchdog_stops() == 0);
        // Then the watchdog brakes it to rest at 100 rad/s², and no torque is applied.
        let w = plant.arm().theta_dot;
        let mut ticks = 0;
        while plant.arm().theta_dot.abs() > 1e-6 && ticks < 1000 {
            let r = plant.step_uncommanded();
            assert!(r.tau_applied.abs() <= params.arm.tau_max && r.theta < 1.5);
            ticks += 1;
        }
        assert_eq!(plant.watchdog_stops(), 1);
        let expected = w / params.arm.watchdog_deceleration / params.solver.tick;
        assert!(
            (ticks as f64 - expected).abs() < 0.05 * expected,
            "{ticks} ticks, {expected:.0} expected"
        );
        for _ in 0..100 {
            plant.step_uncommanded();
        }
        assert!(plant.arm().theta_dot.abs() < 1e-3 && plant.arm().tau_applied.abs() < 1e-3);
        // A command again: the drive follows it, and a later silence is a second stop.
        plant.step(1.0);
        assert!(plant.arm().tau_applied > 0.9);
        for _ in 0..30 {
            plant.step_uncommanded();
        }
        assert_eq!(plant.watchdog_stops(), 2);
    }

    #[test]
    fn unwrap_keeps_angles_continuous() {
        assert!((unwrap(-3.1, 3.1) - (TAU - 3.1)).abs() < 1e-12);
        assert!((unwrap(3.1, -3.1) - (3.1 - TAU)).abs() < 1e-12);
        assert!((unwrap(0.5, 4.0 * TAU) - (4.0 * TAU + 0.5)).abs() < 1e-9);
    }
}
