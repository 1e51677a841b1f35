//! An open-loop throw for the tests: constant acceleration from rest up to the release speed,
//! then constant braking to rest, tracked by feed-forward plus PD.

use throwcell_plant::{Plant, PlantParams};

/// One throw.
#[derive(Debug, Clone, Copy)]
pub struct Throw {
    /// Radius of the part's centre of mass, m.
    pub radius: f64,
    /// Start angle, rad.
    pub theta0: f64,
    /// Acceleration, rad/s².
    pub accel: f64,
    /// Speed at which braking starts, rad/s.
    pub release_speed: f64,
    /// Braking deceleration, rad/s² (positive).
    pub brake: f64,
}

impl Throw {
    /// Time at which braking starts, s after the start of the throw.
    pub fn brake_start(&self) -> f64 {
        self.release_speed / self.accel
    }

    /// Reference (θ, θ̇, θ̈) at `t`, s after the start.
    pub fn reference(&self, t: f64) -> (f64, f64, f64) {
        let t1 = self.brake_start();
        let t2 = t1 + self.release_speed / self.brake;
        let th1 = self.theta0 + 0.5 * self.accel * t1 * t1;
        if t < t1 {
            (self.theta0 + 0.5 * self.accel * t * t, self.accel * t, self.accel)
        } else if t < t2 {
            let s = t - t1;
            (
                th1 + self.release_speed * s - 0.5 * self.brake * s * s,
                self.release_speed - self.brake * s,
                -self.brake,
            )
        } else {
            let s = t2 - t1;
            (th1 + self.release_speed * s - 0.5 * self.brake * s * s, 0.0, 0.0)
        }
    }

    /// Torque command held over the tick [t, t + tick] for the arm reading (θ, θ̇) at `t`:
    /// feed-forward on the nominal model (J_R 0.06 kg·m², the part's 29 g block while it is on
    /// the arm) with the reference acceleration averaged over the tick, so that the command
    /// varies smoothly with the profile, plus PD on the reference at `t`.
    pub fn command(&self, t: f64, tick: f64, theta: f64, theta_dot: f64, part_on_arm: bool) -> f64 {
        let (th, w, _) = self.reference(t);
        let a = (self.reference(t + tick).1 - w) / tick;
        let (m, d, g) = (0.029, 0.015, 9.81);
        let r = self.radius;
        let mut inertia = 0.06;
        let mut gravity = 0.0;
        if part_on_arm {
            inertia += m * (0.06f64.powi(2) + 0.03f64.powi(2)) / 12.0 + m * (r * r + d * d);
            gravity = m * g * (r * th.cos() - d * th.sin());
        }
        let (kp, kd) = (400.0, 12.0);
        inertia * a + gravity + kp * (th - theta) + kd * (w - theta_dot)
    }
}

/// What a throw produced.
pub struct Outcome {
    /// The plant after the throw (for its trajectory and events).
    pub plant: Plant,
    /// Absolute time at which braking started, s.
    pub brake_time: f64,
}

/// Runs `throw` on a fresh plant for `duration`, s (stopping early once the part landed).
pub fn run(params: &PlantParams, throw: &Throw, duration: f64) -> Outcome {
    let mut plant = Plant::new(params).expect("valid parameters");
    run_on(&mut plant, throw, duration);
    let brake_time = throw.brake_start();
    Outcome { plant, brake_time }
}

/// Runs `throw` on `plant` (which it loads) for `duration`, s; returns the brake time, s.
pub fn run_on(plant: &mut Plant, throw: &Throw, duration: f64) -> f64 {
    plant.load_part(throw.radius, throw.theta0).expect("part fits");
    let start = plant.time();
    let tick = plant.params().solver.tick;
    let mut reading = plant.arm();
    let n = (duration / tick).round() as usize;
    for _ in 0..n {
        let t = reading.time - start;
        let on = plant.released_at().is_none();
        let tau = throw.command(t, tick, reading.theta, reading.theta_dot, on);
        reading = plant.step(tau);
        if plant.landing().is_some() {
            break;
        }
    }
    start + throw.brake_start()
}

/// Runs `throw` with `part` (any kind) on a fresh plant for `duration`, s.
pub fn run_part(params: &PlantParams, part: &throwcell_plant::PartParams, throw: &Throw, duration: f64) -> Outcome {
    let mut plant = Plant::new(params).expect("valid parameters");
    let presentation = throwcell_plant::Presentation::Upright;
    plant
        .load_part_as(part, presentation, throw.radius, throw.theta0, None)
        .expect("part fits");
    fly(&mut plant, throw, duration);
    Outcome {
        plant,
        brake_time: throw.brake_start(),
    }
}

/// Drives the loaded `plant` through `throw` for `duration`, s (until it lands).
fn fly(plant: &mut Plant, throw: &Throw, duration: f64) {
    let start = plant.time();
    let tick = plant.params().solver.tick;
    let mut reading = plant.arm();
    for _ in 0..(duration / tick).round() as usize {
        let on = plant.released_at().is_none();
        reading = plant.step(throw.command(reading.time - start, tick, reading.theta, reading.theta_dot, on));
        if plant.landing().is_some() {
            break;
        }
    }
}
