//! The table of `throwcell_plant::NestStyle::Site`'s doc comment: for the H onto the fixed T
//! and the turned T onto the H, at three speeds, how many of 15 arrivals (ẏ and φ off) seat
//! at each x offset. `cargo run --release -p throwcell-plant --example stack_table`.

#[allow(dead_code, clippy::unwrap_used)] // test helpers; the pocket sweep's helpers are the other example's
#[path = "../tests/plant/support.rs"]
mod support;

use support::{arrival, h_part, seats, stack, t_part, Stack};

fn main() {
    let Stack {
        base,
        h_goal,
        t_goal,
        h_outline,
    } = stack();
    for (name, part, goal, below) in [
        ("H", h_part(), h_goal, vec![base.clone()]),
        ("T", t_part(), t_goal, vec![h_outline.clone(), base.clone()]),
    ] {
        for scale in [0.9, 1.0, 1.1] {
            let mut row = format!("{name} speed ×{scale}:");
            for dx_mm in [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0] {
                let mut n = 0;
                for dy_mm in [-2.0, 0.0, 2.0] {
                    for dphi in [-3.0f64, -1.0, 0.0, 1.0, 3.0] {
                        n += u32::from(seats(&part, goal, below.clone(), &arrival(scale, dx_mm, dy_mm, dphi)));
                    }
                }
                row += &format!(" dx {dx_mm:+}: {n:2}/15");
            }
            println!("{row}");
        }
    }
}
