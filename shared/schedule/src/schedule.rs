//! What every schedule answers, and how: [`Schedule`] takes a part's arrival, the planner's
//! [`Reply`] and the camera's measurement, and answers with an [`Action`] for the part and
//! [`Note`]s of what it decided, oldest first, for the caller to journal and log before it
//! acts. The scheduler process wires one of them ([`crate::ThrowList`], [`crate::Learning`],
//! [`crate::Sorter`]) to the bus.

use std::fmt;
use throwcell_learn::{Measurement, Memory, Outcome, Progress, Source};
use throwcell_model::{orientation::describe, Goal, Lying, PhiInterval};

use crate::journal::Event;
use crate::sort::SortError;

/// A schedule: it decides the goal of every part, and is done once every part it needs has
/// ended.
pub trait Schedule {
    /// Part `id` came on the conveyor, lying as `lying`.
    fn part(&mut self, id: u64, lying: Lying) -> Action;
    /// The planner's answer to the request for part `id`.
    fn plan(&mut self, id: u64, reply: &Reply) -> Action;
    /// What the camera measured of part `id`'s throw, if it did.
    fn outcome(&mut self, id: u64, measured: Option<&Measurement>);
    fn done(&self) -> bool;
    /// The notes of what was decided since the last call, oldest first.
    fn take_notes(&mut self) -> Vec<Note>;
    /// What the cell has learned, to be kept after every [`Note::Learned`].
    fn memory(&self) -> Option<&Memory> {
        None
    }
    /// An empty pallet replaced pallet `pallet` at `at_ns`.
    fn pallet_swapped(&mut self, _pallet: u32, _at_ns: u64) {}
    /// The conveyor took part `id` off the line unthrown.
    fn off_the_line(&mut self, _id: u64) {}
    /// Does the next piece of the work that spares the parts a wait; false when none is left.
    fn prepare(&mut self) -> bool {
        false
    }
}

/// The planner's answer to a request.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    /// Planned: the plan's release state (θ, θ̇, r, t_f).
    Planned { release: [f64; 4] },
    /// Refused; `orientation`: because no plan reaches the goal's φ, and `band` the
    /// orientations the goal's landing point is reached with, when the planner named them.
    Refused { orientation: bool, band: Vec<PhiInterval> },
}

/// What the caller sends for the part it asked about.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Nothing.
    None,
    /// Ask the planner for the throw.
    Request(Request),
    /// Route the part; `nest`: the nest it is thrown to, or, rejected, gives up.
    Route { route: Routing, nest: Option<u32> },
}

impl Action {
    pub(crate) fn route(route: Routing) -> Action {
        Action::Route { route, nest: None }
    }
}

/// A plan request: the throw of a part lying as `lying` to the virtual goal, with the braking
/// the prediction found it with first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Request {
    pub lying: Lying,
    pub goal: Goal,
    pub virtual_goal: Goal,
    pub braking: Option<f64>,
    /// Throws the correction that aimed it was learned from.
    pub learned_throws: usize,
    /// Only a preview, never thrown: the plan's release state is what is asked for.
    pub preview: bool,
}

impl Request {
    /// The throw of a part of the cell's first kind to `goal`, aimed at `virtual_goal`.
    pub(crate) fn first_kind(goal: Goal, virtual_goal: Goal, preview: bool) -> Request {
        Request {
            lying: Lying::default(),
            goal,
            virtual_goal,
            braking: None,
            learned_throws: 0,
            preview,
        }
    }
}

/// Where the conveyor takes a part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Routing {
    Throw,
    Reject,
    Recirculate,
}

/// How loud a note is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Info,
    Warn,
    Error,
}

/// What a decision did, in order, for the caller to journal and report.
#[derive(Debug, Clone, PartialEq)]
pub enum Note {
    /// An event to journal before acting.
    Event(Event),
    /// A decision the run refused (the event was not recorded).
    Refused(SortError),
    /// A message heard again (a restarted scheduler hears the latest ones once more).
    PassedOver { part: Option<u64>, what: &'static str },
    /// A message about a part this schedule has no business with.
    Stray { part: u64, what: &'static str },
    /// What the learning made of part `part`'s measured throw: the learned state changed, the
    /// caller keeps it ([`Schedule::memory`]).
    Learned { part: u64, kind: String, outcome: Outcome },
    /// A measured throw was not learned from: unmeasured, or not a trial.
    Unlearned { part: u64 },
    /// The part was given `goal`.
    Assigned { part: u64, goal: Goal },
    /// Trial `trial` of the learning loop is thrown at `virtual_goal`.
    Trial { part: u64, trial: u32, virtual_goal: Goal },
    /// The transfer, looked up at the plan's release state, gave `virtual_goal`.
    Transfer {
        part: u64,
        virtual_goal: Goal,
        source: Source,
    },
    /// The planner refused the virtual goal; `virtual_goal` is the next try.
    Replanned { part: u64, virtual_goal: Goal },
    /// No goal left for the part: it stays on the conveyor.
    Recirculated { part: u64 },
    /// No plan for the part; `band`: the orientations its landing point is reached with.
    Rejected { part: u64, band: Vec<PhiInterval> },
    /// The learning loop's goal is out of reach: it stops.
    OutOfReach { part: u64, band: Vec<PhiInterval> },
    /// The learning loop ended so.
    Ended { progress: Progress },
}

impl Note {
    pub fn level(&self) -> Level {
        match self {
            Note::Refused(_) | Note::Stray { .. } | Note::Unlearned { .. } => Level::Warn,
            Note::Replanned { .. } | Note::Rejected { .. } => Level::Warn,
            Note::Learned {
                outcome: Outcome::NotLearned { .. },
                ..
            } => Level::Warn,
            Note::OutOfReach { .. } => Level::Error,
            _ => Level::Info,
        }
    }

    /// A stable name for the log's `event` field.
    pub fn event(&self) -> &'static str {
        match self {
            Note::Event(e) => e.name(),
            Note::Refused(_) => "refused",
            Note::PassedOver { .. } => "passed_over",
            Note::Stray { .. } => "stray",
            Note::Learned { .. } | Note::Unlearned { .. } => "learned",
            Note::Assigned { .. } => "assigned",
            Note::Trial { .. } => "learn_trial",
            Note::Transfer { .. } => "learn_transfer",
            Note::Replanned { .. } => "replanned",
            Note::Recirculated { .. } => "recirculated",
            Note::Rejected { .. } => "rejected",
            Note::OutOfReach { .. } => "goal_out_of_reach",
            Note::Ended { .. } => "learn_end",
        }
    }

    /// The part it is about, if one.
    pub fn part(&self) -> Option<u64> {
        match self {
            Note::Event(e) => e.part(),
            Note::Refused(_) | Note::Ended { .. } => None,
            Note::PassedOver { part, .. } => *part,
            Note::Stray { part, .. }
            | Note::Learned { part, .. }
            | Note::Unlearned { part }
            | Note::Assigned { part, .. }
            | Note::Trial { part, .. }
            | Note::Transfer { part, .. }
            | Note::Replanned { part, .. }
            | Note::Recirculated { part }
            | Note::Rejected { part, .. }
            | Note::OutOfReach { part, .. } => Some(*part),
        }
    }
}

/// The orientations of `band`, or that none was named.
fn reachable(band: &[PhiInterval]) -> String {
    match band.is_empty() {
        true => "none named".to_owned(),
        false => describe(band),
    }
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Note::Event(e) => write!(f, "journalled: {}", e.to_line()),
            Note::Refused(error) => write!(f, "decision refused: {error}"),
            Note::PassedOver { what, .. } => write!(f, "{what}: passed over"),
            Note::Stray { what, .. } => write!(f, "{what}"),
            Note::Learned { kind, outcome, .. } => write!(f, "{kind} learned from the throw: {outcome:?}"),
            Note::Unlearned { .. } => write!(f, "not learned from: unmeasured, or no trial"),
            Note::Assigned { goal, .. } => write!(f, "part assigned to {goal:?}"),
            Note::Trial { trial, virtual_goal, .. } => {
                write!(f, "trial {trial} at the virtual goal {virtual_goal:?}")
            }
            Note::Transfer { virtual_goal, source, .. } => write!(
                f,
                "the transfer ({}) looked up at the plan's release state: planning for its virtual goal {virtual_goal:?}",
                source.name()
            ),
            Note::Replanned { virtual_goal, .. } => {
                write!(f, "virtual goal refused: planning again for {virtual_goal:?}")
            }
            Note::Recirculated { .. } => write!(f, "no throw left for this part: recirculated"),
            Note::Rejected { band, .. } => write!(f, "part rejected: no plan; reachable φ: {}", reachable(band)),
            Note::OutOfReach { band, .. } => write!(
                f,
                "the goal is out of reach: learning stops; reachable φ: {}",
                reachable(band)
            ),
            Note::Ended { progress } => write!(f, "learning ends: {progress:?}"),
        }
    }
}
