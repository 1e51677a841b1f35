//! # throwcell-learn — learning control with a virtual goal
//!
//! The planner is given a *virtual goal* ẑ instead of the goal z_d. After throw j the camera
//! measures z^j, and the error
//!
//! e^j = z_d − z^j                                   (26)
//!
//! moves the virtual goal for the next throw. The paper's update is
//!
//! ẑ^{j+1} = ẑ^j + K e^j                             (27)
//!
//! with a diagonal gain K ([`Strategy::Paper`]). [`Strategy::Secant`] divides each component of
//! the error by the slope ∂z_i/∂ẑ_i that the last two throws showed (a diagonal secant, or
//! Newton, step), which corrects a response that is flatter or steeper than one in a few
//! throws, where a fixed K needs many.
//!
//! The [`Learner`] stops when every error norm of Fig. 7 is under its [`Threshold`], and guards
//! the loop: a throw whose fit is poor, or that landed implausibly far off, is not learned
//! from; a step larger than the configured limits is cut back; a virtual goal outside the
//! reachable set ([`PhiBand`], the planner's band) is pulled back into it; the secant's slope
//! keeps its sign inside magnitude limits, so that a flat response (the top of the spin curve)
//! cannot blow a step up; and a loop whose error keeps growing stops.
//!
//! [`Memory`] is what the cell learned, kept across runs (the `--state` file): a goal learned
//! before resumes from its entry, and [`Transfer`] starts a goal never thrown to from the
//! corrections learned elsewhere, fitted over the release states the planner chose.
//!
//! [`LearnRun`] is the learn scenario's: each arriving part a trial of the loop at one goal.
//!
//! Pure computation: no I/O, no clock; each call is at most a 5 × 5 linear solve.

mod band;
mod learner;
mod lessons;
mod memory;
mod norms;
mod run;

pub use band::PhiBand;
pub use learner::{LearnSettings, Learner, Measurement, Outcome, Reach, Skip, Strategy, Unbounded};
pub use lessons::Lessons;
pub use memory::{Learned, Memory, MemoryError, SameGoal, Sample, Source, Start, Transfer, FORMAT, MAX_SAMPLES};
pub use norms::{error, ErrorNorms, Threshold};
pub use run::{LearnRun, Planned, Progress, Refused, Replan, BAND_INSET};
