//! [`ThrowList`]: a fixed list of goals, one per arriving part, each thrown once.

use std::collections::BTreeMap;
use throwcell_learn::Measurement;
use throwcell_model::{Goal, Lying};

use crate::schedule::{Action, Note, Reply, Request, Routing, Schedule};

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
    notes: Vec<Note>,
}

impl ThrowList {
    pub fn new(goals: Vec<Goal>) -> Self {
        ThrowList {
            goals,
            next: 0,
            journal: BTreeMap::new(),
            notes: Vec::new(),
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
    pub fn finished(&self) -> bool {
        self.next == self.goals.len() && self.journal.values().all(|s| !matches!(s, PartState::Assigned { .. }))
    }

    pub fn journal(&self) -> &BTreeMap<u64, PartState> {
        &self.journal
    }
}

impl Schedule for ThrowList {
    fn part(&mut self, id: u64, _lying: Lying) -> Action {
        let Some(goal) = self.assign(id) else {
            self.notes.push(Note::Recirculated { part: id });
            return Action::route(Routing::Recirculate);
        };
        self.notes.push(Note::Assigned { part: id, goal });
        Action::Request(Request::first_kind(goal, goal, false))
    }

    fn plan(&mut self, id: u64, reply: &Reply) -> Action {
        let Reply::Refused { band, .. } = reply else {
            return Action::route(Routing::Throw);
        };
        if !self.rejected(id) {
            let what = "plan of a part not in the journal";
            self.notes.push(Note::Stray { part: id, what });
        }
        let band = band.clone();
        self.notes.push(Note::Rejected { part: id, band });
        Action::route(Routing::Reject)
    }

    fn outcome(&mut self, id: u64, measured: Option<&Measurement>) {
        let z = measured.map_or([f64::NAN; 4], |m| [m.z.x, m.z.y, m.z.phi, m.z.y_dot]);
        if !self.measured(id, z) {
            let what = "outcome of a part not in the journal";
            self.notes.push(Note::Stray { part: id, what });
        }
    }

    fn done(&self) -> bool {
        self.finished()
    }

    fn take_notes(&mut self) -> Vec<Note> {
        std::mem::take(&mut self.notes)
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
        assert!(!l.finished());
        assert!(l.measured(7, [0.0; 4]));
        assert!(!l.measured(42, [0.0; 4]), "stray outcome");
        assert!(!l.finished());
        assert!(l.measured(8, [0.0; 4]));
        assert!(l.finished());
        assert_eq!(l.journal().get(&9), Some(&PartState::Recirculated));
    }

    #[test]
    fn as_a_schedule_it_requests_each_goal_and_rejects_an_unplanned_part() {
        let mut l = ThrowList::repeat(G, 1);
        let Action::Request(r) = l.part(1, Lying::default()) else {
            panic!("a request for the first part")
        };
        assert_eq!((r.goal, r.virtual_goal, r.preview), (G, G, false));
        assert_eq!(l.part(2, Lying::default()), Action::route(Routing::Recirculate));
        let refused = Reply::Refused {
            orientation: true,
            band: vec![],
        };
        assert_eq!(l.plan(1, &refused), Action::route(Routing::Reject));
        assert!(Schedule::done(&l));
        let notes = l.take_notes();
        assert!(
            matches!(
                notes.as_slice(),
                [
                    Note::Assigned { part: 1, .. },
                    Note::Recirculated { part: 2 },
                    Note::Rejected { part: 1, .. }
                ]
            ),
            "{notes:?}"
        );
        l.outcome(9, None);
        assert!(matches!(l.take_notes().as_slice(), [Note::Stray { part: 9, .. }]));
    }

    #[test]
    fn a_rejected_part_counts_as_done_and_is_not_thrown_again() {
        let mut l = ThrowList::repeat(G, 1);
        assert_eq!(l.assign(1), Some(G));
        assert!(l.rejected(1));
        assert!(l.finished());
        assert_eq!(l.assign(1), None);
        assert!(!l.rejected(2));
    }
}
