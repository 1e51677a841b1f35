//! Angles: the one wrap every crate uses.

use std::f64::consts::{PI, TAU};

/// `a` wrapped to [−π, π), rad, and +0 rather than −0.
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w >= PI {
        w - TAU
    } else {
        w + 0.0
    }
}

/// `a` in degrees wrapped to [−180°, 180°).
pub fn wrap_deg(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

/// `a` moved by whole turns to within π of `near` (in [near − π, near + π)), rad.
pub fn unwrap_near(a: f64, near: f64) -> f64 {
    near + ((a - near + PI).rem_euclid(TAU) - PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_one_turn() {
        assert_eq!(wrap(PI), -PI);
        assert_eq!(wrap(-PI), -PI);
        assert!((wrap(3.0 * TAU + 0.5) - 0.5).abs() < 1e-12);
        assert!((wrap(-0.5) + 0.5).abs() < 1e-15);
        assert!(wrap(-TAU).is_sign_positive());
        assert!((wrap_deg(190.0) + 170.0).abs() < 1e-9);
        assert!((wrap_deg(-180.0) + 180.0).abs() < 1e-9);
        assert!((unwrap_near(0.1, 2.0 * TAU) - (2.0 * TAU + 0.1)).abs() < 1e-12);
    }
}
