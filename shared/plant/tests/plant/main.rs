//! Tests of the simulated plant. Run with `cargo test --release -p throwcell-plant`.

mod camera;
mod fit;
mod flight;
mod kinds;
mod nest;
mod pallet;
mod params;
mod pocket;
mod rest;
mod roughness;
mod stack;
mod throw;

use throwcell_model::PartShape;
use throwcell_plant::PartParams;

/// The shipped cell's H ([`PartShape::h_part`]): 30 g, symmetry 2.
pub fn h_part() -> PartParams {
    PartParams::polygon(0.030, PartShape::h_part().vertices(), 2)
}

/// The shipped cell's upside-down T ([`PartShape::t_part`]): 26 g, symmetry 1.
pub fn t_part() -> PartParams {
    PartParams::polygon(0.026, PartShape::t_part().vertices(), 1)
}
