//! # throwcell-plan — motion planning for throwing
//!
//! The problem (eqs 22–25 of *Parts Assembly by Throwing Manipulation with a One-Joint Arm*):
//!
//! ```text
//! max  ½ dᵀ W d                      (22)   d = (ΔN, ΔM_A, ΔM_B, Δθ, Δθ̇, Δτ)   (21)
//! s.t. z_d = g(u)                    (23)   u = (θ(t_n), θ̇(t_n), l_t, t_f)
//!      c ≤ 0                         (24)   (14)–(19) at the knots t_0 … t_n
//!      θ̇(0) = 0                      (25)
//! find θ̂ = (θ̂_{−1} … θ̂_{n+1}), Δt ≤ Δt_max
//! ```
//!
//! with θ(t) the uniform cubic B-spline of eq (12). Beyond the paper: the constraints can be
//! enforced at intermediate points and are checked densely between knots; the braking after
//! release is planned (the part separates at t_t and the arm stops inside its limit); a second
//! objective maximises the smallest normalised margin.
//!
//! The NLP is solved by [`sqp`] (QP subproblems by clarabel) from many random starts on
//! crossbeam scoped threads; the answer depends on the seed, never on the thread count.

pub mod braking;
mod error;
pub mod margins;
mod planner;
pub mod problem;
pub mod settings;
pub mod sqp;
mod start;
pub mod substitute;

pub use braking::Braking;
pub use error::PlanError;
pub use margins::Margins;
pub use planner::{Plan, Planner, ANCHOR_REACH};
pub use settings::{Objective, PlannerSettings, PlannerSettingsError, SolverSettings};
pub use sqp::SqpSettings;
/// The trajectory's B-spline (eq 12) lives in the model, which the servo shares.
pub use throwcell_model::bspline::{self, BSpline};
