//! # throwcell-fit — camera fitting of a flying part
//!
//! The camera sees markers fixed on the part at known places (u, v) in the part's frame. Each
//! frame gives the part's pose (x, y, φ) by a rigid least-squares fit of the marker layout
//! ([`pose`]). Over a flight, with g known, the poses follow
//!
//! x(t) = x₀ + ẋ₀ t,   y(t) = y₀ + ẏ₀ t − ½ g t²,   φ(t) = φ₀ + φ̇ t,
//!
//! which [`fit_flight`] fits by least squares, rejecting outliers (residuals beyond a few
//! robust standard deviations) and refitting. The measured state z = (x, y, φ, ẏ) is then
//! read off at the goal's time. [`Segmenter`] decides which frames make up a throw's flight and
//! when it is over, on the cell's own events and clock. Pure computation: no I/O, no clock.

mod ballistic;
mod flight;
mod pose;
mod segment;
mod stats;

pub use ballistic::{fit_flight, FitError, FitSettings, FlightFit, Sample};
pub use flight::{Flight, Measurement};
pub use pose::{pose, Pose};
pub use segment::{ClosedFlight, FlightEnd, Segmenter};
pub use stats::median;
