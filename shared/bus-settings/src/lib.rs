//! # throwcell-bus-settings — the bus's settings, without the bus
//!
//! The cell configuration (`throwcell-config`) names the cell's bus and says how subscribers
//! wait; the bus (`throwcell-bus`, on iceoryx2) takes both. The types and rules live here, once,
//! so that the configuration can check them without linking the bus:
//!
//! - [`check_cell_name`]: the one rule for cell names, which the configuration's check and
//!   `Bus::open` both apply.
//! - [`WaitStrategy`]: how a subscriber waits for its next sample.
//!
//! Pure data and checks: no I/O.

mod cell_name;
mod wait;

pub use cell_name::{check_cell_name, CellNameError, MAX_CELL_NAME_LEN};
pub use wait::{WaitStrategy, DEFAULT_SPIN_US};
