//! # throwcell-control — the servo's control law
//!
//! [`Servo::update`] is the pure core of the 1 kHz servo loop: given the time and the arm's
//! measured (θ, θ̇) it returns the joint torque. It tracks a planned throw by PD plus
//! feed-forward, τ = τ_ff + k_p (θ_r − θ) + k_d (θ̇_r − θ̇), with τ_ff from eq (20) of the arm
//! carrying the part; after release it follows the planned braking (the command of the tick
//! that holds past the release time t_t blends the two feed-forwards by the tick's share on
//! each side, so the throw varies continuously with t_t), then returns to the home
//! angle (or the next plan's start) on the quickest path the move's limits allow and holds
//! there. Whatever it is asked, every torque passes the
//! [`limits`] guard: |τ| ≤ τ_max, no push beyond θ̇_max, and braking early enough that the arm
//! stops inside its angle limits. Stale or non-finite inputs bring it to a safe stop.
//!
//! [`Sequencer`] runs the throws around it: move to a plan's start, load the part, throw,
//! brake, return; retries and abandons a start the arm cannot reach; stops safely on stale
//! input, which [`InputWatch`] detects on a clock passed in.
//!
//! Safe in a control loop: no clock reads (time is passed in), no allocation in
//! [`Servo::update`]; [`Sequencer::update`] allocates only to report an event.

mod limits;
mod reference;
mod sequencer;
mod servo;

pub use limits::guard;
pub use reference::{least_move_time, quickest_time, Quickest, ThrowReference};
pub use sequencer::{Event, InputWatch, Sequencer, SequencerSettings, ThrowPlan};
pub use servo::{Command, Mode, Servo, ServoError, ServoSettings};
