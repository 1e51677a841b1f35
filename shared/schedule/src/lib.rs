//! # throwcell-schedule — which goal each part is thrown to
//!
//! [`ThrowList`] is the simplest schedule: a fixed list of goals, one per arriving part, each
//! thrown once (repeating one goal N times measures the cell's repeatability). It keeps the
//! journal of every part — assigned, thrown, measured — so that none is lost or thrown twice.
//!
//! [`SortRun`] is the sortation scenario's (section VI-C): a [`Layout`] of part kinds and
//! pallets with nests; each arriving part gets the first free nest of its kind
//! ([`Occupancy`]), a φ that its kind's symmetry turns into the reachable band
//! ([`equivalent_in_band`]) and the ẏ whose predicted flight best clears the pallets and the
//! parts already placed ([`choose_y_dot`], with [`clearance`] sweeping the part's polygon along
//! the flight, and [`Curves`] sampling flights from the cell's flight model, eq 11). Every
//! decision is an [`Event`], one JSON line of the journal, and [`SortRun::replay`] rebuilds the
//! run from them after a crash. [`Sorter`] makes the sort's decisions part by part over a
//! [`SortRun`], with the landing curves and flights it predicts cached for the run, and aims
//! each throw with what the throws before taught. Pure bookkeeping and geometry; the scheduler
//! process wires it to the bus and keeps the journal file.

mod clearance;
mod geometry;
mod journal;
mod layout;
mod nests;
mod outstanding;
mod predictor;
mod sort;
mod sorter;
mod symmetry;
mod y_dot;

pub use clearance::{clearance, Clearance, ClearanceError, ClearanceOptions, Obstacle, Owner, PoseAt};
pub use geometry::{check_simple, rest_height, segments_intersect, PolygonError};
pub use journal::{parse_journal, Event, JournalError, Reason};
pub use layout::{Layout, LayoutError, Nest, Pallet, PartKind};
pub use nests::{NestError, NestState, Occupancy};
pub use outstanding::{Answer, Outstanding};
pub use predictor::{descent_angle, sample_flight, Curves};
pub use sort::{Fate, SortError, SortRun, SortSettings, Stage, Summary};
pub use sorter::{Action, Note, PredictionOptions, Presented, Request, Routing, Sorter};
pub use symmetry::{equivalent_in_band, SymmetryError};
pub use y_dot::{choose_y_dot, Preference, Scene, YDotCandidates, YDotChoice, YDotError};

use std::collections::BTreeMap;
use throwcell_model::Goal;

/// Where a part is in its life.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PartState {
    /// Planned for this goal; waiting for the throw's outcome.
    Assigned { goal: Goal },
    /// Thrown and measured: z = (x, y, φ, ẏ) at the goal time.
    Measured { goal: Goal, z: [f64; 4] },
    /// No goal was left for it: it stays on the conveyor.
    Recirculated,
    /// Its goal could not be planned (out of reach): it is taken off the line.
    Rejected { goal: Goal },
}

/// A fixed list of goals.
#[derive(Debug, Clone)]
pub struct ThrowList {
    goals: Vec<Goal>,
    next: usize,
    journal: BTreeMap<u64, PartState>,
}

impl ThrowList {
    pub fn new(goals: Vec<Goal>) -> Self {
        ThrowList {
            goals,
            next: 0,
            journal: BTreeMap::new(),
        }
    }

    /// `n` throws to the same goal.
    pub fn repeat(goal: Goal, n: usize) -> Self {
        ThrowList::new(vec![goal; n])
    }

    /// A part arrived: the goal it is to be thrown to, or `None` when the list is done (the
    /// part is recirculated). A part seen before keeps its goal.
    pub fn assign(&mut self, part: u64) -> Option<Goal> {
        match self.journal.get(&part) {
            Some(PartState::Assigned { goal }) | Some(PartState::Measured { goal, .. }) => return Some(*goal),
            Some(PartState::Rejected { .. }) => return None,
            Some(PartState::Recirculated) | None => {}
        }
        let Some(goal) = self.goals.get(self.next).copied() else {
            self.journal.insert(part, PartState::Recirculated);
            return None;
        };
        self.next += 1;
        self.journal.insert(part, PartState::Assigned { goal });
        Some(goal)
    }

    /// The throw of `part` was measured; false if the part was not assigned (a stray outcome).
    pub fn measured(&mut self, part: u64, z: [f64; 4]) -> bool {
        match self.journal.get(&part).copied() {
            Some(PartState::Assigned { goal }) | Some(PartState::Measured { goal, .. }) => {
                self.journal.insert(part, PartState::Measured { goal, z });
                true
            }
            _ => false,
        }
    }

    /// The goal of `part` could not be planned; false if the part was not assigned.
    pub fn rejected(&mut self, part: u64) -> bool {
        match self.journal.get(&part).copied() {
            Some(PartState::Assigned { goal }) => {
                self.journal.insert(part, PartState::Rejected { goal });
                true
            }
            _ => false,
        }
    }

    /// Every goal assigned and every assigned part measured or rejected.
    pub fn done(&self) -> bool {
        self.next == self.goals.len() && self.journal.values().all(|s| !matches!(s, PartState::Assigned { .. }))
    }

    pub fn journal(&self) -> &BTreeMap<u64, PartState> {
        &self.journal
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: Goal = Goal {
        x: 0.0,
        y: 0.4,
        phi: 2.6,
        y_dot: 0.0,
    };

    #[test]
    fn assigns_each_goal_once_and_finishes_when_all_are_measured() {
        let mut l = ThrowList::repeat(G, 2);
        assert_eq!(l.assign(7), Some(G));
        assert_eq!(l.assign(7), Some(G), "a part seen again keeps its goal");
        assert_eq!(l.assign(8), Some(G));
        assert_eq!(l.assign(9), None);
        assert!(!l.done());
        assert!(l.measured(7, [0.0; 4]));
        assert!(!l.measured(42, [0.0; 4]), "stray outcome");
        assert!(!l.done());
        assert!(l.measured(8, [0.0; 4]));
        assert!(l.done());
        assert_eq!(l.journal().get(&9), Some(&PartState::Recirculated));
    }

    #[test]
    fn a_rejected_part_counts_as_done_and_is_not_thrown_again() {
        let mut l = ThrowList::repeat(G, 1);
        assert_eq!(l.assign(1), Some(G));
        assert!(l.rejected(1));
        assert!(l.done());
        assert_eq!(l.assign(1), None);
        assert!(!l.rejected(2));
    }
}
