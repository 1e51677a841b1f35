//! Pocket nests catch a part arriving at their goal pose with the cell's arrival errors, and
//! seat it there.

use crate::support::{arrive, kinds, sweep, y_dot, Arrival};
use throwcell_plant::PartParams;

#[test]
fn pockets_seat_every_arrival_within_the_cells_accuracy() {
    for (name, part) in kinds() {
        for (tilt, x_dot) in [(15.0, -2.0), (30.0, -1.5)] {
            for alpha in [10.0, 20.0] {
                let (failures, n) = sweep(&part, tilt, 3e-3, 1.0, &[y_dot(tilt, alpha, x_dot)], x_dot);
                assert!(
                    n == 108 && failures.is_empty(),
                    "{name} tilt {tilt}° α {alpha}°: {failures:?}"
                );
            }
        }
    }
}

#[test]
fn pockets_seat_arrivals_5_mm_and_3_degrees_off() {
    for (name, part) in kinds() {
        for (tilt, x_dot) in [(15.0, -2.0), (30.0, -1.5)] {
            let (failures, _) = sweep(&part, tilt, 5e-3, 3.0, &[y_dot(tilt, 20.0, x_dot)], x_dot);
            assert!(failures.is_empty(), "{name} tilt {tilt}°: {failures:?}");
        }
    }
}

#[test]
fn an_arrival_from_below_the_floor_is_not_seated() {
    // ẏ 0 at tilt 15°: the part rises into the goal from under the floor's plane.
    let part = PartParams::block();
    let a = Arrival {
        dx: 0.0,
        dy: 0.0,
        dphi: 0.0,
        x_dot: -2.0,
        y_dot: y_dot(15.0, -15.0, -2.0),
        spin: 3.0,
    };
    let caught = arrive(&part, [-0.1, 0.4, 15f64.to_radians()], &a);
    assert!(!caught.seated(), "{caught:?}");
}
