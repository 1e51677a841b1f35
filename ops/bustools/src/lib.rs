//! # throwcell-bustools — listening in on a cell
//!
//! The library of the bus tools (`throwcell-echo`, `-hz`, `-topics`, `-record`, `-replay`,
//! `-tail`); the run directory, its logs and its recording are `throwcell-rundir`'s.
//!
//! - [`bus_tap`]: a subscriber on its own thread, for tools that listen in.
//! - [`sample_view`]: samples as text or JSON for `echo`.
//! - [`rate`]: rate and period statistics for `hz`.
//! - [`python`]: the Python module `ops/python/throwcell_bus.py` and the layout it is checked
//!   against (`topics --python`, `topics --layout`).

pub mod bus_tap;
pub mod python;
pub mod rate;
pub mod sample_view;
