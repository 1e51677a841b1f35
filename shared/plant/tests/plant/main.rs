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
mod support;
mod throw;

pub use support::{h_part, t_part};
