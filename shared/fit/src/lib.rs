//! # throwcell-fit — camera fitting of a flying part
//!
//! The camera sees markers fixed on the part at known places (u, v) in the part's frame. Each
//! frame gives the part's pose (x, y, φ) by a rigid least-squares fit of the marker layout
//! ([`pose`]), and its information matrix under the rigid-body model ([`Sample`]). Over a
//! flight, with g known, the poses follow (eq 11)
//!
//! x(t) = x₀ + ẋ₀ t,   y(t) = y₀ + ẏ₀ t − ½ g t²,   φ(t) = φ₀ + φ̇ t,
//!
//! which [`fit_flight`] fits by generalised least squares, each frame weighted by its
//! information, about the samples' mean time, rejecting outliers (residuals beyond a few
//! robust standard deviations) and refitting. The measured state z = (x, y, φ, ẏ) is then
//! read off at the goal's time, with its standard deviation from the camera noise
//! ([`FlightFit::sigma_at`]).
//!
//! What bounds φ: a frame's φ has σ_φ,frame = σ / √Σ|u_k − ū|² (σ the noise per marker
//! coordinate); N frames over the window put σ_φ(t_g)² = σ_φ,frame² (1/N + (t_g − t̄)²/S_tt),
//! which is 2 σ_φ,frame/√N when t_g is at the window's end. In free flight φ is independent of
//! the centre of mass's path, so no other part of the data tells more about it.
//!
//! [`Segmenter`] decides which frames make up a throw's flight and when it is over, on the
//! cell's own events and clock. Pure computation: no I/O, no clock.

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
