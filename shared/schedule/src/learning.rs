//! The learn scenario as a [`Schedule`]: each arriving part a trial of a [`LearnRun`] at one
//! goal (section V-B), what it learns kept in a [`Memory`].

use throwcell_learn::{LearnRun, LearnSettings, Measurement, Memory, Outcome, Planned, Refused, Replan};
use throwcell_model::{Goal, Lying};

use crate::schedule::{Action, Note, Reply, Request, Routing, Schedule};

/// The learning of one goal for parts of the cell's first kind.
pub struct Learning {
    run: LearnRun,
    /// Where it starts from: `fresh`, `resumed` or `transferred`.
    start: &'static str,
    memory: Memory,
    notes: Vec<Note>,
}

impl Learning {
    /// At most `trials` throws of kind `kind` at `goal`, starting from what `memory` holds.
    pub fn new(kind: &str, goal: Goal, settings: LearnSettings, trials: u32, memory: Memory) -> Learning {
        let (run, start) = LearnRun::from_memory(kind, goal, settings, trials, &memory);
        Learning {
            run,
            start,
            memory,
            notes: Vec::new(),
        }
    }

    pub fn run(&self) -> &LearnRun {
        &self.run
    }

    /// Where it starts from: the goal's own entry (`resumed`), the transfer of the kind's
    /// throws once the goal's own plan is in (`transferred`), or the goal itself (`fresh`).
    pub fn start(&self) -> &'static str {
        self.start
    }

    /// The request for part `id` aimed at `virtual_goal`: a preview for the transfer is never
    /// thrown.
    fn request(&self, id: u64, virtual_goal: Goal) -> Action {
        let goal = self.run.learner().goal();
        Action::Request(Request::first_kind(goal, virtual_goal, self.run.preview(id)))
    }

    fn stray(&mut self, part: u64, what: &'static str, route: Routing) -> Action {
        self.notes.push(Note::Stray { part, what });
        Action::route(route)
    }

    fn refused(&mut self, id: u64, orientation: bool, band: &[throwcell_model::PhiInterval]) -> Action {
        let why = match orientation {
            true => Refused::Orientation(band.to_vec()),
            false => Refused::Other,
        };
        match self.run.refused(id, why) {
            Some(Replan::Again(virtual_goal)) => {
                self.notes.push(Note::Replanned { part: id, virtual_goal });
                let goal = self.run.learner().goal();
                Action::Request(Request::first_kind(goal, virtual_goal, false))
            }
            Some(Replan::OutOfReach(band)) => {
                self.notes.push(Note::OutOfReach { part: id, band });
                self.ended();
                Action::route(Routing::Reject)
            }
            None => self.stray(id, "refusal of a part that is not a trial", Routing::Reject),
        }
    }

    fn ended(&mut self) {
        if self.run.done() {
            let progress = self.run.progress().clone();
            self.notes.push(Note::Ended { progress });
        }
    }
}

impl Schedule for Learning {
    fn part(&mut self, id: u64, _lying: Lying) -> Action {
        let Some((trial, virtual_goal)) = self.run.assign(id) else {
            self.notes.push(Note::Recirculated { part: id });
            return Action::route(Routing::Recirculate);
        };
        self.notes.push(Note::Trial {
            part: id,
            trial,
            virtual_goal,
        });
        self.request(id, virtual_goal)
    }

    fn plan(&mut self, id: u64, reply: &Reply) -> Action {
        match reply {
            Reply::Planned { release } => match self.run.planned(id, *release) {
                Some(Planned::Again(virtual_goal)) => {
                    let source = self.run.source();
                    self.notes.push(Note::Transfer {
                        part: id,
                        virtual_goal,
                        source,
                    });
                    self.request(id, virtual_goal)
                }
                Some(Planned::Throw) => Action::route(Routing::Throw),
                None => self.stray(id, "plan of a part that is not a trial", Routing::Throw),
            },
            Reply::Refused { orientation, band } => self.refused(id, *orientation, band),
        }
    }

    fn outcome(&mut self, id: u64, measured: Option<&Measurement>) {
        match self.run.measured(id, measured) {
            Some(outcome) => {
                if !matches!(outcome, Outcome::NotLearned { .. }) {
                    self.run.keep_in(&mut self.memory);
                }
                let kind = self.run.kind().to_owned();
                self.notes.push(Note::Learned {
                    part: id,
                    kind,
                    outcome,
                });
            }
            None => self.notes.push(Note::Unlearned { part: id }),
        }
        self.ended();
    }

    fn done(&self) -> bool {
        self.run.done()
    }

    fn take_notes(&mut self) -> Vec<Note> {
        std::mem::take(&mut self.notes)
    }

    fn memory(&self) -> Option<&Memory> {
        Some(&self.memory)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_model::PhiInterval;

    const GOAL: Goal = Goal {
        x: 0.0,
        y: 0.4,
        phi: 0.872_664_625_997_164_8, // 50°
        y_dot: 0.0,
    };

    fn learning(trials: u32) -> Learning {
        Learning::new("block", GOAL, LearnSettings::default(), trials, Memory::default())
    }

    #[test]
    fn each_trial_is_requested_thrown_and_learned_into_the_memory() {
        let mut l = learning(3);
        assert_eq!(l.start(), "fresh", "nothing learned before");
        let Action::Request(r) = l.part(1, Lying::default()) else {
            panic!("the first trial is requested")
        };
        assert_eq!((r.goal, r.preview), (GOAL, false));
        assert_eq!(
            l.part(2, Lying::default()),
            Action::route(Routing::Recirculate),
            "one trial at a time"
        );
        let release = [0.24, 10.95, 0.25, 0.26];
        assert_eq!(l.plan(1, &Reply::Planned { release }), Action::route(Routing::Throw));
        // 2° short in φ: a step, learned into the memory.
        let z = Goal {
            phi: GOAL.phi - 2f64.to_radians(),
            ..GOAL
        };
        let m = Measurement {
            z,
            samples: 300,
            residual_pos: 3e-4,
            residual_phi: 1e-3,
        };
        l.outcome(1, Some(&m));
        let notes = l.take_notes();
        assert!(matches!(notes[0], Note::Trial { part: 1, trial: 1, .. }), "{notes:?}");
        assert!(matches!(notes[1], Note::Recirculated { part: 2 }), "{notes:?}");
        assert!(
            matches!(&notes[2], Note::Learned { part: 1, kind, outcome: Outcome::Step { .. } } if kind == "block"),
            "{notes:?}"
        );
        let kept = l.memory().and_then(|m| m.find("block", &GOAL, &Default::default()));
        assert_eq!(kept.map(|k| k.throws), Some(1), "the goal is kept");
        l.outcome(7, Some(&m));
        assert!(matches!(l.take_notes().as_slice(), [Note::Unlearned { part: 7 }]));
    }

    #[test]
    fn a_goal_out_of_reach_rejects_the_part_and_ends_the_loop() {
        let mut l = learning(3);
        assert!(matches!(l.part(1, Lying::default()), Action::Request(_)));
        let band = vec![PhiInterval { min: 0.1, max: 0.2 }];
        let refused = Reply::Refused {
            orientation: true,
            band: band.clone(),
        };
        // The loop pulls the virtual goal into the band, then gives up on the goal.
        let mut action = l.plan(1, &refused);
        for _ in 0..10 {
            if !matches!(action, Action::Request(_)) {
                break;
            }
            action = l.plan(1, &refused);
        }
        assert_eq!(action, Action::route(Routing::Reject));
        assert!(l.done());
        let notes = l.take_notes();
        assert!(
            notes.iter().any(|n| matches!(n, Note::OutOfReach { part: 1, .. })),
            "{notes:?}"
        );
        assert!(matches!(notes.last(), Some(Note::Ended { .. })), "{notes:?}");
        assert!(notes.iter().all(|n| n.part() != Some(2)));
    }
}
