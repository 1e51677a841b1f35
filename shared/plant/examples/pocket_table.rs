//! The table of the pocket's doc comment (`throwcell_plant::NestStyle`): for each kind of part,
//! floor tilt and angle of approach, how many arrivals 5 mm and 3° off the goal a pocket seats.
//! `cargo run --release -p throwcell-plant --example pocket_table`.

#[allow(dead_code, clippy::unwrap_used)] // test helpers; the stack's helpers are the other example's
#[path = "../tests/plant/support.rs"]
mod support;

use support::{kinds, sweep, y_dot};

fn main() {
    for (name, part) in kinds() {
        for (tilt, x_dot) in [(12.0f64, -2.0f64), (15.0, -2.0), (30.0, -1.5), (45.0, -1.0)] {
            for alpha in [3.0f64, 6.0, 10.0, 20.0] {
                let (f, n) = sweep(&part, tilt, 5e-3, 3.0, &[y_dot(tilt, alpha, x_dot)], x_dot);
                println!(
                    "{name} tilt {tilt}° α {alpha}° ẋ {x_dot}: {} of {n} seated",
                    n - f.len()
                );
            }
        }
    }
}
