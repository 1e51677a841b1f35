//! The learning loop of section V-B for one goal: steps 2 and 3 (the error, the threshold, the
//! virtual goal's update), with the safeguards a live cell needs.

use throwcell_model::Goal;

use crate::norms::{error, wrap, ErrorNorms, Threshold};

/// How the virtual goal follows the error.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// ẑ ← ẑ + K e (27), K = diag(`gain`) over (x, y, φ, ẏ).
    Paper { gain: [f64; 4] },
    /// ẑ_i ← ẑ_i + e_i / s_i, with s_i = Δz_i / Δẑ_i the slope the last two throws showed
    /// (1 until they show one, so the first step is the paper's with K = I), each update
    /// bounded by a factor.
    Secant,
}

impl Strategy {
    /// The paper's update with K = I.
    pub const PAPER: Strategy = Strategy::Paper { gain: [1.0; 4] };

    /// The strategy named `name`: `paper` (K = I) or `secant`.
    pub fn from_name(name: &str) -> Option<Strategy> {
        match name {
            "paper" => Some(Strategy::PAPER),
            "secant" => Some(Strategy::Secant),
            _ => None,
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Strategy::Paper { .. } => "paper",
            Strategy::Secant => "secant",
        }
    }
}

/// The learning loop's settings, with their defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnSettings {
    /// The update (`secant`).
    pub strategy: Strategy,
    /// When a throw is on its goal (the paper's: 2.5 mm, 0.1°, 0.01 m/s).
    pub threshold: Threshold,
    /// Fewest camera frames a fit must have used to be learned from (50).
    pub min_samples: u32,
    /// Largest RMS position residual of a fit that is learned from, m (1e-3).
    pub max_residual_pos: f64,
    /// Largest RMS angle residual of a fit that is learned from, rad (2°: the camera's noise
    /// alone leaves about 0.6° on two markers 40 mm apart).
    pub max_residual_phi: f64,
    /// Largest change of each component of the virtual goal in one step (x, y 0.02 m, φ 10°,
    /// ẏ 0.1 m/s); a longer step is shortened along its direction.
    pub max_step: Goal,
    /// The slope magnitudes the secant accepts, (min, max) (0.1, 3), each slope keeping its
    /// sign: a flatter response is taken as ±0.1, so that the step stays bounded where the
    /// outcome hardly moves with the command (the flat top of the spin curve).
    pub slope_range: (f64, f64),
    /// Throws in a row whose error grew, after which the loop gives up (3).
    pub max_growth: u32,
    /// Largest error of each component a throw is learned from (x, y 5 cm, φ 45°, ẏ 0.5 m/s):
    /// a larger one is a throw that failed (interrupted, or a fit of something else), not one
    /// to correct.
    pub max_error: Goal,
    /// Smallest change of a virtual-goal component the secant takes a slope from: twice the
    /// threshold in each component, so that measurement noise is not read as a slope.
    pub min_delta: Goal,
    /// Most a slope changes in one update, as a factor (3): one odd throw cannot turn a
    /// slope of 0.5 into 0.1 and a step five times too long.
    pub max_slope_change: f64,
}

impl Default for LearnSettings {
    fn default() -> Self {
        LearnSettings::with_threshold(Threshold::default())
    }
}

impl LearnSettings {
    /// The defaults with `threshold` (and the secant's smallest change, half of it).
    pub fn with_threshold(threshold: Threshold) -> Self {
        LearnSettings {
            strategy: Strategy::Secant,
            threshold,
            min_samples: 50,
            max_residual_pos: 1e-3,
            max_residual_phi: 2f64.to_radians(),
            max_step: Goal {
                x: 0.02,
                y: 0.02,
                phi: 10f64.to_radians(),
                y_dot: 0.1,
            },
            slope_range: (0.1, 3.0),
            max_growth: 3,
            max_error: Goal {
                x: 0.05,
                y: 0.05,
                phi: 45f64.to_radians(),
                y_dot: 0.5,
            },
            min_delta: Goal {
                x: 2.0 * threshold.pos,
                y: 2.0 * threshold.pos,
                phi: 2.0 * threshold.phi,
                y_dot: 2.0 * threshold.y_dot,
            },
            max_slope_change: 3.0,
        }
    }
}

/// What the camera measured of one throw, with the fit's quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// z at the goal's time.
    pub z: Goal,
    /// Camera frames the fit used.
    pub samples: u32,
    /// RMS position residual of the fit, m.
    pub residual_pos: f64,
    /// RMS angle residual of the fit, rad.
    pub residual_phi: f64,
}

impl Measurement {
    /// z = [x, y, φ, ẏ] fitted from `samples` frames with these RMS residuals.
    pub fn of(z: [f64; 4], samples: u32, residual_pos: f64, residual_phi: f64) -> Measurement {
        Measurement {
            z: from_array(z),
            samples,
            residual_pos,
            residual_phi,
        }
    }
}

/// Why a throw was not learned from.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Skip {
    #[error("the fit used {samples} frames, fewer than {min}")]
    TooFewSamples { samples: u32, min: u32 },
    #[error("the fit's residuals ({residual_pos} m, {residual_phi} rad) are too large")]
    PoorFit { residual_pos: f64, residual_phi: f64 },
    #[error("the measurement is not finite")]
    NotFinite,
    #[error("the error ({pos} m, {phi} rad, {y_dot} m/s) is beyond what a throw is learned from")]
    Implausible { pos: f64, phi: f64, y_dot: f64 },
}

/// What a throw's measurement led to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// Every error norm is under the threshold: the learning is done.
    Converged { norms: ErrorNorms },
    /// The next throw aims at `virtual_goal`. `cut`: the step was shortened to the step
    /// limits; `pulled_back`: the reachable set moved it.
    Step {
        virtual_goal: Goal,
        norms: ErrorNorms,
        cut: bool,
        pulled_back: bool,
    },
    /// Not learned from; the virtual goal stays.
    NotLearned { skip: Skip },
    /// The error grew on `max_growth` throws in a row: the loop stops rather than walk away.
    Diverged { norms: ErrorNorms },
}

impl Outcome {
    /// A stable name: `converged`, `step`, `not_learned` or `diverged`.
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Converged { .. } => "converged",
            Outcome::Step { .. } => "step",
            Outcome::NotLearned { .. } => "not_learned",
            Outcome::Diverged { .. } => "diverged",
        }
    }
}

/// The set of virtual goals the cell can plan for.
pub trait Reach {
    /// The reachable virtual goal nearest to `virtual_goal` (itself when it is reachable).
    fn pull_back(&self, virtual_goal: &Goal) -> Goal;
}

/// Every virtual goal is reachable.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unbounded;

impl Reach for Unbounded {
    fn pull_back(&self, virtual_goal: &Goal) -> Goal {
        *virtual_goal
    }
}

/// The learning state of one goal.
#[derive(Debug, Clone, PartialEq)]
pub struct Learner {
    goal: Goal,
    settings: LearnSettings,
    virtual_goal: Goal,
    /// The secant's slopes ∂z_i/∂ẑ_i over (x, y, φ, ẏ).
    slope: [f64; 4],
    /// The virtual goal and the measurement of the last throw learned from.
    last: Option<(Goal, Goal)>,
    /// The virtual goal before the last step, for [`Learner::plan_refused`].
    before_step: Option<Goal>,
    /// The last learned throw's error in units of the threshold, and how many throws in a
    /// row it grew.
    last_scaled: Option<f64>,
    growth: u32,
}

impl Learner {
    /// A learner whose first throw aims at the goal itself (step 1).
    pub fn new(goal: Goal, settings: LearnSettings) -> Learner {
        Learner::resume(goal, goal, [1.0; 4], settings)
    }

    /// A learner that goes on from a virtual goal and slopes learned before.
    pub fn resume(goal: Goal, virtual_goal: Goal, slope: [f64; 4], settings: LearnSettings) -> Learner {
        let (lo, hi) = settings.slope_range;
        Learner {
            goal,
            settings,
            virtual_goal,
            slope: slope.map(|s| if s.is_finite() { clamp_magnitude(s, lo, hi) } else { 1.0 }),
            last: None,
            before_step: None,
            last_scaled: None,
            growth: 0,
        }
    }

    pub fn goal(&self) -> Goal {
        self.goal
    }

    /// Where the next throw aims.
    pub fn virtual_goal(&self) -> Goal {
        self.virtual_goal
    }

    /// The secant's slopes over (x, y, φ, ẏ).
    pub fn slope(&self) -> [f64; 4] {
        self.slope
    }

    /// Steps 2 and 3: the measured outcome of a throw at [`virtual_goal`](Self::virtual_goal).
    pub fn observe(&mut self, m: &Measurement, reach: &dyn Reach) -> Outcome {
        if let Err(skip) = self.check(m) {
            return Outcome::NotLearned { skip };
        }
        let e = error(&self.goal, &m.z); // (26)
        let norms = ErrorNorms::of(&e);
        let (ea, max) = (to_array(&e), to_array(&self.settings.max_error));
        if (0..4).any(|i| ea[i].abs() > max[i]) {
            return Outcome::NotLearned {
                skip: Skip::Implausible {
                    pos: norms.pos,
                    phi: norms.phi,
                    y_dot: norms.y_dot,
                },
            };
        }
        if let (Strategy::Secant, Some((zhat, z))) = (self.settings.strategy, self.last) {
            self.learn_slope(&zhat, &z, &m.z);
        }
        self.last = Some((self.virtual_goal, m.z));
        if self.settings.threshold.met(&norms) {
            return Outcome::Converged { norms };
        }
        let size = scaled(&norms, &self.settings.threshold);
        self.growth = if self.last_scaled.is_some_and(|last| size > last) {
            self.growth + 1
        } else {
            0
        };
        self.last_scaled = Some(size);
        if self.growth >= self.settings.max_growth {
            return Outcome::Diverged { norms };
        }
        let e = to_array(&e);
        let step: [f64; 4] = match self.settings.strategy {
            Strategy::Paper { gain } => std::array::from_fn(|i| gain[i] * e[i]), // (27)
            Strategy::Secant => std::array::from_fn(|i| e[i] / self.slope[i]),
        };
        let (step, cut) = self.limit(step);
        let zhat = to_array(&self.virtual_goal);
        let wanted = from_array(std::array::from_fn(|i| zhat[i] + step[i]));
        let reached = reach.pull_back(&wanted);
        self.before_step = Some(self.virtual_goal);
        self.virtual_goal = reached;
        Outcome::Step {
            virtual_goal: reached,
            norms,
            cut,
            pulled_back: reached != wanted,
        }
    }

    /// The planner could not plan for the virtual goal (out of reach, or beyond the arm's
    /// limits): go back halfway to the virtual goal before the last step, and return it. Once
    /// no step is left to halve, the virtual goal stays where the last plan was made.
    pub fn plan_refused(&mut self) -> Goal {
        if let Some(before) = self.before_step {
            let (a, b) = (to_array(&before), to_array(&self.virtual_goal));
            let half = from_array(std::array::from_fn(|i| a[i] + 0.5 * (b[i] - a[i])));
            let s = to_array(&self.settings.min_delta);
            let left = (0..4).any(|i| (b[i] - a[i]).abs() > s[i]);
            self.virtual_goal = if left { half } else { before };
            if !left {
                self.before_step = None;
            }
        }
        self.virtual_goal
    }

    /// The planner reported the virtual goal out of reach: move it into `reach` without a
    /// throw, and return it.
    pub fn pull_back(&mut self, reach: &dyn Reach) -> Goal {
        self.virtual_goal = reach.pull_back(&self.virtual_goal);
        self.virtual_goal
    }

    fn check(&self, m: &Measurement) -> Result<(), Skip> {
        let s = &self.settings;
        if !to_array(&m.z).iter().all(|v| v.is_finite()) {
            return Err(Skip::NotFinite);
        }
        if m.samples < s.min_samples {
            return Err(Skip::TooFewSamples {
                samples: m.samples,
                min: s.min_samples,
            });
        }
        // NaN residuals fail here too.
        if !(m.residual_pos <= s.max_residual_pos && m.residual_phi <= s.max_residual_phi) {
            return Err(Skip::PoorFit {
                residual_pos: m.residual_pos,
                residual_phi: m.residual_phi,
            });
        }
        Ok(())
    }

    /// s_i = Δz_i / Δẑ_i from the last throw (ẑ, z) to this one, where ẑ moved enough.
    fn learn_slope(&mut self, zhat_before: &Goal, z_before: &Goal, z: &Goal) {
        let d_hat = delta(zhat_before, &self.virtual_goal);
        let d_z = delta(z_before, z);
        let min = to_array(&self.settings.min_delta);
        let (lo, hi) = self.settings.slope_range;
        for i in 0..4 {
            if d_hat[i].abs() > min[i] {
                let seen = d_z[i] / d_hat[i];
                // A slope that keeps its sign moves by at most the factor; one that flips is
                // taken as seen (the response turned over).
                let c = self.settings.max_slope_change;
                let s = self.slope[i];
                let bounded = if seen * s > 0.0 {
                    seen.abs().clamp(s.abs() / c, s.abs() * c).copysign(s)
                } else {
                    seen
                };
                self.slope[i] = clamp_magnitude(bounded, lo, hi);
            }
        }
    }

    /// The step shortened along its direction to the step limits; whether it was.
    fn limit(&self, step: [f64; 4]) -> ([f64; 4], bool) {
        let max = to_array(&self.settings.max_step);
        let over = (0..4).map(|i| step[i].abs() / max[i]).fold(1.0, f64::max);
        (step.map(|s| s / over), over > 1.0)
    }
}

/// `s` with its magnitude in [lo, hi] and its sign kept (0 counts as positive).
fn clamp_magnitude(s: f64, lo: f64, hi: f64) -> f64 {
    s.abs().clamp(lo, hi).copysign(if s == 0.0 { 1.0 } else { s })
}

/// The largest error norm in units of its threshold.
fn scaled(n: &ErrorNorms, t: &Threshold) -> f64 {
    (n.pos / t.pos).max(n.phi / t.phi).max(n.y_dot / t.y_dot)
}

/// b − a, the orientation wrapped.
fn delta(a: &Goal, b: &Goal) -> [f64; 4] {
    [b.x - a.x, b.y - a.y, wrap(b.phi - a.phi), b.y_dot - a.y_dot]
}

pub(crate) fn to_array(g: &Goal) -> [f64; 4] {
    [g.x, g.y, g.phi, g.y_dot]
}

pub(crate) fn from_array(v: [f64; 4]) -> Goal {
    Goal {
        x: v[0],
        y: v[1],
        phi: v[2],
        y_dot: v[3],
    }
}

#[cfg(test)]
#[path = "learner_tests.rs"]
mod tests;
