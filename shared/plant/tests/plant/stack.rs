//! The assembly's stack (the assemble scenario, Fig. 11): an H thrown onto a fixed T rests with
//! its lower slot over the T's stem, and a T turned over thrown onto that H rests with its stem
//! in the H's upper slot, for arrivals with the cell's errors. The parts are designed with
//! 2 mm of clearance on each side of the stem and 1 mm at its end; a part is in its place at
//! rest within 3 mm of its goal (`[assemble] capture`).

use crate::support::{arrival, seats, stack, Stack};

#[test]
fn the_h_seats_over_the_fixed_ts_stem_and_the_t_in_the_h() {
    let Stack {
        base,
        h_goal,
        t_goal,
        h_outline,
    } = stack();
    let mut h_missed = Vec::new();
    let mut t_missed = Vec::new();
    for scale in [0.9, 1.1] {
        for dy in [-2.0, 2.0] {
            for dphi in [-3.0, 3.0] {
                // The H moves to −x as it lands: it seats from 3 mm short of the goal to 1 mm
                // past it (the post then lands on the stem's top instead).
                for dx in [-3.0, -1.0, 0.0] {
                    let a = arrival(scale, dx, dy, dphi);
                    if !seats(&crate::h_part(), h_goal, vec![base.clone()], &a) {
                        h_missed.push(a);
                    }
                }
                for dx in [-3.0, 0.0, 3.0] {
                    let a = arrival(scale, dx, dy, dphi);
                    if !seats(&crate::t_part(), t_goal, vec![h_outline.clone(), base.clone()], &a) {
                        t_missed.push(a);
                    }
                }
            }
        }
    }
    assert!(h_missed.is_empty(), "H: {h_missed:?}");
    assert!(t_missed.is_empty(), "T: {t_missed:?}");
    // Beyond the clearance the H does not seat: 3 mm past the goal its post lands on the stem.
    let past = arrival(1.0, 3.0, 0.0, 0.0);
    assert!(!seats(&crate::h_part(), h_goal, vec![base], &past));
}
