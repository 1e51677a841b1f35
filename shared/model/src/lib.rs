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
//! Modules:
//! - [`shape`]: the part's polygon and the mass properties it implies (m, J, d, l_A, l_B).
//! - [`cell`]: arm and part parameters of one cell.
//! - [`grasp`]: N, M_A, M_B (eqs 1–3) and the arm torque τ (eq 20), with analytic partials.
//! - [`flight`]: the flight interface [`FlightModel`] and the paper's ideal release [`IdealFlight`].
//! - [`release`]: the release against the stopper, then free flight: [`ReleaseFlight`].
//! - [`curve`]: the release states that reach one landing point (x, y, ẏ).
//! - [`reach`]: the orientations a landing point can be reached with.
//! - [`inverse`]: every admissible release state that reaches a goal, or why none does.
//! - [`parallel`]: the map over crossbeam threads that the searches and the planner run on.
//!
//! Units are SI throughout (m, kg, s, rad, N, N·m). Everything here is pure computation and
//! safe to call in a control loop except [`inverse::release_states`], which searches.

pub mod cell;
pub mod curve;
pub mod flight;
pub mod grasp;
pub mod inverse;
pub mod parallel;
pub mod reach;
pub mod release;
pub mod shape;

pub use cell::{Arm, Cell, CellError, Part};
pub use curve::LandingPoint;
pub use flight::{FlightModel, FlightParams, Goal, IdealFlight, Prediction};
pub use grasp::{Loads, LoadsJacobian};
pub use inverse::{release_states, InverseOptions, ReachError, ReleaseSolution};
pub use reach::{reachable_orientations, PhiInterval};
pub use release::{ReleaseError, ReleaseFlight, ReleaseParams, Separation};
pub use shape::{PartShape, ShapeError};
