//! What the cell has learned, kept across runs: per part kind and goal, the virtual goal that
//! met the threshold and the slopes seen there. A goal learned before resumes from its entry; a
//! goal never thrown to starts from a correction fitted over the goals learned before, in the
//! coordinates of the release state the planner chooses for each goal ([`Transfer`]).

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use throwcell_model::Goal;

use crate::learner::{from_array, to_array};
use crate::norms::wrap;

/// The format [`Memory::to_json`] writes.
pub const FORMAT: u32 = 1;

/// What was learned at one goal for one part kind; goals as [x m, y m, φ rad, ẏ m/s].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Learned {
    pub kind: String,
    pub goal: [f64; 4],
    pub virtual_goal: [f64; 4],
    /// The secant's slopes ∂z_i/∂ẑ_i.
    pub slope: [f64; 4],
    /// Throws learned from at this goal, over every run.
    pub throws: u32,
    /// Whether the last throw met the threshold.
    pub converged: bool,
    /// The release state u = [θ, θ̇_t, r, t_f] the planner chose for the goal itself (not the
    /// virtual goal): where the transfer places this goal.
    #[serde(default)]
    pub release: Option<[f64; 4]>,
}

impl Learned {
    /// What `learner` holds now, for part kind `kind`; `release`: the plan's release state for
    /// the goal itself, when known.
    pub fn of(
        kind: &str,
        learner: &crate::Learner,
        throws: u32,
        converged: bool,
        release: Option<[f64; 4]>,
    ) -> Learned {
        Learned {
            kind: kind.into(),
            goal: to_array(&learner.goal()),
            virtual_goal: to_array(&learner.virtual_goal()),
            slope: learner.slope(),
            throws,
            converged,
            release,
        }
    }
}

/// Everything learned, as the `--state` file holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Memory {
    pub format: u32,
    pub entries: Vec<Learned>,
}

impl Default for Memory {
    fn default() -> Self {
        Memory {
            format: FORMAT,
            entries: Vec::new(),
        }
    }
}

/// A state file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum MemoryError {
    #[error("not a learning state: {0}")]
    Parse(#[from] serde_json::Error),
    #[error("learning state format {found}, this build reads {FORMAT}")]
    Format { found: u32 },
}

/// Two goals are the same goal when every component is within these bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SameGoal {
    /// x and y, m (1 mm).
    pub pos: f64,
    /// φ, rad (0.1°).
    pub phi: f64,
    /// ẏ, m/s (0.01).
    pub y_dot: f64,
}

impl Default for SameGoal {
    fn default() -> Self {
        SameGoal {
            pos: 1e-3,
            phi: 0.1f64.to_radians(),
            y_dot: 0.01,
        }
    }
}

impl SameGoal {
    fn holds(&self, a: &[f64; 4], b: &Goal) -> bool {
        (a[0] - b.x).abs() <= self.pos
            && (a[1] - b.y).abs() <= self.pos
            && wrap(a[2] - b.phi).abs() <= self.phi
            && (a[3] - b.y_dot).abs() <= self.y_dot
    }
}

/// Where a goal's learning starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    pub virtual_goal: Goal,
    pub slope: [f64; 4],
    pub source: Source,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Nothing learned for this part kind: the goal itself, slopes 1.
    Fresh,
    /// This goal was learned before: its entry.
    Resumed,
    /// The correction fitted over `goals` goals learned elsewhere.
    Transferred { goals: usize },
}

impl Source {
    pub fn name(&self) -> &'static str {
        match self {
            Source::Fresh => "fresh",
            Source::Resumed => "resumed",
            Source::Transferred { .. } => "transferred",
        }
    }
}

/// The release-state components the transfer fits over, with their scales in its distance:
/// θ̇_t 0.5 rad/s, r 0.02 m, t_f 0.05 s. The orientation error grows with the spin the
/// stopper's push leaves (θ̇_t, r) times the flight time; the release angle θ is left out,
/// which predicted each of five learned goals from the other four better (leave one out,
/// 0.02° rms in φ against 0.10° with θ at 0.2 rad).
const FEATURES: [(usize, f64); 3] = [(1, 0.5), (2, 0.02), (3, 0.05)];
/// The transfer's kernel width in scaled units, and its ridge on the correction's slopes
/// relative to the total weight (leave one out: a ridge of 0.05 gave 0.23° rms, 1e-2 0.06°).
const BANDWIDTH: f64 = 2.0;
const RIDGE: f64 = 1e-3;

impl Memory {
    /// Reads a state file's text (JSON has no NaN or infinity, so every value read is finite).
    pub fn from_json(text: &str) -> Result<Memory, MemoryError> {
        let m: Memory = serde_json::from_str(text)?;
        if m.format != FORMAT {
            return Err(MemoryError::Format { found: m.format });
        }
        Ok(m)
    }

    pub fn to_json(&self) -> String {
        // A struct of numbers, strings and booleans always serialises.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The entry of `kind` at `goal`, if one was learned.
    pub fn find(&self, kind: &str, goal: &Goal, same: &SameGoal) -> Option<&Learned> {
        self.entries
            .iter()
            .find(|e| e.kind == kind && same.holds(&e.goal, goal))
    }

    /// Where the learning of `kind` at `goal` starts when nothing is transferred: its own
    /// entry, else the goal itself.
    pub fn start(&self, kind: &str, goal: &Goal, same: &SameGoal) -> Start {
        match self.find(kind, goal, same) {
            Some(e) => Start {
                virtual_goal: from_array(e.virtual_goal),
                slope: e.slope,
                source: Source::Resumed,
            },
            None => Start {
                virtual_goal: *goal,
                slope: [1.0; 4],
                source: Source::Fresh,
            },
        }
    }

    /// The correction learned for `kind` at the goals that converged, to start a new goal
    /// from; `None` when there are none.
    pub fn transfer(&self, kind: &str) -> Option<Transfer> {
        let learned: Vec<Learned> = self
            .entries
            .iter()
            .filter(|e| e.kind == kind && e.converged && e.release.is_some())
            .cloned()
            .collect();
        (!learned.is_empty()).then_some(Transfer { learned })
    }

    /// Keeps what was learned of `kind` at `goal`, replacing the goal's earlier entry.
    pub fn remember(&mut self, kind: &str, goal: &Goal, learned: Learned, same: &SameGoal) {
        self.entries.retain(|e| !(e.kind == kind && same.holds(&e.goal, goal)));
        self.entries.push(learned);
    }
}

/// The corrections ẑ − z_d learned at some goals, to start a goal never thrown to. What the
/// plant does differently from the model follows the throw (how fast, how far out, how long
/// the flight), so the corrections are fitted over the release state u the planner chose for
/// each goal: a locally weighted affine fit in u's θ̇_t, r and t_f (Gaussian weights, a ridge on the slopes so
/// that a few goals give their weighted mean), and the weighted mean of their slopes.
#[derive(Debug, Clone, PartialEq)]
pub struct Transfer {
    learned: Vec<Learned>,
}

impl Transfer {
    /// The goals it was learned at.
    pub fn goals(&self) -> usize {
        self.learned.len()
    }

    /// Where the learning of `goal` starts, given the release state `release` the planner
    /// chose for the goal itself.
    pub fn start(&self, goal: &Goal, release: &[f64; 4]) -> Start {
        let mut a = SMatrix::<f64, 4, 4>::zeros();
        let mut b = SMatrix::<f64, 4, 4>::zeros();
        let (mut total, mut slope) = (0.0, [0.0; 4]);
        for e in &self.learned {
            let Some(u) = e.release else { continue };
            let du = FEATURES.map(|(i, scale)| (u[i] - release[i]) / scale);
            let w = (-du.iter().map(|d| d * d).sum::<f64>() / (2.0 * BANDWIDTH * BANDWIDTH)).exp();
            let row = SVector::<f64, 4>::from([1.0, du[0], du[1], du[2]]);
            let offset: [f64; 4] = std::array::from_fn(|i| wrap_if_phi(i, e.virtual_goal[i] - e.goal[i]));
            a += w * row * row.transpose();
            for (k, o) in offset.iter().enumerate() {
                b.set_column(k, &(b.column(k) + w * *o * row));
            }
            total += w;
            for (s, es) in slope.iter_mut().zip(e.slope) {
                *s += w * es;
            }
        }
        let fresh = Start {
            virtual_goal: *goal,
            slope: [1.0; 4],
            source: Source::Fresh,
        };
        if total.is_nan() || total <= 1e-12 {
            return fresh;
        }
        for i in 1..4 {
            a[(i, i)] += RIDGE * total;
        }
        let Some(coef) = a.lu().solve(&b) else { return fresh };
        let at = to_array(goal);
        let mut virtual_goal = from_array(std::array::from_fn(|k| at[k] + coef[(0, k)]));
        virtual_goal.phi = wrap(virtual_goal.phi);
        Start {
            virtual_goal,
            slope: slope.map(|s| s / total),
            source: Source::Transferred { goals: self.goals() },
        }
    }
}

fn wrap_if_phi(i: usize, v: f64) -> f64 {
    if i == 2 {
        wrap(v)
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(x: f64, y: f64, phi_deg: f64, y_dot: f64) -> Goal {
        Goal {
            x,
            y,
            phi: phi_deg.to_radians(),
            y_dot,
        }
    }

    /// An entry whose correction is `offset(goal)`.
    fn entry(goal: Goal, offset: impl Fn(&Goal) -> [f64; 4]) -> Learned {
        let o = offset(&goal);
        let z = to_array(&goal);
        Learned {
            kind: "block".into(),
            goal: z,
            virtual_goal: std::array::from_fn(|i| z[i] + o[i]),
            slope: [1.0, 1.0, 0.45, 1.0],
            throws: 3,
            converged: true,
            release: Some(release_of(&goal)),
        }
    }

    /// A release state that varies with the goal, as the planner's does.
    fn release_of(q: &Goal) -> [f64; 4] {
        [0.1 - q.x, 11.5 + q.y_dot * 0.3, 0.22 + 0.1 * q.y, 0.3 + 0.05 * q.phi]
    }

    #[test]
    fn the_state_file_round_trips_and_resumes_its_goal() {
        let mut m = Memory::default();
        let goal = g(0.0, 0.4, 50.0, 0.0);
        m.remember(
            "block",
            &goal,
            entry(goal, |_| [1e-3, 0.0, 0.1, 0.0]),
            &SameGoal::default(),
        );
        let back = Memory::from_json(&m.to_json()).unwrap();
        assert_eq!(back, m);
        // Within the tolerance it is the same goal.
        let near = g(0.0005, 0.4, 50.05, 0.0);
        let s = back.start("block", &near, &SameGoal::default());
        assert_eq!(s.source, Source::Resumed);
        assert_eq!(s.virtual_goal, from_array(m.entries[0].virtual_goal));
        assert_eq!(s.slope, [1.0, 1.0, 0.45, 1.0]);
        // Another kind starts fresh.
        assert_eq!(back.start("h", &goal, &SameGoal::default()).source, Source::Fresh);
    }

    #[test]
    fn remembering_a_goal_again_replaces_its_entry() {
        let mut m = Memory::default();
        let goal = g(0.0, 0.4, 50.0, 0.0);
        let same = SameGoal::default();
        m.remember("block", &goal, entry(goal, |_| [0.0, 0.0, 0.1, 0.0]), &same);
        m.remember("block", &goal, entry(goal, |_| [0.0, 0.0, 0.2, 0.0]), &same);
        assert_eq!(m.entries.len(), 1);
        assert!((m.entries[0].virtual_goal[2] - goal.phi - 0.2).abs() < 1e-12);
    }

    #[test]
    fn bad_state_files_are_named() {
        assert!(matches!(Memory::from_json("{"), Err(MemoryError::Parse(_))));
        let m = Memory {
            format: 7,
            entries: vec![],
        };
        assert!(matches!(
            Memory::from_json(&m.to_json()),
            Err(MemoryError::Format { found: 7 })
        ));
        let text = Memory::default().to_json().replace(
            "[]",
            r#"[{"kind":"block","goal":[0,0.4,1,0],
            "virtual_goal":[0,0.4,1e999,0],"slope":[1,1,1,1],"throws":1,"converged":true}]"#,
        );
        let e = Memory::from_json(&text).unwrap_err();
        assert!(e.to_string().contains("out of range"), "{e}");
    }

    #[test]
    fn a_goal_never_thrown_to_starts_from_the_corrections_learned_around_it() {
        // A correction that varies smoothly with the release state, learned at five goals.
        let offset = |q: &Goal| {
            let u = release_of(q);
            [
                0.5e-3,
                -0.3e-3,
                (6.0 + 4.0 * u[0] - 2.0 * (u[1] - 11.5)).to_radians(),
                0.004,
            ]
        };
        let mut m = Memory::default();
        for q in [
            g(-0.2, 0.3, 40.0, -1.0),
            g(0.1, 0.3, 60.0, -0.2),
            g(-0.05, 0.4, 50.0, 0.0),
            g(-0.2, 0.5, 30.0, -0.5),
            g(0.1, 0.5, 45.0, -0.8),
        ] {
            m.remember("block", &q, entry(q, offset), &SameGoal::default());
        }
        let new = g(0.0, 0.45, 48.0, -0.4);
        assert_eq!(m.start("block", &new, &SameGoal::default()).source, Source::Fresh);
        let t = m.transfer("block").expect("five converged goals");
        let s = t.start(&new, &release_of(&new));
        assert_eq!(s.source, Source::Transferred { goals: 5 });
        let want = offset(&new);
        let got = to_array(&s.virtual_goal);
        let phi_err = (got[2] - new.phi - want[2]).to_degrees().abs();
        assert!(phi_err < 0.3, "transferred φ correction off by {phi_err}°");
        assert!((got[0] - new.x - want[0]).abs() < 1e-4);
        assert!((s.slope[2] - 0.45).abs() < 1e-12);
        // Goals that did not converge, or whose release state is unknown, are not transferred from.
        let mut unconverged = m.clone();
        unconverged.entries.iter_mut().for_each(|e| e.converged = false);
        assert!(unconverged.transfer("block").is_none());
        let mut unknown = m.clone();
        unknown.entries.iter_mut().for_each(|e| e.release = None);
        assert!(unknown.transfer("block").is_none());
        assert!(m.transfer("h").is_none());
    }
}
