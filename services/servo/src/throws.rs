//! The servo's side of each throw: take a plan, move to its start, load the part, throw.

use std::collections::VecDeque;
use throwcell_bus::topics::{ArmLoad, ArmState, Header, PlanStatus, PlanTrajectory, ThrowStarted};
use throwcell_bus::{Bus, BusError, Publisher, Topic};
use throwcell_control::{Servo, ThrowReference};
use throwcell_model::Cell;

/// Time the part is given to settle on the arm after loading, s.
const SETTLE: f64 = 0.05;

enum Stage {
    /// Waiting for a plan.
    Idle,
    /// Moving to the plan's θ_0.
    ToStart {
        part: u64,
        reference: ThrowReference,
        flight_time: f64,
        /// Moves started again after one ended short of the start.
        retries: u32,
    },
    /// The part was asked for; the throw starts once it has settled.
    Loading {
        part: u64,
        reference: ThrowReference,
        flight_time: f64,
        since: f64,
    },
    /// Throwing, braking and returning home.
    Throwing { part: u64, done_before: u64 },
}

/// Moves to a plan's start tried again before the throw is abandoned.
const START_RETRIES: u32 = 3;

pub struct Throws {
    cell: Cell,
    queue: VecDeque<PlanTrajectory>,
    stage: Stage,
    loads: Publisher<ArmLoad>,
    started: Publisher<ThrowStarted>,
    seq: u64,
}

impl Throws {
    pub fn new(bus: &Bus, cell: Cell) -> Result<Self, BusError> {
        Ok(Throws {
            cell,
            queue: VecDeque::new(),
            stage: Stage::Idle,
            loads: bus.publisher()?,
            started: bus.publisher()?,
            seq: 0,
        })
    }

    /// A plan arrived: queue it if it is a plan and sound, or say why not.
    pub fn offer(&mut self, plan: PlanTrajectory) {
        if plan.status() != Some(PlanStatus::Planned) {
            tracing::info!(part = plan.part_id, status = plan.status, "no trajectory for this part");
            return;
        }
        if let Err(e) = plan.validate() {
            tracing::warn!(part = plan.part_id, error = %e, "rejected a plan");
            return;
        }
        self.queue.push_back(plan);
    }

    /// Offers recent samples to peers that connected late.
    pub fn update_connections(&self) -> Result<(), BusError> {
        self.loads.update_connections()?;
        self.started.update_connections()
    }

    /// Advances the throw at cell time `now`; returns the id of the throw in progress (0: none).
    pub fn step(&mut self, servo: &mut Servo, now: f64, state: &ArmState) -> Result<u64, BusError> {
        let stage = std::mem::replace(&mut self.stage, Stage::Idle);
        self.stage = match stage {
            Stage::Idle => match self.queue.pop_front() {
                None => Stage::Idle,
                Some(plan) => match reference(&plan) {
                    None => {
                        tracing::warn!(part = plan.part_id, "plan has no usable control points");
                        Stage::Idle
                    }
                    Some(reference) => match reference.check(&self.cell) {
                        Err(why) => {
                            tracing::warn!(part = plan.part_id, %why, "plan rejected");
                            Stage::Idle
                        }
                        Ok(()) => {
                            let theta0 = reference.at(0.0).0;
                            if let Err(e) = servo.move_to(now, state.theta, theta0) {
                                tracing::warn!(part = plan.part_id, error = %e, "cannot move to the start");
                                Stage::Idle
                            } else {
                                Stage::ToStart {
                                    part: plan.part_id,
                                    reference,
                                    flight_time: plan.release[3],
                                    retries: 0,
                                }
                            }
                        }
                    },
                },
            },
            Stage::ToStart {
                part,
                reference,
                flight_time,
                mut retries,
            } => {
                let theta0 = reference.at(0.0).0;
                let at_start = (state.theta - theta0).abs() < 2e-3 && state.theta_dot.abs() < 0.02;
                if servo.is_idle() && !at_start && state.theta_dot.abs() < 0.02 {
                    if retries >= START_RETRIES {
                        // Something in the cell holds the arm short of the start.
                        tracing::error!(
                            part,
                            theta = state.theta,
                            theta0,
                            "the arm cannot reach the start: throw abandoned"
                        );
                        return Ok(0);
                    }
                    // Holding elsewhere: a safe stop interrupted the move. Move again.
                    retries += 1;
                    tracing::warn!(part, retries, "move to the start interrupted: moving again");
                    if let Err(e) = servo.move_to(now, state.theta, theta0) {
                        tracing::warn!(part, error = %e, "cannot move to the start");
                    }
                }
                if servo.is_idle() && at_start {
                    self.seq += 1;
                    let radius = reference.radius;
                    self.loads.send(&ArmLoad {
                        header: Header::new(self.seq, state.header.time_ns, part),
                        part_id: part,
                        radius,
                    })?;
                    Stage::Loading {
                        part,
                        reference,
                        flight_time,
                        since: now,
                    }
                } else {
                    Stage::ToStart {
                        part,
                        reference,
                        flight_time,
                        retries,
                    }
                }
            }
            Stage::Loading {
                part,
                reference,
                flight_time,
                since,
            } => {
                if now - since < SETTLE {
                    Stage::Loading {
                        part,
                        reference,
                        flight_time,
                        since,
                    }
                } else {
                    let release = now + reference.release_time();
                    let done_before = servo.throws_done();
                    match servo.start(now, reference) {
                        Err(e) => {
                            tracing::warn!(part, error = %e, "throw not started");
                            Stage::Idle
                        }
                        Ok(()) => {
                            let ns = |t: f64| (t * 1e9).round() as u64;
                            self.seq += 1;
                            self.started.send(&ThrowStarted {
                                header: Header::new(self.seq, ns(now), part),
                                part_id: part,
                                start_ns: ns(now),
                                release_ns: ns(release),
                                goal_ns: ns(release + flight_time),
                            })?;
                            tracing::info!(part, "throw started");
                            Stage::Throwing { part, done_before }
                        }
                    }
                }
            }
            Stage::Throwing { part, done_before } => {
                if servo.throws_done() > done_before && servo.is_idle() {
                    tracing::info!(part, "throw done, arm home");
                    Stage::Idle
                } else if servo.is_idle() {
                    tracing::warn!(part, "throw aborted by a safe stop");
                    Stage::Idle
                } else {
                    Stage::Throwing { part, done_before }
                }
            }
        };
        Ok(match &self.stage {
            Stage::Idle => 0,
            Stage::ToStart { part, .. } | Stage::Loading { part, .. } | Stage::Throwing { part, .. } => *part,
        })
    }
}

fn reference(plan: &PlanTrajectory) -> Option<ThrowReference> {
    Some(ThrowReference {
        control: plan.control_points()?.to_vec(),
        dt: plan.dt,
        braking_deceleration: plan.braking_deceleration,
        radius: plan.release[2],
    })
}
