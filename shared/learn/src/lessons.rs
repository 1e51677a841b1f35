//! What a schedule that throws to many goals (the sort) learns from its throws: each throw
//! measured moves its goal's entry in [`Memory`], and is kept for the [`Transfer`] to goals
//! never thrown to.

use throwcell_model::Goal;

use crate::{Learned, Memory, SameGoal, Sample, Transfer};

/// A throw that landed too far off its goal to be learned from: a failure, not a correction.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the throw landed too far off to learn from (φ off by {phi_error} rad)")]
pub struct TooFarOff {
    /// e_φ (26), rad.
    pub phi_error: f64,
}

/// The learning of a schedule over many goals, per part kind (its name in [`Memory`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Lessons {
    memory: Memory,
    /// A throw off by more than this is not learned from (`[learn]`'s `max_error`).
    max_error: Goal,
}

impl Lessons {
    /// Goes on from `memory` (what earlier runs learned).
    pub fn new(memory: Memory, max_error: Goal) -> Lessons {
        Lessons { memory, max_error }
    }

    /// Everything learned, as the state file keeps it.
    pub fn memory(&self) -> &Memory {
        &self.memory
    }

    /// The correction learned for `kind`, to aim a throw with; `None` before any throw of it.
    pub fn transfer(&self, kind: &str) -> Option<Transfer> {
        self.memory.transfer(kind)
    }

    /// The paper's update (eq 27, K = I) from one throw of `kind` to `goal`, aimed at
    /// `virtual_goal` with a plan whose release state is `release`, measured at `z`: the
    /// virtual goal that would have landed it, kept as what the cell learned at the goal.
    pub fn learn(
        &mut self,
        kind: &str,
        goal: &Goal,
        virtual_goal: &Goal,
        z: [f64; 4],
        release: Option<[f64; 4]>,
    ) -> Result<(), TooFarOff> {
        let d = [goal.x, goal.y, goal.phi, goal.y_dot];
        let v = [virtual_goal.x, virtual_goal.y, virtual_goal.phi, virtual_goal.y_dot];
        // φ's error within ±π: a part turned over is aimed at φ = π, and seen at −π + ε.
        let wrap = |a: f64| a - std::f64::consts::TAU * ((a + std::f64::consts::PI) / std::f64::consts::TAU).floor();
        let e: [f64; 4] = std::array::from_fn(|i| if i == 2 { wrap(d[i] - z[i]) } else { d[i] - z[i] });
        let max = &self.max_error;
        if e[0].hypot(e[1]) > max.x || e[2].abs() > max.phi || e[3].abs() > max.y_dot {
            return Err(TooFarOff { phi_error: e[2] });
        }
        let learned = Learned {
            kind: kind.into(),
            goal: d,
            virtual_goal: std::array::from_fn(|i| v[i] + e[i]),
            slope: [1.0; 4],
            throws: 1,
            converged: true,
        };
        self.memory.remember(kind, goal, learned, &SameGoal::default());
        if let Some(u) = release {
            let z = Goal {
                x: z[0],
                y: z[1],
                phi: z[2],
                y_dot: z[3],
            };
            self.memory.record(Sample::new(kind, u, virtual_goal, &z));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOAL: Goal = Goal {
        x: -0.4,
        y: 0.2,
        phi: 1.0,
        y_dot: -1.0,
    };

    #[test]
    fn a_throw_moves_its_goal_and_is_kept_for_the_transfer() {
        let mut l = Lessons::new(Memory::default(), crate::LearnSettings::default().max_error);
        assert!(l.transfer("block").is_none());
        let z = [GOAL.x + 1e-3, GOAL.y, GOAL.phi + 0.01, GOAL.y_dot];
        l.learn("block", &GOAL, &GOAL, z, Some([0.3, 11.0, 0.25, 0.4])).unwrap();
        let e = &l.memory().entries[0];
        assert!((e.virtual_goal[0] - (GOAL.x - 1e-3)).abs() < 1e-12);
        assert!((e.virtual_goal[2] - (GOAL.phi - 0.01)).abs() < 1e-12);
        assert_eq!(l.transfer("block").map(|t| t.throws()), Some(1));
        let far = [GOAL.x, GOAL.y, GOAL.phi + 1.0, GOAL.y_dot];
        assert!(l.learn("block", &GOAL, &GOAL, far, None).is_err());
        assert_eq!(l.memory().samples.len(), 1);
    }
}
