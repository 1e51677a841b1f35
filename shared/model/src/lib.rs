//! # throwcell-model — the physics of a one-joint throwing arm
//!
//! The problem, after *Parts Assembly by Throwing Manipulation with a One-Joint Arm*:
//! an arm rotating counter-clockwise by θ about a pivot in the vertical x–y plane carries a
//! polygonal part between two stoppers. Before release the part must stay on the arm
//! (the *dynamic grasp*): normal force N > 0 (eq 4) and no rolling about the outer vertex A
//! (M_A < 0, eq 5) or the inner vertex B (M_B > 0, eq 6), with N, M_A, M_B from eqs (1)–(3).
//! The arm obeys angle, speed and torque limits (eqs 7–9) with the torque of eq (20).
//! After release the part flies freely; its state z = (x, y, φ, ẏ) at flight time t_f is
//! z = g(u), u = (θ_t, θ̇_t, l_t, t_f) (eq 11).
//!
//! Modules, each using only those above it in this list:
//! - [`angle`]: the wrap of an angle into one turn.
//! - [`polygon`]: signed area and turning of a vertex list, and whether an outline is a simple polygon.
//! - [`shape`]: the part's polygon and the mass properties it implies (m, J, d, l_A, l_B).
//! - [`cell`]: arm and part parameters of one cell.
//! - [`grasp`]: N, M_A, M_B (eqs 1–3) and the arm torque τ (eq 20), with analytic partials.
//! - [`flight`]: the flight interface [`FlightModel`] and the paper's ideal release [`IdealFlight`].
//! - [`release`]: the release against the stopper, then free flight: [`ReleaseFlight`].
//! - [`bspline`]: the arm's trajectory θ(t), the uniform cubic B-spline of eq (12).
//! - [`parallel`]: the map over crossbeam threads that the searches and the planner run on.
//! - [`search`]: how hard the searches below look ([`SearchOptions`]).
//! - [`orientation`]: intervals of arrival orientation ([`PhiInterval`]).
//! - [`curve`]: the release states that reach one landing point (x, y, ẏ).
//! - [`limits`]: the limits a release state must keep, and [`ReachError`].
//! - [`reach`]: the orientations a landing point can be reached with.
//! - [`inverse`]: every admissible release state that reaches a goal, or why none does.
//!
//! Units are SI throughout (m, kg, s, rad, N, N·m). Everything here is pure computation: no
//! I/O, no clock, no shared state. What each call costs:
//! - Closed form, microseconds at most, fit for a control loop: [`polygon`], [`shape`], [`cell`],
//!   [`grasp`], [`bspline`] and [`IdealFlight`].
//! - [`ReleaseFlight`] integrates the contact phase with a fixed step (2e-5 s by default) every
//!   time it is evaluated: [`FlightModel::value`] runs hundreds to thousands of steps and
//!   [`FlightModel::predict`] seven such integrations (central differences); constructing one
//!   checks the parameters only. Not for a hard real-time loop.
//! - The searches, [`curve::trace`], [`reachable_orientations`] and [`release_states`],
//!   evaluate the flight model thousands of times and spawn threads through [`parallel::map`]
//!   (unless [`SearchOptions::threads`] is 1). They belong in the planner, never in a control
//!   loop.

pub mod angle;
pub mod bspline;
pub mod cell;
pub mod curve;
pub mod flight;
pub mod grasp;
pub mod inverse;
pub mod limits;
pub mod lying;
pub mod orientation;
pub mod parallel;
pub mod polygon;
pub mod reach;
pub mod release;
pub mod search;
pub mod shape;
pub mod traced;

pub use bspline::BSpline;
pub use cell::{Arm, Cell, CellError, Part};
pub use curve::LandingPoint;
pub use flight::{FlightModel, FlightParams, Goal, IdealFlight, Prediction};
pub use grasp::{Loads, LoadsJacobian};
pub use inverse::{check_goal, release_states, LandingCurve, ReleaseSolution};
pub use limits::ReachError;
pub use lying::Lying;
pub use orientation::PhiInterval;
pub use reach::reachable_orientations;
pub use release::{ReleaseError, ReleaseFlight, ReleaseParams, Separation};
pub use search::SearchOptions;
pub use shape::{PartShape, ShapeError};
pub use traced::{TracedCurve, TracedCurves};
