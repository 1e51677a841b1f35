//! What a schedule that throws to many goals (the sort) learns from its throws: each goal
//! thrown to has its own [`Learner`] (section V-B's loop, with the configured strategy: the
//! secant's slopes once two throws show them), kept in [`Memory`] after every throw with how
//! many throws it learned from and whether the last met the threshold; and every throw learned
//! from is kept for the [`Transfer`] to goals never thrown to.

use std::collections::btree_map::{BTreeMap, Entry};
use throwcell_model::Goal;

use crate::learner::{from_array, to_array};
use crate::{LearnSettings, Learned, Learner, Measurement, Memory, Outcome, Reach, SameGoal, Sample, Transfer};

/// One goal's learning in this run.
#[derive(Debug, Clone, PartialEq)]
struct AtGoal {
    learner: Learner,
    /// Throws learned from at the goal, over every run.
    throws: u32,
}

/// The learning of a schedule over many goals, per part kind (its name in [`Memory`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Lessons {
    memory: Memory,
    settings: LearnSettings,
    /// The learner of each (kind, goal's exact coordinates) thrown to in this run.
    goals: BTreeMap<(String, [u64; 4]), AtGoal>,
}

fn key(kind: &str, goal: &Goal) -> (String, [u64; 4]) {
    (kind.into(), to_array(goal).map(f64::to_bits))
}

impl Lessons {
    /// Goes on from `memory` (what earlier runs learned), learning with `settings`.
    pub fn new(memory: Memory, settings: LearnSettings) -> Lessons {
        Lessons {
            memory,
            settings,
            goals: BTreeMap::new(),
        }
    }

    /// Everything learned, as the state file keeps it.
    pub fn memory(&self) -> &Memory {
        &self.memory
    }

    /// Where a throw of `kind` to `goal` aims when the goal was learned at, in this run or
    /// before: its virtual goal, and the throws it was learned from.
    pub fn aim(&self, kind: &str, goal: &Goal) -> Option<(Goal, u32)> {
        if let Some(g) = self.goals.get(&key(kind, goal)) {
            return Some((g.learner.virtual_goal(), g.throws));
        }
        let e = self.memory.find(kind, goal, &SameGoal::default())?;
        Some((from_array(e.virtual_goal), e.throws))
    }

    /// The correction learned for `kind` over its throws, to aim at a goal never thrown to;
    /// `None` before any throw of it.
    pub fn transfer(&self, kind: &str) -> Option<Transfer> {
        self.memory.transfer(kind)
    }

    /// Steps 2 and 3 of the loop at `goal` from a throw of `kind` aimed at `virtual_goal` with a
    /// plan whose release state is `release`, measured as `m`; `reach`: the virtual goals the
    /// cell can plan for there. The goal's entry in the memory says what happened: its virtual
    /// goal and slopes, the throws learned from, and `converged` only when this throw met the
    /// threshold.
    pub fn learn(
        &mut self,
        kind: &str,
        (goal, virtual_goal): (&Goal, &Goal),
        m: &Measurement,
        release: Option<[f64; 4]>,
        reach: &dyn Reach,
    ) -> Outcome {
        let at = self.at_goal(kind, goal, virtual_goal);
        let outcome = at.learner.observe(m, reach);
        let converged = matches!(outcome, Outcome::Converged { .. });
        let learned = !matches!(outcome, Outcome::NotLearned { .. });
        at.throws += u32::from(learned);
        let entry = Learned::of(kind, &at.learner, at.throws, converged);
        if learned || self.memory.find(kind, goal, &SameGoal::default()).is_some() {
            self.memory.remember(kind, goal, entry, &SameGoal::default());
        }
        if let (true, Some(u)) = (learned, release) {
            self.memory.record(Sample::new(kind, u, virtual_goal, &m.z));
        }
        outcome
    }

    /// The learner of `kind` at `goal`, for a throw aimed at `virtual_goal`: this run's when
    /// it aimed there; else one that starts there (a throw aimed before the last step, or a
    /// goal new to this run), with the slopes and throws learned at the goal in this run or
    /// before, else the transfer's slopes.
    fn at_goal(&mut self, kind: &str, goal: &Goal, virtual_goal: &Goal) -> &mut AtGoal {
        let k = key(kind, goal);
        let here = self.goals.get(&k);
        let aimed_here = here.is_some_and(|g| g.learner.virtual_goal() == *virtual_goal);
        let earlier = match (here, self.memory.find(kind, goal, &SameGoal::default())) {
            (Some(g), _) => Some((g.learner.slope(), g.throws)),
            (None, Some(e)) => Some((e.slope, e.throws)),
            (None, None) => None,
        };
        let (slope, throws) =
            earlier.unwrap_or_else(|| (self.memory.transfer(kind).map_or([1.0; 4], |t| t.slope()), 0));
        let fresh = AtGoal {
            learner: Learner::resume(*goal, *virtual_goal, slope, self.settings),
            throws,
        };
        match self.goals.entry(k) {
            Entry::Occupied(mut o) => {
                if !aimed_here {
                    o.insert(fresh);
                }
                o.into_mut()
            }
            Entry::Vacant(v) => v.insert(fresh),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Unbounded;

    const GOAL: Goal = Goal {
        x: -0.4,
        y: 0.2,
        phi: 1.0,
        y_dot: -1.0,
    };

    /// A plant that lands a throw aimed at ẑ at z = GOAL + 0.5 (ẑ − GOAL) + offset: a response
    /// half as steep as the model's, which K = I corrects only slowly.
    fn land(zhat: &Goal) -> Measurement {
        let z = |g: f64, v: f64, o: f64| g + 0.5 * (v - g) + o;
        let m = Goal {
            x: z(GOAL.x, zhat.x, 0.002),
            y: z(GOAL.y, zhat.y, -0.001),
            phi: z(GOAL.phi, zhat.phi, 0.02),
            y_dot: z(GOAL.y_dot, zhat.y_dot, 0.03),
        };
        Measurement::of(to_array(&m), 100, 1e-4, 1e-3)
    }

    #[test]
    fn each_goal_learns_with_the_secant_and_says_when_its_last_throw_met_the_threshold() {
        let mut l = Lessons::new(Memory::default(), LearnSettings::default());
        assert_eq!(l.aim("block", &GOAL), None);
        let mut outcomes = Vec::new();
        for _ in 0..8 {
            let zhat = l.aim("block", &GOAL).map_or(GOAL, |(v, _)| v);
            let o = l.learn(
                "block",
                (&GOAL, &zhat),
                &land(&zhat),
                Some([0.3, 11.0, 0.25, 0.4]),
                &Unbounded,
            );
            outcomes.push(o);
            if matches!(o, Outcome::Converged { .. }) {
                break;
            }
        }
        let e = &l.memory().entries[0];
        assert!(e.converged, "{outcomes:?}");
        assert_eq!(e.throws as usize, outcomes.len());
        assert!(outcomes.len() <= 5, "the secant finds the slope of 0.5: {outcomes:?}");
        assert!((e.slope[2] - 0.5).abs() < 1e-6, "{:?}", e.slope);
        assert_eq!(l.memory().samples.len(), outcomes.len());
        // A throw that misses again: the entry is no longer converged.
        let zhat = l.aim("block", &GOAL).map(|(v, _)| v).unwrap();
        let off = Measurement::of([GOAL.x + 0.01, GOAL.y, GOAL.phi, GOAL.y_dot], 100, 1e-4, 1e-3);
        assert!(matches!(
            l.learn("block", (&GOAL, &zhat), &off, None, &Unbounded),
            Outcome::Step { .. }
        ));
        assert!(!l.memory().entries[0].converged);
        // A throw not learned from (a poor fit) counts for nothing, and leaves it unconverged.
        let zhat = l.aim("block", &GOAL).map(|(v, _)| v).unwrap();
        let poor = Measurement::of(to_array(&GOAL), 3, 1e-4, 1e-3);
        let throws = l.memory().entries[0].throws;
        assert!(matches!(
            l.learn("block", (&GOAL, &zhat), &poor, None, &Unbounded),
            Outcome::NotLearned { .. }
        ));
        assert_eq!(l.memory().entries[0].throws, throws);
        assert!(!l.memory().entries[0].converged);
    }

    #[test]
    fn a_goal_learned_before_resumes_and_a_new_one_starts_from_the_transfer_slopes() {
        let mut l = Lessons::new(Memory::default(), LearnSettings::default());
        for _ in 0..3 {
            let zhat = l.aim("block", &GOAL).map_or(GOAL, |(v, _)| v);
            l.learn(
                "block",
                (&GOAL, &zhat),
                &land(&zhat),
                Some([0.3, 11.0, 0.25, 0.4]),
                &Unbounded,
            );
        }
        let again = Lessons::new(l.memory().clone(), LearnSettings::default());
        assert_eq!(
            again.aim("block", &GOAL),
            l.aim("block", &GOAL),
            "resumed from the state"
        );
        assert!(again.transfer("block").is_some());
        assert!(again.aim("h", &GOAL).is_none());
    }
}
