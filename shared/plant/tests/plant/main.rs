//! Tests of the simulated plant. Run with `cargo test --release -p throwcell-plant`.

mod camera;
mod fit;
mod flight;
mod nest;
mod params;
mod rest;
mod roughness;
mod throw;
