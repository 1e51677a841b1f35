//! The events of one throw: the part leaving the arm, touching down, and coming to rest.

use crate::landing::{Landing, LandingSite, LostReason};
use crate::nest::{wrap_symmetric, NestParams};
use crate::reading::PartState;
use crate::scene::PartContacts;

/// Speed below which the part counts as still, m/s.
const REST_SPEED: f64 = 0.01;
/// Spin below which the part counts as still, rad/s.
const REST_SPIN: f64 = 0.1;
/// How long the part must stay still to be at rest, s.
const REST_TIME: f64 = 0.05;
/// A part still not at rest this long after release is lost, s.
const TIMEOUT: f64 = 10.0;

/// When the part last touched the plate and the stoppers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Separation {
    /// End of the last physics step in which the plate pushed on the part, s.
    pub plate: Option<f64>,
    /// End of the last physics step in which a stopper pushed on the part, s.
    pub stopper: Option<f64>,
}

/// The events of the current throw.
#[derive(Debug, Clone, Default)]
pub(crate) struct FlightEvents {
    pub separation: Separation,
    /// End of the last physics step before release in which the plate pushed on the part at
    /// least as hard as the firm push given to [`FlightEvents::physics_step`], s.
    pub pressed: Option<f64>,
    pub loaded_at: f64,
    pub released_at: Option<f64>,
    pub touchdown_at: Option<f64>,
    pub landing: Option<Landing>,
    /// The nest the throw aims at (flat index), if known.
    pub target: Option<usize>,
    /// The least clearance to the obstacles since release, m, until the part entered the
    /// target's mouth (without a target: until touchdown).
    pub clearance: Option<f64>,
    /// The part entered the target nest's mouth.
    pub in_mouth: bool,
    arm_contact_this_tick: bool,
    floor_at: Option<f64>,
    rest_since: Option<f64>,
}

impl FlightEvents {
    /// The events of a part loaded at `time`, s.
    pub(crate) fn new(time: f64, target: Option<usize>) -> Self {
        FlightEvents {
            loaded_at: time,
            target,
            ..FlightEvents::default()
        }
    }

    /// Is the clearance being watched: after release, before the target's mouth (without a
    /// target: before touchdown), before landing?
    pub(crate) fn watching(&self) -> bool {
        self.released_at.is_some()
            && self.landing.is_none()
            && match self.target {
                Some(_) => !self.in_mouth,
                None => self.touchdown_at.is_none(),
            }
    }

    /// Takes a clearance `gap`, m, into the least one.
    pub(crate) fn note_clearance(&mut self, gap: f64) {
        self.clearance = Some(self.clearance.map_or(gap, |c| c.min(gap)));
    }

    /// Was the part, released, still at the end of the last tick?
    pub(crate) fn still(&self) -> bool {
        self.rest_since.is_some()
    }

    /// Is the part between release and touchdown?
    pub(crate) fn in_flight(&self) -> bool {
        self.released_at.is_some() && self.touchdown_at.is_none() && self.landing.is_none()
    }

    /// Is the part leaving the arm: not released yet, and the plate did not push on it in the
    /// physics step that ended at `time`, s (the stoppers may still)?
    pub(crate) fn leaving_arm(&self, time: f64, physics_dt: f64) -> bool {
        self.released_at.is_none() && self.separation.plate.is_some_and(|t| t < time - 0.5 * physics_dt)
    }

    /// Notes the contacts of one physics step ending at `time`, s; a plate impulse of at least
    /// `firm`, N·s, is a firm push.
    pub(crate) fn physics_step(&mut self, contacts: &PartContacts, time: f64, firm: f64) {
        if self.released_at.is_none() {
            if contacts.plate {
                self.separation.plate = Some(time);
            }
            if contacts.plate && contacts.plate_impulse >= firm {
                self.pressed = Some(time);
            }
            if contacts.stopper {
                self.separation.stopper = Some(time);
            }
            self.arm_contact_this_tick |= contacts.arm();
        } else if self.touchdown_at.is_none()
            && (contacts.arm() || contacts.nest.is_some() || contacts.floor || contacts.obstacle)
        {
            self.touchdown_at = Some(time);
        }
        if self.released_at.is_some() && contacts.floor && self.floor_at.is_none() {
            self.floor_at = Some(time);
        }
    }

    /// Closes a control tick with the part in `state`. The part is released once a whole tick
    /// passed without any push of the arm; the release time is the end of the last push.
    /// `part_reach` is the distance from the part's centre of mass to its farthest corner, m;
    /// `nests` are all nests in their flat numbering; `symmetry` is the part's.
    pub(crate) fn tick(&mut self, state: &PartState, nests: &[NestParams], part_reach: f64, symmetry: u32) {
        if self.released_at.is_none() && !std::mem::take(&mut self.arm_contact_this_tick) {
            let last = [self.separation.plate, self.separation.stopper]
                .into_iter()
                .flatten()
                .fold(self.loaded_at, f64::max);
            self.released_at = Some(last);
        }
        let Some(released) = self.released_at else {
            return;
        };
        if self.landing.is_some() {
            return;
        }
        if let Some(time) = self.floor_at {
            self.landing = Some(self.lost(LostReason::Floor, state, time));
            return;
        }
        let v = &state.velocity;
        let still = v.x_dot.hypot(v.y_dot) < REST_SPEED && v.phi_dot.abs() < REST_SPIN;
        if !still {
            self.rest_since = None;
        } else if self.rest_since.is_none() {
            self.rest_since = Some(state.time);
        }
        if let Some(since) = self.rest_since.filter(|since| state.time - since >= REST_TIME) {
            let (x, y) = (state.pose.x, state.pose.y);
            self.landing = Some(match nests.iter().position(|n| n.contains(x, y, part_reach)) {
                Some(k) => {
                    let goal = nests[k].goal;
                    Landing {
                        site: LandingSite::Nest(k),
                        orientation_error: goal.map(|g| wrap_symmetric(state.pose.phi - g[2], symmetry)),
                        position_error: goal.map(|g| (x - g[0]).hypot(y - g[1])),
                        ..self.lost(LostReason::RestedOutside, state, since)
                    }
                }
                None => self.lost(LostReason::RestedOutside, state, since),
            });
        } else if state.time - released > TIMEOUT {
            self.landing = Some(self.lost(LostReason::Timeout, state, state.time));
        }
    }

    /// A landing lost for `reason` at `time`, s, in `state`.
    fn lost(&self, reason: LostReason, state: &PartState, time: f64) -> Landing {
        Landing {
            site: LandingSite::Lost(reason),
            pose: state.pose,
            time,
            orientation_error: None,
            position_error: None,
            clearance: self.clearance,
        }
    }
}
