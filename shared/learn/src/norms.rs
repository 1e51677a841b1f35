//! The error of a throw (26) and its norms as Fig. 7 draws them.

use throwcell_model::Goal;

/// e = z_d − z (26), with the orientation's error wrapped into (−π, π].
pub fn error(goal: &Goal, z: &Goal) -> Goal {
    Goal {
        x: goal.x - z.x,
        y: goal.y - z.y,
        phi: wrap(goal.phi - z.phi),
        y_dot: goal.y_dot - z.y_dot,
    }
}

pub(crate) use throwcell_model::angle::wrap;

/// The error norms of Fig. 7: position (m), orientation (rad), vertical velocity (m/s).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ErrorNorms {
    /// |(e_x, e_y)|, m.
    pub pos: f64,
    /// |e_φ|, rad.
    pub phi: f64,
    /// |e_ẏ|, m/s.
    pub y_dot: f64,
}

impl ErrorNorms {
    /// The norms of an error `e` (26).
    pub fn of(e: &Goal) -> ErrorNorms {
        ErrorNorms {
            pos: e.x.hypot(e.y),
            phi: e.phi.abs(),
            y_dot: e.y_dot.abs(),
        }
    }
}

/// When a throw is good enough: every norm under its bound.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Threshold {
    /// Position, m (the paper: 2.5 mm).
    pub pos: f64,
    /// Orientation, rad (the paper: 0.1°).
    pub phi: f64,
    /// Vertical velocity, m/s (the paper: 0.01).
    pub y_dot: f64,
}

impl Default for Threshold {
    /// The paper's: 2.5 mm, 0.1°, 0.01 m/s.
    fn default() -> Self {
        Threshold {
            pos: 2.5e-3,
            phi: 0.1_f64.to_radians(),
            y_dot: 0.01,
        }
    }
}

impl Threshold {
    /// Whether every norm is under its bound.
    pub fn met(&self, n: &ErrorNorms) -> bool {
        n.pos < self.pos && n.phi < self.phi && n.y_dot < self.y_dot
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_errors_wrap_the_short_way() {
        let goal = Goal {
            x: 0.0,
            y: 0.4,
            phi: 179f64.to_radians(),
            y_dot: 0.0,
        };
        let z = Goal {
            phi: (-179f64).to_radians(),
            y: 0.397,
            ..goal
        };
        let e = error(&goal, &z);
        assert!((e.phi.to_degrees() + 2.0).abs() < 1e-9, "{}", e.phi.to_degrees());
        let n = ErrorNorms::of(&e);
        assert!((n.pos - 0.003).abs() < 1e-12);
        assert!(!Threshold::default().met(&n));
        let small = ErrorNorms {
            pos: 1e-3,
            phi: 0.05f64.to_radians(),
            y_dot: 0.002,
        };
        assert!(Threshold::default().met(&small));
    }
}
