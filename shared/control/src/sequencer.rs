//! The throw sequencer: the servo's side of each throw, around the control law.
//!
//! Plans queue up. For each: move the arm to the plan's start θ_0 (the quickest move), ask for the
//! part once the arm rests there, let it settle, start the throw, and follow it through release,
//! braking and the return: home, or straight to the next plan's start once one is queued
//! (turning a return home under way towards it). A move that ends short of the start (a safe stop interrupted
//! it, or something in the cell holds the arm) is tried again up to
//! [`SequencerSettings::start_retries`] times; then the throw is abandoned.
//!
//! [`Sequencer::update`] is one 1 kHz tick: cell time and the measured (θ, θ̇) in, the torque out,
//! with what happened as [`Event`]s for the process to publish. No clock reads, no I/O; it
//! allocates only when an event is pushed.

use std::collections::VecDeque;

use crate::reference::ThrowReference;
use crate::servo::{Command, Servo, ServoSettings};
use throwcell_model::Cell;

/// One plan as the sequencer takes it.
#[derive(Debug, Clone, PartialEq)]
pub struct ThrowPlan {
    /// The part to throw.
    pub part: u64,
    pub reference: ThrowReference,
    /// t_f: from release to the goal, s.
    pub flight_time: f64,
}

/// Tolerances and timings of the sequence, with their defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SequencerSettings {
    /// Time the part is given to settle on the arm after it was loaded, s (0.05).
    pub settle: f64,
    /// |θ − θ_0| under which the arm is at the start, rad (2e-3).
    pub start_tolerance: f64,
    /// |θ̇| under which the arm is at rest, rad/s (0.02).
    pub rest_speed: f64,
    /// Moves to a plan's start tried again before the throw is abandoned (3).
    pub start_retries: u32,
}

impl Default for SequencerSettings {
    fn default() -> Self {
        SequencerSettings {
            settle: 0.05,
            start_tolerance: 2e-3,
            rest_speed: 0.02,
            start_retries: 3,
        }
    }
}

/// What happened during a tick, for the process to publish or log.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The plan cannot be executed: outside the arm's limits or malformed.
    Refused { part: u64, why: String },
    /// The arm moves to the plan's start.
    MovingToStart { part: u64, theta0: f64 },
    /// A move to the start ended short of it; moving again (`retries` so far).
    Retried { part: u64, retries: u32 },
    /// The arm cannot reach the start: the throw is given up.
    Abandoned { part: u64, theta: f64, theta0: f64 },
    /// The arm rests at the start: put the part on it at `radius` (m).
    Load { part: u64, radius: f64 },
    /// The throw started at cell time `start`; release and goal follow at those times (s).
    Started {
        part: u64,
        start: f64,
        release: f64,
        goal: f64,
    },
    /// Thrown, braked and returned (home, or to the next plan's start).
    Done { part: u64 },
    /// A safe stop ended the throw before it was done.
    Aborted { part: u64 },
    /// The part's plan was withdrawn before its throw started: the part is gone.
    Withdrawn { part: u64 },
    /// Inputs went stale: the arm brakes to rest.
    SafeStop,
}

#[derive(Debug, Clone, PartialEq)]
enum Stage {
    Idle,
    /// Moving to the plan's start θ_0.
    ToStart {
        plan: ThrowPlan,
        theta0: f64,
        retries: u32,
    },
    Loading {
        plan: ThrowPlan,
        since: f64,
    },
    Throwing {
        part: u64,
        done_before: u64,
        /// The next plan was looked at for the return (once: its checks cost too much for every
        /// tick).
        next_seen: bool,
    },
}

/// The throw sequence around one [`Servo`].
pub struct Sequencer {
    servo: Servo,
    cell: Cell,
    settings: SequencerSettings,
    queue: VecDeque<ThrowPlan>,
    stage: Stage,
}

impl Sequencer {
    /// A sequencer whose servo holds the home angle.
    pub fn new(cell: Cell, servo: ServoSettings, settings: SequencerSettings) -> Self {
        Sequencer {
            servo: Servo::new(cell.clone(), servo),
            cell,
            settings,
            queue: VecDeque::new(),
            stage: Stage::Idle,
        }
    }

    /// Queues a plan; it is checked when its turn comes.
    pub fn offer(&mut self, plan: ThrowPlan) {
        self.queue.push_back(plan);
    }

    /// The part `part` is gone (taken off the line): its plan is dropped if it is queued, or
    /// given up if the arm is moving to its start or waiting for it to be loaded. A throw that
    /// started goes on. Whether a plan was dropped.
    pub fn withdraw(&mut self, part: u64, events: &mut Vec<Event>) -> bool {
        let queued = self.queue.len();
        self.queue.retain(|p| p.part != part);
        let under_way = matches!(
            &self.stage,
            Stage::ToStart { plan, .. } | Stage::Loading { plan, .. } if plan.part == part
        );
        if under_way {
            // A move to the start goes on to its end; the next plan starts from there.
            self.stage = Stage::Idle;
        }
        let dropped = under_way || self.queue.len() < queued;
        if dropped {
            events.push(Event::Withdrawn { part });
        }
        dropped
    }

    /// The control law underneath.
    pub fn servo(&self) -> &Servo {
        &self.servo
    }

    /// The part whose throw is under way (0: none).
    pub fn part(&self) -> u64 {
        match &self.stage {
            Stage::Idle => 0,
            Stage::ToStart { plan, .. } | Stage::Loading { plan, .. } => plan.part,
            Stage::Throwing { part, .. } => *part,
        }
    }

    /// No throw under way, none queued, the arm at rest.
    pub fn is_idle(&self) -> bool {
        self.stage == Stage::Idle && self.queue.is_empty() && self.servo.is_idle()
    }

    /// One tick at cell time `now` (s) with the arm measured at `theta` (rad), `theta_dot`
    /// (rad/s): advances the sequence, then the control law.
    pub fn update(&mut self, now: f64, theta: f64, theta_dot: f64, events: &mut Vec<Event>) -> Command {
        let stage = std::mem::replace(&mut self.stage, Stage::Idle);
        self.stage = self.advance(stage, now, theta, theta_dot, events);
        self.servo.update(now, theta, theta_dot)
    }

    /// The inputs went stale (the caller decides when, see [`InputWatch`]): brake to rest from
    /// the last known (θ, θ̇). A throw under way is aborted on the next tick.
    pub fn stale(&mut self, theta: f64, theta_dot: f64, events: &mut Vec<Event>) -> Command {
        events.push(Event::SafeStop);
        self.servo.stale(theta, theta_dot)
    }

    fn advance(&mut self, stage: Stage, now: f64, theta: f64, theta_dot: f64, events: &mut Vec<Event>) -> Stage {
        let at_rest = theta_dot.abs() < self.settings.rest_speed;
        match stage {
            Stage::Idle => match self.queue.pop_front() {
                None => Stage::Idle,
                Some(plan) => self.begin(plan, now, theta, events),
            },
            Stage::ToStart {
                plan,
                theta0,
                mut retries,
            } => {
                let at_start = (theta - theta0).abs() < self.settings.start_tolerance && at_rest;
                if !self.servo.is_idle() {
                    return Stage::ToStart { plan, theta0, retries };
                }
                if at_start {
                    events.push(Event::Load {
                        part: plan.part,
                        radius: plan.reference.radius,
                    });
                    return Stage::Loading { plan, since: now };
                }
                if !at_rest {
                    return Stage::ToStart { plan, theta0, retries };
                }
                // Holding short of the start: a safe stop interrupted the move, or something
                // in the cell holds the arm.
                if retries >= self.settings.start_retries {
                    events.push(Event::Abandoned {
                        part: plan.part,
                        theta,
                        theta0,
                    });
                    return Stage::Idle;
                }
                retries += 1;
                events.push(Event::Retried {
                    part: plan.part,
                    retries,
                });
                if let Err(e) = self.servo.move_to(now, theta, theta0) {
                    events.push(Event::Refused {
                        part: plan.part,
                        why: e.to_string(),
                    });
                    return Stage::Idle;
                }
                Stage::ToStart { plan, theta0, retries }
            }
            Stage::Loading { plan, since } => {
                if now - since < self.settings.settle {
                    return Stage::Loading { plan, since };
                }
                let part = plan.part;
                let release = now + plan.reference.release_time();
                let goal = release + plan.flight_time;
                let done_before = self.servo.throws_done();
                match self.servo.start(now, plan.reference) {
                    Err(e) => {
                        events.push(Event::Refused {
                            part,
                            why: e.to_string(),
                        });
                        Stage::Idle
                    }
                    Ok(()) => {
                        events.push(Event::Started {
                            part,
                            start: now,
                            release,
                            goal,
                        });
                        Stage::Throwing {
                            part,
                            done_before,
                            next_seen: false,
                        }
                    }
                }
            }
            Stage::Throwing {
                part,
                done_before,
                next_seen,
            } => {
                let next_seen = next_seen || self.return_onward(now);
                if !self.servo.is_idle() {
                    Stage::Throwing {
                        part,
                        done_before,
                        next_seen,
                    }
                } else if self.servo.throws_done() > done_before {
                    events.push(Event::Done { part });
                    Stage::Idle
                } else {
                    events.push(Event::Aborted { part });
                    Stage::Idle
                }
            }
        }
    }

    /// Sends the return of the throw under way to the next plan's start if that plan passes its
    /// checks (else the return goes home, and [`Sequencer::begin`] refuses the plan); whether a
    /// plan was queued to look at.
    fn return_onward(&mut self, now: f64) -> bool {
        let Some(plan) = self.queue.front() else {
            return false;
        };
        if check(plan, &self.cell).is_ok() {
            // A servo that already holds, or stopped safely, refuses: `begin` then moves it.
            let _ = self.servo.return_to(now, plan.reference.at(0.0).0);
        }
        true
    }

    /// Checks a plan and starts the move to its start.
    fn begin(&mut self, plan: ThrowPlan, now: f64, theta: f64, events: &mut Vec<Event>) -> Stage {
        if let Err(why) = check(&plan, &self.cell) {
            events.push(Event::Refused { part: plan.part, why });
            return Stage::Idle;
        }
        let theta0 = plan.reference.at(0.0).0;
        if let Err(e) = self.servo.move_to(now, theta, theta0) {
            events.push(Event::Refused {
                part: plan.part,
                why: e.to_string(),
            });
            return Stage::Idle;
        }
        events.push(Event::MovingToStart {
            part: plan.part,
            theta0,
        });
        Stage::ToStart {
            plan,
            theta0,
            retries: 0,
        }
    }
}

/// A plan's checks: its flight time is a duration and its reference keeps the arm's limits.
fn check(plan: &ThrowPlan, cell: &Cell) -> Result<(), String> {
    if plan.flight_time.is_finite() && plan.flight_time >= 0.0 {
        plan.reference.check(cell)
    } else {
        Err(format!("flight time {} is not a duration", plan.flight_time))
    }
}

/// Watches an input stream for silence on a clock the caller passes in (s). The servo uses it
/// in real time only: in lock-step nothing moves without the simulator's next sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputWatch {
    /// Silence after which the input is stale, s.
    pub after: f64,
    last: Option<f64>,
}

impl InputWatch {
    pub fn new(after: f64) -> Self {
        InputWatch { after, last: None }
    }

    /// An input arrived at `now`.
    pub fn fed(&mut self, now: f64) {
        self.last = Some(now);
    }

    /// Time since the last input, s, once one arrived.
    pub fn silent_for(&self, now: f64) -> Option<f64> {
        self.last.map(|t| now - t)
    }

    /// Whether the input is stale at `now`: an input came once and none for longer than
    /// `after`. Restarts the count, so that a stale input is reported once per `after`.
    pub fn expired(&mut self, now: f64) -> bool {
        match self.last {
            Some(t) if now - t > self.after => {
                self.last = Some(now);
                true
            }
            _ => false,
        }
    }
}

#[cfg(test)]
#[path = "sequencer_tests.rs"]
mod tests;
