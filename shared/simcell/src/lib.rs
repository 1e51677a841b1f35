//! # throwcell-simcell — the simulated cell, tick by tick
//!
//! What stands where the arm, the camera and the conveyor would, as a library: [`SimCell`]
//! holds the plant ([`throwcell_plant::Plant`]), the conveyor and its pallet feeder, and each
//! part's life from its arrival to its landing. The simulator process wires it to the bus and
//! the clock; nothing here opens a bus, reads a clock or does I/O.
//!
//! Each tick, the service:
//! 1. in lock-step, stops the clock once [`SimCell::finished`];
//! 2. calls [`SimCell::open`]: the pallets whose replacement is done are swapped, and the
//!    conveyor may bring a part (after [`Hold::Outcome`]; then [`Hold::Route`] of it, whose
//!    routes go to [`SimCell::route_held`]);
//! 3. hands the routes received to [`SimCell::route`];
//! 4. publishes [`SimCell::state`] and waits for the servo's command;
//! 5. calls [`SimCell::step`] with the command (or its absence), the loads and the throw
//!    starts: the camera's frames (each with markers after [`Hold::Frame`]) and the landings.
//!
//! Every call appends its [`Output`]s to a list the service carries out in order: samples to
//! publish, and in lock-step the [`Hold`]s to wait for first. Holds change nothing in the cell,
//! so the cell's samples are the same however long each hold takes.

mod cell;
pub mod clock;
mod feeder;
mod flight;
pub mod lockstep;
mod part;
mod resume;
mod route;
mod setup;
#[cfg(test)]
mod tests;

pub use cell::{Frame, Hold, Inputs, Output, SimCell};
pub use flight::HANDOVER;
pub use part::UNTHROWN;
pub use resume::{ResumeError, Resumed};
pub use setup::{PartKind, Scenario, Setup, SetupError};

/// Cell time `t` (s) in ns, as the bus's headers carry it.
pub fn ns(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}
