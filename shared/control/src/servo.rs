//! The servo's state machine: hold, throw, brake, return, safe stop.

use crate::limits::guard;
use crate::reference::{Quickest, ThrowReference};
use throwcell_model::{grasp, Cell};

/// What the servo is doing; returned with every command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Holding an angle at rest.
    Holding,
    /// Following the plan up to release.
    Tracking,
    /// Braking after release.
    Braking,
    /// Moving on the quickest path (home, or to a plan's start).
    Returning,
    /// Braking to rest after bad or stale input.
    SafeStop,
}

/// Gains and behaviour, with their defaults (the `[servo]` section of the cell configuration).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServoSettings {
    /// k_p, N·m/rad (600).
    pub kp: f64,
    /// k_d, N·m·s/rad (12).
    pub kd: f64,
    /// Home angle the arm returns to and holds, rad (−0.6).
    pub home: f64,
    /// Peak speed of a move between throws (home, or to a plan's start), rad/s (11, 88 % of
    /// the paper arm's θ̇_max): every move is the quickest within it and `move_accel`.
    pub move_speed: f64,
    /// Peak acceleration of such a move, rad/s² (240): with the arm's J_R of 0.06 kg·m²,
    /// 14.4 N·m of its 18, the rest left for the feedback.
    pub move_accel: f64,
    /// Deceleration of a safe stop, rad/s² (100).
    pub stop_deceleration: f64,
    /// Distance kept from the angle limits by the guard, rad (0.05).
    pub angle_margin: f64,
    /// Control period, s (0.001): each command is held until the next tick.
    pub tick: f64,
}

impl Default for ServoSettings {
    fn default() -> Self {
        ServoSettings {
            kp: 600.0,
            kd: 12.0,
            home: -0.6,
            move_speed: 11.0,
            move_accel: 240.0,
            stop_deceleration: 100.0,
            angle_margin: 0.05,
            tick: 1.0e-3,
        }
    }
}

/// Why a throw was not started.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServoError {
    #[error("plan rejected: {0}")]
    PlanRejected(String),
    #[error("a throw is in progress")]
    Busy,
}

/// One output of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Joint torque, N·m, inside every limit.
    pub tau: f64,
    pub mode: Mode,
}

#[derive(Debug, Clone, PartialEq)]
enum Phase {
    Holding {
        target: f64,
    },
    Throwing {
        start: f64,
        reference: ThrowReference,
        /// Past release: braking.
        released: bool,
    },
    Returning {
        start: f64,
        path: Quickest,
    },
    /// Braking to rest at `deceleration`, rad/s².
    SafeStop {
        deceleration: f64,
    },
}

/// How long the arm is held at the braking's end before it moves on, s: the feedback's time
/// to take up what the braking left.
const BRAKED_DWELL: f64 = 0.02;

/// The control law of the arm.
pub struct Servo {
    cell: Cell,
    settings: ServoSettings,
    phase: Phase,
    throws_done: u64,
    /// Where the return after the throw under way goes, when not home.
    return_target: Option<f64>,
}

impl Servo {
    /// A servo holding the home angle.
    pub fn new(cell: Cell, settings: ServoSettings) -> Self {
        Servo {
            phase: Phase::Holding { target: settings.home },
            cell,
            settings,
            throws_done: 0,
            return_target: None,
        }
    }

    /// What the servo is doing: the phase it is in, braking once a throw is past release.
    pub fn mode(&self) -> Mode {
        match &self.phase {
            Phase::Holding { .. } => Mode::Holding,
            Phase::Throwing { released: false, .. } => Mode::Tracking,
            Phase::Throwing { released: true, .. } => Mode::Braking,
            Phase::Returning { .. } => Mode::Returning,
            Phase::SafeStop { .. } => Mode::SafeStop,
        }
    }

    /// Throws completed (braked and returned home).
    pub fn throws_done(&self) -> u64 {
        self.throws_done
    }

    /// True while holding still, ready for the next throw.
    pub fn is_idle(&self) -> bool {
        matches!(self.phase, Phase::Holding { .. })
    }

    /// Moves to `theta` and holds it (e.g. the next plan's θ_0 before it starts): from rest,
    /// or, during a return, on from where the return's reference is. An arm that holds
    /// `theta` already, or is within 1 mrad of it, holds it at once.
    pub fn move_to(&mut self, now: f64, current: f64, theta: f64) -> Result<(), ServoError> {
        self.check_angle(theta)?;
        let path = match &self.phase {
            Phase::Holding { target } if *target == theta || (current - theta).abs() < 1e-3 => {
                self.phase = Phase::Holding { target: theta };
                return Ok(());
            }
            Phase::Holding { .. } => self.path(current, theta, 0.0),
            Phase::Returning { start, path } => {
                let (from, rate, _) = path.at(now - start);
                self.path(from, theta, rate)
            }
            Phase::Throwing { .. } | Phase::SafeStop { .. } => return Err(ServoError::Busy),
        };
        self.phase = Phase::Returning { start: now, path };
        Ok(())
    }

    /// Where the return after the throw under way goes: `theta` (the next plan's θ_0) instead
    /// of home. During a return, the return turns towards it ([`Servo::move_to`]).
    pub fn return_to(&mut self, now: f64, theta: f64) -> Result<(), ServoError> {
        self.check_angle(theta)?;
        match &self.phase {
            Phase::Throwing { .. } => {
                self.return_target = Some(theta);
                Ok(())
            }
            Phase::Returning { path, .. } if path.to == theta => Ok(()),
            Phase::Returning { .. } => self.move_to(now, f64::NAN, theta),
            Phase::Holding { .. } | Phase::SafeStop { .. } => Err(ServoError::Busy),
        }
    }

    /// The move between throws from `from`, moving at `rate`, to rest at `to`.
    fn path(&self, from: f64, to: f64, rate: f64) -> Quickest {
        let s = &self.settings;
        Quickest::from_motion(from, rate, to, s.move_speed, s.move_accel)
    }

    fn check_angle(&self, theta: f64) -> Result<(), ServoError> {
        let a = &self.cell.arm;
        if !(theta.is_finite() && a.theta_min < theta && theta < a.theta_max) {
            return Err(ServoError::PlanRejected(format!(
                "angle {theta} outside the arm's range"
            )));
        }
        Ok(())
    }

    /// Starts a throw at time `now`; the arm should be at rest at its θ_0.
    pub fn start(&mut self, now: f64, reference: ThrowReference) -> Result<(), ServoError> {
        if !self.is_idle() {
            return Err(ServoError::Busy);
        }
        reference.check(&self.cell).map_err(ServoError::PlanRejected)?;
        self.phase = Phase::Throwing {
            start: now,
            reference,
            released: false,
        };
        Ok(())
    }

    /// The torque for measured (θ, θ̇) at time `now`.
    pub fn update(&mut self, now: f64, theta: f64, theta_dot: f64) -> Command {
        if !(now.is_finite() && theta.is_finite() && theta_dot.is_finite()) {
            self.phase = Phase::SafeStop {
                deceleration: self.settings.stop_deceleration,
            };
            self.return_target = None;
            return Command {
                tau: 0.0,
                mode: Mode::SafeStop,
            };
        }
        let s = &self.settings;
        let cell = &self.cell;
        let (tau, mode) = match &mut self.phase {
            Phase::Holding { target } => {
                let target = *target;
                let ff = grasp::arm_torque(cell, target, 0.0, 0.0);
                (ff + s.kp * (target - theta) - s.kd * theta_dot, Mode::Holding)
            }
            Phase::Throwing {
                start,
                reference,
                released,
            } => {
                let t = now - *start;
                let t_t = reference.release_time();
                *released = t > t_t;
                let (th_r, w_r, a_r, on_arm) = reference.at(t);
                let ff = if !on_arm {
                    grasp::arm_torque(cell, th_r, w_r, a_r)
                } else if t + s.tick > t_t {
                    // The command is held past t_t: the planned braking gets its share of the
                    // tick, so the torque, and the throw, vary continuously with t_t.
                    let track = grasp::loads(cell, th_r, w_r, a_r, reference.radius).tau;
                    let (th_b, w_b, a_b) = reference.braking_start();
                    let f = ((t_t - t) / s.tick).clamp(0.0, 1.0);
                    f * track + (1.0 - f) * grasp::arm_torque(cell, th_b, w_b, a_b)
                } else {
                    grasp::loads(cell, th_r, w_r, a_r, reference.radius).tau
                };
                let tau = ff + s.kp * (th_r - theta) + s.kd * (w_r - theta_dot);
                let mode = if on_arm { Mode::Tracking } else { Mode::Braking };
                if t >= reference.release_time() + reference.braking_time() + BRAKED_DWELL {
                    let to = self.return_target.take().unwrap_or(s.home);
                    let path = Quickest::new(theta, to, s.move_speed, s.move_accel);
                    self.phase = Phase::Returning { start: now, path };
                    self.throws_done += 1;
                }
                (tau, mode)
            }
            Phase::Returning { start, path } => {
                let (th_r, w_r, a_r) = path.at(now - *start);
                let ff = grasp::arm_torque(cell, th_r, w_r, a_r);
                if now - *start >= path.duration {
                    self.phase = Phase::Holding { target: path.to };
                }
                (ff + s.kp * (th_r - theta) + s.kd * (w_r - theta_dot), Mode::Returning)
            }
            Phase::SafeStop { deceleration } => {
                let a = -theta_dot.signum() * deceleration.min(theta_dot.abs() / 1e-3);
                if theta_dot.abs() < 0.05 {
                    self.phase = Phase::Holding { target: theta };
                }
                (grasp::arm_torque(cell, theta, theta_dot, a), Mode::SafeStop)
            }
        };
        Command {
            tau: guard(cell, theta, theta_dot, tau, s.angle_margin),
            mode,
        }
    }

    /// The inputs went stale: brake to rest from the last known speed, at the safe stop's
    /// deceleration; a throw past its release goes on braking at its own, harder one, so that
    /// the part leaves the arm as planned and the arm rests sooner.
    pub fn stale(&mut self, theta: f64, theta_dot: f64) -> Command {
        let stop = self.settings.stop_deceleration;
        let deceleration = match &self.phase {
            Phase::Throwing {
                released: true,
                reference,
                ..
            } => reference.braking_deceleration.max(stop),
            Phase::SafeStop { deceleration } => *deceleration,
            _ => stop,
        };
        self.phase = Phase::SafeStop { deceleration };
        self.return_target = None;
        let w = if theta_dot.is_finite() { theta_dot } else { 0.0 };
        let a = -w.signum() * deceleration;
        let tau = grasp::arm_torque(&self.cell, theta, w, a);
        Command {
            tau: guard(&self.cell, theta, w, tau, self.settings.angle_margin),
            mode: Mode::SafeStop,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arm as a rigid body J θ̈ = τ − h (the servo's own model, integrated at 1 kHz).
    fn simulate(
        servo: &mut Servo,
        cell: &Cell,
        theta0: f64,
        seconds: f64,
        radius: Option<f64>,
    ) -> Vec<(f64, f64, f64)> {
        let (mut th, mut w) = (theta0, 0.0);
        let dt = 1e-3;
        let mut out = Vec::new();
        for k in 0..(seconds / dt) as usize {
            let t = k as f64 * dt;
            let c = servo.update(t, th, w);
            let (j, h) = match radius {
                Some(r) if servo.mode() == Mode::Tracking => {
                    let p = &cell.part;
                    (
                        cell.arm.inertia + p.inertia + p.mass * (r * r + p.d * p.d),
                        grasp::loads(cell, th, w, 0.0, r).tau,
                    )
                }
                _ => (cell.arm.inertia, grasp::arm_torque(cell, th, w, 0.0)),
            };
            w += (c.tau - h) / j * dt;
            th += w * dt;
            out.push((t, th, w));
        }
        out
    }

    fn paper_reference() -> ThrowReference {
        // A constant-acceleration throw: θ from −0.57 at rest to 0.36 rad at 9.3 rad/s in 0.2 s.
        let (dt, n) = (0.02, 10);
        let acc = 9.3 / 0.2;
        let th = |t: f64| -0.57 + 0.5 * acc * t * t;
        let control = (0..n + 3).map(|j| th((j as f64 - 1.0) * dt)).collect();
        ThrowReference {
            control,
            dt,
            braking_deceleration: 250.0,
            radius: 0.278,
        }
    }

    #[test]
    fn tracks_a_throw_brakes_and_returns_home() {
        let cell = Cell::paper();
        let mut servo = Servo::new(cell.clone(), ServoSettings::default());
        let r = paper_reference();
        let th0 = r.at(0.0).0;
        servo.start(0.0, r.clone()).unwrap();
        let run = simulate(&mut servo, &cell, th0, 1.5, Some(r.radius));
        let (_, th_t, w_t) = run[(r.release_time() / 1e-3) as usize - 1];
        let (rth, rw) = r.release_state();
        assert!(
            (th_t - rth).abs() < 0.01 && (w_t - rw).abs() < 0.1,
            "release {th_t} {w_t} vs {rth} {rw}"
        );
        let last = run.last().unwrap();
        assert!(
            (last.1 - ServoSettings::default().home).abs() < 0.01 && last.2.abs() < 0.05,
            "{last:?}"
        );
        assert_eq!(servo.throws_done(), 1);
        assert!(servo.is_idle());
    }

    #[test]
    fn the_command_is_continuous_in_the_release_time() {
        // t_t just before and just after the tick at 0.2 s: the tick's command barely changes,
        // though tracking and braking feed-forward differ by tens of N·m.
        let cell = Cell::paper();
        let command = |stretch: f64, t: f64| {
            let mut r = paper_reference();
            r.dt *= stretch;
            let (th, w, _, _) = r.at(t);
            let mut servo = Servo::new(cell.clone(), ServoSettings::default());
            servo.start(0.0, r).unwrap();
            servo.update(t, th, w).tau
        };
        for t in [0.199, 0.2, 0.2005] {
            let (before, after) = (command(1.0 - 1e-7, t), command(1.0 + 1e-7, t));
            assert!((before - after).abs() < 0.01, "at {t} s: {before} vs {after} N·m");
        }
        // Half a tick of braking is half the step from tracking to braking.
        let (track, half, brake) = (command(1.0, 0.1985), command(1.0, 0.1995), command(1.0, 0.2005));
        assert!(track > 0.0 && brake < -5.0, "{track} {brake}");
        assert!((half - 0.5 * (track + brake)).abs() < 0.5, "{track} {half} {brake}");
    }

    #[test]
    fn rejects_plans_outside_the_limits_or_while_busy() {
        let cell = Cell::paper();
        let mut servo = Servo::new(cell, ServoSettings::default());
        let mut bad = paper_reference();
        bad.control[12] = 5.0;
        assert!(matches!(servo.start(0.0, bad), Err(ServoError::PlanRejected(_))));
        let mut nan = paper_reference();
        nan.dt = f64::NAN;
        assert!(servo.start(0.0, nan).is_err());
        servo.start(0.0, paper_reference()).unwrap();
        assert_eq!(servo.start(0.0, paper_reference()), Err(ServoError::Busy));
    }

    #[test]
    fn a_stale_stop_past_release_goes_on_braking_as_planned() {
        let cell = Cell::paper();
        // The deceleration over the ticks after a stale stop at 0.2 s + `after` into the throw.
        let decel_after_stale = |after: f64| {
            let mut servo = Servo::new(cell.clone(), ServoSettings::default());
            servo.start(0.0, paper_reference()).unwrap();
            let (mut th, mut w, dt) = (-0.57, 0.0, 1e-3);
            let ticks = ((0.2 + after) / dt).round() as usize;
            for k in 0..ticks {
                let c = servo.update(k as f64 * dt, th, w);
                let r = paper_reference().radius;
                let (j, h) = match servo.mode() {
                    Mode::Tracking => {
                        let p = &cell.part;
                        let j = cell.arm.inertia + p.inertia + p.mass * (r * r + p.d * p.d);
                        (j, grasp::loads(&cell, th, w, 0.0, r).tau)
                    }
                    _ => (cell.arm.inertia, grasp::arm_torque(&cell, th, w, 0.0)),
                };
                w += (c.tau - h) / j * dt;
                th += w * dt;
            }
            let mode = servo.mode();
            let c = servo.stale(th, w);
            assert_eq!(c.mode, Mode::SafeStop);
            let (w0, mut w1) = (w, w);
            for k in 0..10 {
                let c = servo.update((ticks + k) as f64 * dt, th, w1);
                w1 += (c.tau - grasp::arm_torque(&cell, th, w1, 0.0)) / cell.arm.inertia * dt;
                th += w1 * dt;
            }
            (mode, (w0 - w1) / 0.01)
        };
        // Past release the arm brakes at the throw's 250 rad/s², not the safe stop's 100.
        let (mode, decel) = decel_after_stale(0.01);
        assert_eq!(mode, Mode::Braking);
        assert!((decel - 250.0).abs() < 5.0, "{decel}");
        // Before it (the part still on the arm), at the safe stop's.
        let (mode, decel) = decel_after_stale(-0.05);
        assert_eq!(mode, Mode::Tracking);
        assert!(
            (decel - ServoSettings::default().stop_deceleration).abs() < 5.0,
            "{decel}"
        );
    }

    #[test]
    fn nan_input_and_stale_input_stop_safely() {
        let cell = Cell::paper();
        let mut servo = Servo::new(cell.clone(), ServoSettings::default());
        let c = servo.update(0.0, f64::NAN, 0.0);
        assert_eq!(c.mode, Mode::SafeStop);
        let c = servo.stale(0.3, 8.0);
        assert!(c.tau < 0.0 && c.tau.abs() <= cell.arm.tau_max);
    }
}
