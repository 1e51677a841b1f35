//! The sort run's journal: one event a line, JSON. The service appends and fsyncs each event
//! before acting on it; [`crate::SortRun::replay`] rebuilds the run from the lines.

use crate::clearance::Owner;
use crate::layout::LayoutError;
use crate::nests::NestError;
use serde::{Deserialize, Serialize};
use throwcell_model::Goal;

#[derive(Serialize, Deserialize)]
#[serde(remote = "Goal")]
struct GoalDef {
    x: f64,
    y: f64,
    phi: f64,
    y_dot: f64,
}

/// Why a part was taken off the line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Reason {
    /// No kind of the layout has this name.
    UnknownKind { kind: String },
    /// Every nest for its kind is taken.
    NoFreeNest { kind: String },
    /// No orientation equivalent to the nest's (under the kind's symmetry) is in the band the
    /// landing point can be reached with, (min, max) rad.
    OutOfReach { band: Vec<[f64; 2]> },
    /// The planner reaches the goal at none of the `tried` ẏ values.
    Unreachable { tried: usize },
    /// Every reachable flight passes closer than the margin; the best passes `best` m from
    /// `obstacle` at ẏ = `y_dot`.
    NoClearPath {
        best: f64,
        y_dot: f64,
        obstacle: Option<Owner>,
    },
}

/// One decision or observation, in the order they happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// A part came down the conveyor; `presentation` is the angle, rad, from the arm's u axis to
    /// the kind's u axis as the part lies on the arm (0, or π for a part lying turned round).
    Arrived {
        part: u64,
        kind: String,
        presentation: f64,
    },
    /// It goes to `nest`; `goal` is the nest's x, y and the φ of the arm's u axis that seats it
    /// (the nest's φ − presentation, modulo the kind's symmetry), ẏ 0 until planned.
    Assigned {
        part: u64,
        nest: u32,
        #[serde(with = "GoalDef")]
        goal: Goal,
    },
    /// The goal thrown to, φ within the reachable band and ẏ chosen, with the predicted
    /// clearance (m; `None` with nothing to clear).
    Planned {
        part: u64,
        #[serde(with = "GoalDef")]
        goal: Goal,
        clearance: Option<f64>,
    },
    Thrown {
        part: u64,
    },
    /// The camera saw it seated in its nest within the tolerances, at `pose` [x, y, φ].
    Placed {
        part: u64,
        nest: u32,
        pose: [f64; 3],
    },
    /// The camera saw it away from its nest (`pose`, if it saw where).
    Missed {
        part: u64,
        nest: u32,
        pose: Option<[f64; 3]>,
    },
    /// Taken off the line without a throw.
    Rejected {
        part: u64,
        reason: Reason,
    },
    /// Thrown, and never seen after.
    Unmeasured {
        part: u64,
    },
    /// Left on the conveyor unthrown; it comes back, if at all, as a new part.
    Recirculated {
        part: u64,
    },
    /// An empty pallet replaced `pallet`, at cell time `at_ns` (0: not known).
    PalletSwapped {
        pallet: u32,
        #[serde(default)]
        at_ns: u64,
    },
}

impl Event {
    /// The part it is about (none for a pallet swap).
    pub fn part(&self) -> Option<u64> {
        match *self {
            Event::Arrived { part, .. }
            | Event::Assigned { part, .. }
            | Event::Planned { part, .. }
            | Event::Thrown { part }
            | Event::Placed { part, .. }
            | Event::Missed { part, .. }
            | Event::Rejected { part, .. }
            | Event::Unmeasured { part }
            | Event::Recirculated { part } => Some(part),
            Event::PalletSwapped { .. } => None,
        }
    }

    /// Its name as the journal writes it.
    pub fn name(&self) -> &'static str {
        match self {
            Event::Arrived { .. } => "arrived",
            Event::Assigned { .. } => "assigned",
            Event::Planned { .. } => "planned",
            Event::Thrown { .. } => "thrown",
            Event::Placed { .. } => "placed",
            Event::Missed { .. } => "missed",
            Event::Rejected { .. } => "rejected",
            Event::Unmeasured { .. } => "unmeasured",
            Event::Recirculated { .. } => "recirculated",
            Event::PalletSwapped { .. } => "pallet_swapped",
        }
    }

    /// Does it end the part's life?
    pub fn is_end(&self) -> bool {
        matches!(
            self,
            Event::Placed { .. }
                | Event::Missed { .. }
                | Event::Rejected { .. }
                | Event::Unmeasured { .. }
                | Event::Recirculated { .. }
        )
    }

    /// One JSON line, without the newline.
    pub fn to_line(&self) -> String {
        serde_json::to_string(self).expect("an event serialises to JSON")
    }

    pub fn from_line(line: &str) -> Result<Event, JournalError> {
        serde_json::from_str(line).map_err(|e| JournalError::Line {
            line: 0,
            message: e.to_string(),
        })
    }
}

/// The events of a journal's text, one a line; blank lines are skipped. `line` in an error is
/// 1-based.
pub fn parse_journal(text: &str) -> Result<Vec<Event>, JournalError> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            Event::from_line(l).map_err(|e| match e {
                JournalError::Line { message, .. } => JournalError::Line { line: i + 1, message },
                e => e,
            })
        })
        .collect()
}

/// An event that does not fit the run it is applied to.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JournalError {
    #[error("journal line {line}: {message}")]
    Line { line: usize, message: String },
    #[error("the layout: {0}")]
    Layout(#[from] LayoutError),
    #[error("part {part}: {event} for a part that never arrived")]
    UnknownPart { part: u64, event: &'static str },
    #[error("part {part}: {event} while it is {stage}")]
    OutOfOrder {
        part: u64,
        event: &'static str,
        stage: &'static str,
    },
    #[error("part {part}: a second end ({event}) after it {ended}")]
    SecondEnd {
        part: u64,
        event: &'static str,
        ended: &'static str,
    },
    #[error("part {part}: {event} names nest {nest} but it is assigned nest {assigned}")]
    WrongNest {
        part: u64,
        event: &'static str,
        nest: u32,
        assigned: u32,
    },
    #[error("part {part} of kind {kind:?} assigned nest {nest}, which holds {wants:?}")]
    WrongKind {
        part: u64,
        nest: u32,
        kind: String,
        wants: String,
    },
    #[error("part {part}: {source}")]
    Nest { part: u64, source: NestError },
    #[error("pallet swap: {0}")]
    Pallet(NestError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_round_trip_through_one_json_line_each() {
        let events = vec![
            Event::Arrived {
                part: 3,
                kind: "t".into(),
                presentation: std::f64::consts::PI,
            },
            Event::Assigned {
                part: 3,
                nest: 21,
                goal: Goal {
                    x: 0.85,
                    y: 0.02,
                    phi: -0.5,
                    y_dot: 0.0,
                },
            },
            Event::Planned {
                part: 3,
                goal: Goal {
                    x: 0.85,
                    y: 0.02,
                    phi: -0.5,
                    y_dot: -1.75,
                },
                clearance: None,
            },
            Event::Rejected {
                part: 4,
                reason: Reason::NoClearPath {
                    best: 0.001,
                    y_dot: -2.0,
                    obstacle: Some(Owner::Placed(1)),
                },
            },
            Event::Missed {
                part: 3,
                nest: 21,
                pose: None,
            },
            Event::PalletSwapped { pallet: 2, at_ns: 7 },
        ];
        let text: String = events.iter().map(|e| e.to_line() + "\n").collect();
        assert_eq!(text.lines().count(), events.len());
        assert!(text
            .lines()
            .next()
            .unwrap()
            .starts_with(r#"{"event":"arrived","part":3"#));
        assert_eq!(parse_journal(&text).unwrap(), events);
        let broken = format!("{}\n\n{{\"event\":\"thrown\"}}\n", events[0].to_line());
        assert!(matches!(
            parse_journal(&broken),
            Err(JournalError::Line { line: 3, .. })
        ));
    }
}
