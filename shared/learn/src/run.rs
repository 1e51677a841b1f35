//! The learn scenario's decisions: every arriving part is a trial thrown at the virtual goal
//! of section V-B's loop, until a measured throw meets the threshold or the trials run out.
//! Pure bookkeeping; the scheduler process wires it to the bus and keeps the state file.

use crate::{
    LearnSettings, Learned, Learner, Measurement, Memory, Outcome, PhiBand, Reach, SameGoal, Sample, Source, Start,
    Transfer, Unbounded,
};
use std::collections::BTreeMap;
use throwcell_model::{Goal, PhiInterval};

/// How far inside the planner's reachable band a pulled-back orientation lands: 0.2°.
pub const BAND_INSET: f64 = 0.2 * std::f64::consts::PI / 180.0;
/// Plans tried for one part; the last is for the goal itself.
const MAX_PLANS_PER_PART: u32 = 6;

/// Why the planner refused a virtual goal.
#[derive(Debug, Clone, PartialEq)]
pub enum Refused {
    /// The landing point is reachable only with these orientations.
    Orientation(Vec<PhiInterval>),
    /// Anything else: beyond the arm's limits, no flight, no feasible plan.
    Other,
}

/// What to do after a refusal.
#[derive(Debug, Clone, PartialEq)]
pub enum Replan {
    /// Plan the same part again for this virtual goal.
    Again(Goal),
    /// The goal itself is out of reach: the run ends, and says where the cell can reach
    /// (the band, when the planner gave one).
    OutOfReach(Vec<PhiInterval>),
}

/// What to do once a part's plan is made.
#[derive(Debug, Clone, PartialEq)]
pub enum Planned {
    /// Throw it.
    Throw,
    /// The plan was for the goal itself, or for the transferred virtual goal it gave, to look
    /// the transfer's correction up at its release state: plan the part again for this virtual
    /// goal.
    Again(Goal),
}

/// Where the run is.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    Learning,
    /// Trial `trial` (1-based) met the threshold on the measured error.
    Converged {
        trial: u32,
    },
    /// Every trial was thrown without meeting the threshold.
    Exhausted,
    /// The error grew throw after throw: the loop stopped (see [`Outcome::Diverged`]).
    Diverged,
    /// The goal cannot be planned at all.
    OutOfReach(Vec<PhiInterval>),
}

/// What a trial's plan is asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Aim {
    /// The plan asked for is thrown once made.
    Throw,
    /// The plan asked for is the goal's own, to look the transfer up at its release state.
    Probe,
    /// The plan asked for is the transferred virtual goal's, to look the transfer up again at
    /// its release state (see [`Transfer::refine`]).
    Refine(Start),
}

/// A trial's part.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Trial {
    Planning {
        requested: Goal,
        plans: u32,
        aim: Aim,
    },
    /// Thrown at `virtual_goal` with a plan whose release state is `release`.
    Thrown {
        virtual_goal: Goal,
        release: [f64; 4],
    },
    Done,
}

/// The learning loop over the parts of one run.
#[derive(Debug, Clone)]
pub struct LearnRun {
    kind: String,
    settings: LearnSettings,
    learner: Learner,
    /// Where the first trial aimed from; a pending transfer waits for the goal's own plan.
    source: Source,
    transfer: Option<Transfer>,
    /// The throws learned from that are not yet taken into the state ([`LearnRun::take_samples`]).
    samples: Vec<Sample>,
    trials: u32,
    started: u32,
    learned_from: u32,
    earlier_throws: u32,
    band: Option<PhiBand>,
    progress: Progress,
    parts: BTreeMap<u64, (u32, Trial)>,
}

impl LearnRun {
    /// At most `trials` throws of part kind `kind` at `goal`, starting from `start` (see
    /// [`crate::Memory::start`]); `earlier_throws` were learned from in earlier runs.
    pub fn new(
        kind: &str,
        goal: Goal,
        settings: LearnSettings,
        trials: u32,
        start: &Start,
        earlier_throws: u32,
    ) -> Self {
        LearnRun {
            kind: kind.into(),
            settings,
            learner: Learner::resume(goal, start.virtual_goal, start.slope, settings),
            source: start.source,
            transfer: None,
            samples: Vec::new(),
            trials,
            started: 0,
            learned_from: 0,
            earlier_throws,
            band: None,
            progress: Progress::Learning,
            parts: BTreeMap::new(),
        }
    }

    /// At most `trials` throws of part kind `kind` at `goal`, starting from what `memory`
    /// learned: the goal's own entry, else (once the goal's own plan is in) the transfer of
    /// the kind's throws, else the goal itself; with the name of where it starts.
    pub fn from_memory(
        kind: &str,
        goal: Goal,
        settings: LearnSettings,
        trials: u32,
        memory: &Memory,
    ) -> (Self, &'static str) {
        let same = SameGoal::default();
        let start = memory.start(kind, &goal, &same);
        let earlier = memory.find(kind, &goal, &same).map_or(0, |e| e.throws);
        let run = LearnRun::new(kind, goal, settings, trials, &start, earlier);
        match (start.source, memory.transfer(kind)) {
            (Source::Fresh, Some(t)) => (run.with_transfer(t), "transferred"),
            (s, _) => (run, s.name()),
        }
    }

    /// Keeps in `memory` what the run learned at its goal, and the throws it learned from
    /// since the last call.
    pub fn keep_in(&mut self, memory: &mut Memory) {
        memory.remember(&self.kind, &self.learner.goal(), self.learned(), &SameGoal::default());
        for sample in self.take_samples() {
            memory.record(sample);
        }
    }

    /// A fresh run that starts from `transfer`: its first part is planned for the goal itself
    /// first, and that plan's release state places the goal among the throws learned from;
    /// then for the virtual goal that gives, to look the correction up at that plan's release.
    pub fn with_transfer(mut self, transfer: Transfer) -> Self {
        if self.source == Source::Fresh {
            self.transfer = Some(transfer);
        }
        self
    }

    /// The throws learned from since the last call, for the state.
    pub fn take_samples(&mut self) -> Vec<Sample> {
        std::mem::take(&mut self.samples)
    }

    /// The part kind learned.
    pub fn kind(&self) -> &str {
        &self.kind
    }

    /// Where the first trial aimed from.
    pub fn source(&self) -> Source {
        self.source
    }

    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// Whether the run needs no more parts and every trial has ended.
    pub fn done(&self) -> bool {
        self.progress != Progress::Learning && self.parts.values().all(|(_, t)| *t == Trial::Done)
    }

    pub fn learner(&self) -> &Learner {
        &self.learner
    }

    /// A part arrived: its trial number and the virtual goal to plan for, or `None` to let it
    /// pass (the run is over, or the last trial's outcome is not in yet: each trial aims from
    /// the one before).
    pub fn assign(&mut self, part: u64) -> Option<(u32, Goal)> {
        if let Some((trial, Trial::Planning { requested, .. })) = self.parts.get(&part) {
            return Some((*trial, *requested));
        }
        let busy = self.parts.values().any(|(_, t)| *t != Trial::Done);
        if self.progress != Progress::Learning || busy || self.started >= self.trials || self.parts.contains_key(&part)
        {
            return None;
        }
        self.started += 1;
        let (requested, aim) = match self.transfer {
            Some(_) => (self.learner.goal(), Aim::Probe),
            None => (self.learner.virtual_goal(), Aim::Throw),
        };
        self.parts.insert(
            part,
            (
                self.started,
                Trial::Planning {
                    requested,
                    plans: 1,
                    aim,
                },
            ),
        );
        Some((self.started, requested))
    }

    /// Whether the plan asked for the part is a preview for the transfer, not to be thrown.
    pub fn preview(&self, part: u64) -> bool {
        matches!(
            self.parts.get(&part),
            Some((
                _,
                Trial::Planning {
                    aim: Aim::Probe | Aim::Refine(_),
                    ..
                }
            ))
        )
    }

    /// The part's plan was made, with release state `release` = [θ, θ̇_t, r, t_f]; `None` for
    /// a part that is not planning.
    pub fn planned(&mut self, part: u64, release: [f64; 4]) -> Option<Planned> {
        let (trial, Trial::Planning { requested, plans, aim }) = self.parts.get(&part).copied()? else {
            return None;
        };
        let goal = self.learner.goal();
        // A preview is never thrown: the plan after it is asked for with the intent to throw.
        let (next, aim) = match (aim, &self.transfer) {
            (Aim::Throw, _) => {
                let thrown = Trial::Thrown {
                    virtual_goal: requested,
                    release,
                };
                self.parts.insert(part, (trial, thrown));
                return Some(Planned::Throw);
            }
            (Aim::Probe, Some(transfer)) => {
                let start = transfer.start(&goal, &release);
                (Some(start), Aim::Refine(start))
            }
            (Aim::Refine(first), Some(transfer)) => {
                let next = transfer.refine(&goal, &first, &release);
                self.transfer = None;
                (next, Aim::Throw)
            }
            (_, None) => (None, Aim::Throw),
        };
        if let Some(start) = next {
            self.learner = Learner::resume(goal, start.virtual_goal, start.slope, self.settings);
            self.source = start.source;
        }
        let requested = next.map_or(requested, |s| s.virtual_goal);
        let again = Trial::Planning {
            requested,
            plans: plans + 1,
            aim,
        };
        self.parts.insert(part, (trial, again));
        Some(Planned::Again(requested))
    }

    /// The planner refused the part's virtual goal.
    pub fn refused(&mut self, part: u64, why: Refused) -> Option<Replan> {
        let Some((trial, Trial::Planning { requested, plans, .. })) = self.parts.get(&part).copied() else {
            return None;
        };
        let goal = self.learner.goal();
        // A refused probe or transferred goal spends the transfer: the loop's pull-back goes on.
        self.transfer = None;
        let band = match &why {
            Refused::Orientation(b) => b.clone(),
            Refused::Other => Vec::new(),
        };
        let decision = if requested == goal {
            Replan::OutOfReach(band)
        } else if plans + 1 >= MAX_PLANS_PER_PART {
            // The last plan tried is the goal itself: either it plans, or the run learns that
            // it is out of reach.
            Replan::Again(goal)
        } else {
            let next = match why {
                Refused::Orientation(band) => {
                    let band = PhiBand::new(band, BAND_INSET);
                    let next = self.learner.pull_back(&band);
                    self.band = Some(band);
                    next
                }
                Refused::Other => self.learner.plan_refused(),
            };
            // Nothing left to try: the goal itself.
            Replan::Again(if next == requested { goal } else { next })
        };
        match &decision {
            Replan::Again(g) => {
                self.parts.insert(
                    part,
                    (
                        trial,
                        Trial::Planning {
                            requested: *g,
                            plans: plans + 1,
                            aim: Aim::Throw,
                        },
                    ),
                );
            }
            Replan::OutOfReach(band) => {
                self.progress = Progress::OutOfReach(band.clone());
                self.parts.insert(part, (trial, Trial::Done));
            }
        }
        Some(decision)
    }

    /// The camera's outcome of the part's throw; `None` when the flight was not measured. The
    /// learner's verdict, or `None` for a part that was not thrown in this run or is not
    /// learned from.
    pub fn measured(&mut self, part: u64, m: Option<&Measurement>) -> Option<Outcome> {
        let (trial, Trial::Thrown { virtual_goal, release }) = self.parts.get(&part).copied()? else {
            return None;
        };
        let outcome = m.map(|m| {
            let reach: &dyn Reach = match &self.band {
                Some(b) => b,
                None => &Unbounded,
            };
            self.learner.observe(m, reach)
        });
        match outcome {
            Some(Outcome::Converged { .. }) => {
                self.learned_from += 1;
                self.progress = Progress::Converged { trial };
            }
            Some(Outcome::Step { .. }) => self.learned_from += 1,
            Some(Outcome::Diverged { .. }) => {
                self.learned_from += 1;
                self.progress = Progress::Diverged;
            }
            Some(Outcome::NotLearned { .. }) | None => {}
        }
        if let (Some(m), Some(Outcome::Converged { .. } | Outcome::Step { .. } | Outcome::Diverged { .. })) =
            (m, &outcome)
        {
            self.samples.push(Sample::new(&self.kind, release, &virtual_goal, &m.z));
        }
        self.end_trial(part, trial);
        outcome
    }

    fn end_trial(&mut self, part: u64, trial: u32) {
        self.parts.insert(part, (trial, Trial::Done));
        if self.progress == Progress::Learning && self.started >= self.trials {
            self.progress = Progress::Exhausted;
        }
    }

    /// What the run has learned, for the state file.
    pub fn learned(&self) -> Learned {
        let converged = matches!(self.progress, Progress::Converged { .. });
        Learned::of(
            &self.kind,
            &self.learner,
            self.earlier_throws + self.learned_from,
            converged,
        )
    }
}

#[cfg(test)]
#[path = "run_tests.rs"]
mod tests;
