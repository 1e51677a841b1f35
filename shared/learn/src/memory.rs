//! What the cell has learned, kept across runs: per part kind and goal, the virtual goal that
//! met the threshold and the slopes seen there, and every throw learned from. A goal learned
//! before resumes from its entry; a goal never thrown to starts from a correction fitted over
//! the throws, in the coordinates of the release state the planner chose for each ([`Transfer`]).

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use throwcell_model::Goal;

use crate::learner::{from_array, to_array};
use crate::norms::wrap;

/// The format [`Memory::to_json`] writes. Format 1 (entries only, each with its goal's release
/// state) is still read: its entries resume their goals, and the transfer starts from new throws.
pub const FORMAT: u32 = 2;
/// Throws kept per part kind for the transfer; the oldest go first.
pub const MAX_SAMPLES: usize = 2000;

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
}

impl Learned {
    /// What `learner` holds now, for part kind `kind`.
    pub fn of(kind: &str, learner: &crate::Learner, throws: u32, converged: bool) -> Learned {
        Learned {
            kind: kind.into(),
            goal: to_array(&learner.goal()),
            virtual_goal: to_array(&learner.virtual_goal()),
            slope: learner.slope(),
            throws,
            converged,
        }
    }
}

/// One throw learned from: the release state u = [θ, θ̇_t, r, t_f] of its plan, the virtual goal
/// ẑ it was planned for, and z as the camera measured it at the goal's time. It says: to land
/// at z, throw at ẑ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    pub kind: String,
    pub release: [f64; 4],
    pub virtual_goal: [f64; 4],
    pub measured: [f64; 4],
}

impl Sample {
    /// The throw of `kind` planned with release state `release` for `virtual_goal`, measured at `z`.
    pub fn new(kind: &str, release: [f64; 4], virtual_goal: &Goal, z: &Goal) -> Sample {
        Sample {
            kind: kind.into(),
            release,
            virtual_goal: to_array(virtual_goal),
            measured: to_array(z),
        }
    }

    /// ẑ − z, φ wrapped: the correction that would have landed this throw's virtual goal.
    fn offset(&self) -> [f64; 4] {
        std::array::from_fn(|i| wrap_if_phi(i, self.virtual_goal[i] - self.measured[i]))
    }
}

/// Everything learned, as the `--state` file holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Memory {
    pub format: u32,
    pub entries: Vec<Learned>,
    /// Every throw learned from, oldest first, at most [`MAX_SAMPLES`] per kind.
    #[serde(default)]
    pub samples: Vec<Sample>,
}

impl Default for Memory {
    fn default() -> Self {
        Memory {
            format: FORMAT,
            entries: Vec::new(),
            samples: Vec::new(),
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
    /// The correction fitted over `throws` throws learned from elsewhere.
    Transferred { throws: usize },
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
/// θ 0.2 rad, θ̇_t 0.5 rad/s, r 0.02 m, t_f 0.05 s; its kernel width in scaled units; and its
/// ridge on the correction's slopes relative to the total weight. Chosen on the simulated cell
/// by fitting the throws of five learned goals and predicting the learned correction at 25
/// seeded random goals over x −0.2–0.1 m, y 0.3–0.5 m, φ −20–60°, ẏ −1–0: 0.43° rms in φ, where
/// the converged goals alone, placed by their own plans' release states, gave 1.0°.
const FEATURES: [(usize, f64); 4] = [(0, 0.2), (1, 0.5), (2, 0.02), (3, 0.05)];
const BANDWIDTH: f64 = 4.0;
const RIDGE: f64 = 1e-3;

impl Memory {
    /// Reads a state file's text (JSON has no NaN or infinity, so every value read is finite).
    pub fn from_json(text: &str) -> Result<Memory, MemoryError> {
        let mut value: serde_json::Value = serde_json::from_str(text)?;
        let found = value.get("format").and_then(serde_json::Value::as_u64).unwrap_or(0) as u32;
        if found == 1 {
            // Format 1's entries carried their goal's release state; its throws were not kept.
            if let Some(entries) = value.get_mut("entries").and_then(serde_json::Value::as_array_mut) {
                for e in entries.iter_mut().filter_map(serde_json::Value::as_object_mut) {
                    e.remove("release");
                }
            }
            value["format"] = FORMAT.into();
        }
        let m: Memory = serde_json::from_value(value)?;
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

    /// The correction learned for `kind` from its throws, to start a new goal from; `None`
    /// when none was learned from. Its slopes are the mean of the converged goals' (1 without).
    pub fn transfer(&self, kind: &str) -> Option<Transfer> {
        let samples: Vec<Sample> = self.samples.iter().filter(|s| s.kind == kind).cloned().collect();
        let converged: Vec<&Learned> = self.entries.iter().filter(|e| e.kind == kind && e.converged).collect();
        let slope = match converged.len() {
            0 => [1.0; 4],
            n => std::array::from_fn(|i| converged.iter().map(|e| e.slope[i]).sum::<f64>() / n as f64),
        };
        (!samples.is_empty()).then_some(Transfer { samples, slope })
    }

    /// Keeps what was learned of `kind` at `goal`, replacing the goal's earlier entry.
    pub fn remember(&mut self, kind: &str, goal: &Goal, learned: Learned, same: &SameGoal) {
        self.entries.retain(|e| !(e.kind == kind && same.holds(&e.goal, goal)));
        self.entries.push(learned);
    }

    /// Keeps a throw learned from; beyond [`MAX_SAMPLES`] of its kind, the oldest is dropped.
    pub fn record(&mut self, sample: Sample) {
        let same_kind = self.samples.iter().filter(|s| s.kind == sample.kind).count();
        if same_kind >= MAX_SAMPLES {
            if let Some(i) = self.samples.iter().position(|s| s.kind == sample.kind) {
                self.samples.remove(i);
            }
        }
        self.samples.push(sample);
    }
}

/// The corrections ẑ − z learned from throws, to start a goal never thrown to. What the plant
/// does differently from the model follows the throw (where the arm lets go, how fast, how far
/// out, how long the flight), so the corrections are fitted over the release state u of each
/// throw's plan: a locally weighted affine fit in u (Gaussian weights, a ridge on the slopes so
/// that a few throws give their weighted mean).
#[derive(Debug, Clone, PartialEq)]
pub struct Transfer {
    samples: Vec<Sample>,
    slope: [f64; 4],
}

impl Transfer {
    /// The slopes ∂z_i/∂ẑ_i a goal started from it learns with: the converged goals' mean.
    pub fn slope(&self) -> [f64; 4] {
        self.slope
    }

    /// The throws it was learned from.
    pub fn throws(&self) -> usize {
        self.samples.len()
    }

    /// Where the learning of `goal` starts, given the release state `release` of a plan that
    /// lands near it. The correction is looked up at the release of the throw it will make:
    /// from the goal's own plan first, then from the plan of the virtual goal that gives
    /// ([`Transfer::refine`]).
    pub fn start(&self, goal: &Goal, release: &[f64; 4]) -> Start {
        let mut a = SMatrix::<f64, 5, 5>::zeros();
        let mut b = SMatrix::<f64, 5, 4>::zeros();
        let mut total = 0.0;
        for s in &self.samples {
            let du = FEATURES.map(|(i, scale)| (s.release[i] - release[i]) / scale);
            let w = (-du.iter().map(|d| d * d).sum::<f64>() / (2.0 * BANDWIDTH * BANDWIDTH)).exp();
            let row = SVector::<f64, 5>::from([1.0, du[0], du[1], du[2], du[3]]);
            a += w * row * row.transpose();
            for (k, o) in s.offset().iter().enumerate() {
                b.set_column(k, &(b.column(k) + w * *o * row));
            }
            total += w;
        }
        let fresh = Start {
            virtual_goal: *goal,
            slope: [1.0; 4],
            source: Source::Fresh,
        };
        if total.is_nan() || total <= 1e-12 {
            return fresh;
        }
        for i in 1..5 {
            a[(i, i)] += RIDGE * total;
        }
        let Some(coef) = a.lu().solve(&b) else { return fresh };
        let at = to_array(goal);
        let mut virtual_goal = from_array(std::array::from_fn(|k| at[k] + coef[(0, k)]));
        virtual_goal.phi = wrap(virtual_goal.phi);
        Start {
            virtual_goal,
            slope: self.slope,
            source: Source::Transferred { throws: self.throws() },
        }
    }

    /// The start again, looked up at the release state of the plan for the virtual goal the
    /// first look-up gave (one fixed-point step: the correction is the one of the throw made);
    /// `None` when it moves the virtual goal by less than 0.1 mm, 0.01° and 0.001 m/s.
    pub fn refine(&self, goal: &Goal, first: &Start, release: &[f64; 4]) -> Option<Start> {
        const MOVED: SameGoal = SameGoal {
            pos: 1e-4,
            phi: 0.01 * std::f64::consts::PI / 180.0,
            y_dot: 1e-3,
        };
        let next = self.start(goal, release);
        (!MOVED.holds(&to_array(&first.virtual_goal), &next.virtual_goal)).then_some(next)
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
        }
    }

    /// A release state that varies with the goal, as the planner's does.
    fn release_of(q: &Goal) -> [f64; 4] {
        [
            0.1 - q.x + 0.3 * q.phi,
            11.5 + q.y_dot * 0.3,
            0.22 + 0.1 * q.y,
            0.3 + 0.05 * q.phi,
        ]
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
            samples: vec![],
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

    /// The throw at virtual goal `v`, planned with release state `u`, that the plant lands at
    /// `v − offset(u)`.
    fn throw(v: &Goal, offset: impl Fn(&[f64; 4]) -> [f64; 4]) -> Sample {
        let u = release_of(v);
        let o = offset(&u);
        let z = to_array(v);
        Sample::new("block", u, v, &from_array(std::array::from_fn(|i| z[i] - o[i])))
    }

    #[test]
    fn a_goal_never_thrown_to_starts_from_the_corrections_learned_around_it() {
        // A correction that varies smoothly with the release state, learned from two throws at
        // each of five goals.
        let offset = |u: &[f64; 4]| {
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
            m.record(throw(&q, offset));
            m.record(throw(&Goal { phi: q.phi + 0.1, ..q }, offset));
            m.remember("block", &q, entry(q, |_| [0.0; 4]), &SameGoal::default());
        }
        let new = g(0.0, 0.45, 48.0, -0.4);
        assert_eq!(m.start("block", &new, &SameGoal::default()).source, Source::Fresh);
        let t = m.transfer("block").expect("ten throws");
        let s = t.start(&new, &release_of(&new));
        assert_eq!(s.source, Source::Transferred { throws: 10 });
        // The correction of the throw to be made: at the virtual goal's release state.
        let want = offset(&release_of(&s.virtual_goal));
        let got = to_array(&s.virtual_goal);
        let phi_err = (got[2] - new.phi - want[2]).to_degrees().abs();
        assert!(phi_err > 0.05, "the goal's own release is not the throw's: {phi_err}°");
        let r = t
            .refine(&new, &s, &release_of(&s.virtual_goal))
            .expect("the virtual goal moves");
        let want = offset(&release_of(&r.virtual_goal));
        let got = to_array(&r.virtual_goal);
        let refined = (got[2] - new.phi - want[2]).to_degrees().abs();
        assert!(
            refined < phi_err && refined < 0.1,
            "refined φ correction off by {refined}° (first {phi_err}°)"
        );
        assert!((got[0] - new.x - want[0]).abs() < 1e-4);
        assert!((r.slope[2] - 0.45).abs() < 1e-12, "the converged goals' slope");
        // Other kinds have learned nothing.
        assert!(m.transfer("h").is_none());
    }

    #[test]
    fn throws_beyond_the_limit_replace_the_oldest_of_their_kind() {
        let mut m = Memory::default();
        let q = g(0.0, 0.4, 50.0, 0.0);
        let mut h = throw(&q, |_| [0.0; 4]);
        h.kind = "h".into();
        m.record(h);
        for i in 0..MAX_SAMPLES + 3 {
            m.record(throw(
                &Goal {
                    x: i as f64 * 1e-6,
                    ..q
                },
                |_| [0.0; 4],
            ));
        }
        assert_eq!(m.samples.len(), MAX_SAMPLES + 1);
        assert_eq!(m.samples[0].kind, "h", "another kind's throw is kept");
        assert_eq!(m.samples[1].virtual_goal[0], 3e-6, "the oldest three went");
    }

    #[test]
    fn a_format_1_file_resumes_its_goals() {
        let text = r#"{"format":1,"entries":[{"kind":"block","goal":[0,0.4,1,0],
            "virtual_goal":[0,0.4,1.1,0],"slope":[1,1,1,1],"throws":3,"converged":true,
            "release":[0.3,11.5,0.26,0.38]}]}"#;
        let m = Memory::from_json(text).unwrap();
        assert_eq!(m.format, FORMAT);
        assert!(m.samples.is_empty());
        let s = m.start("block", &g(0.0, 0.4, 1f64.to_degrees(), 0.0), &SameGoal::default());
        assert_eq!(s.source, Source::Resumed);
        assert!(m.transfer("block").is_none(), "no throws kept");
    }
}
