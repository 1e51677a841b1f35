//! A pallet nest: a small open box (a floor and two side walls) fixed in the cell.

use serde::{Deserialize, Serialize};

/// One nest. Its frame has the origin at the centre of the floor's top surface and its first
/// axis along the floor; `angle` turns it counter-clockwise from the cell's x axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NestParams {
    /// x of the centre of the floor's top surface, m.
    pub x: f64,
    /// y of the centre of the floor's top surface, m.
    pub y: f64,
    /// Orientation of the nest, rad, counter-clockwise.
    pub angle: f64,
    /// Distance between the walls' inner faces, m.
    pub inner_width: f64,
    /// Height of the walls above the floor's top surface, m.
    pub wall_height: f64,
    /// Thickness of the floor and of the walls, m.
    pub thickness: f64,
    /// Friction coefficient of the nest against the part.
    pub friction: f64,
}

impl Default for NestParams {
    /// A level nest at the nominal goal (x 0, y 0.4), 90 mm wide inside with 25 mm walls:
    /// room for the 60 × 30 mm block lying in it in either direction.
    fn default() -> Self {
        NestParams {
            x: 0.0,
            y: 0.4,
            angle: 0.0,
            inner_width: 0.09,
            wall_height: 0.025,
            thickness: 0.005,
            friction: 0.4,
        }
    }
}

/// A box of the nest in the nest's frame: centre (u, v) and half extents, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NestBox {
    pub centre: [f64; 2],
    pub half: [f64; 2],
}

impl NestParams {
    /// The floor and the two walls, in the nest's frame.
    pub(crate) fn boxes(&self) -> [NestBox; 3] {
        let t = self.thickness;
        let half_outer = 0.5 * self.inner_width + t;
        let floor = NestBox {
            centre: [0.0, -0.5 * t],
            half: [half_outer, 0.5 * t],
        };
        let wall = |side: f64| NestBox {
            centre: [side * (0.5 * self.inner_width + 0.5 * t), 0.5 * self.wall_height],
            half: [0.5 * t, 0.5 * self.wall_height],
        };
        [floor, wall(-1.0), wall(1.0)]
    }

    /// A point (x, y) of the cell in the nest's frame, m.
    pub fn to_local(&self, x: f64, y: f64) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        let (dx, dy) = (x - self.x, y - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// A point of the nest's frame in the cell, m.
    pub(crate) fn to_cell(&self, u: f64, v: f64) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        [self.x + c * u - s * v, self.y + s * u + c * v]
    }

    /// Is a centre of mass at (x, y), m, inside the nest: between the walls and above the floor,
    /// no higher than `reach` above the walls' top?
    pub fn contains(&self, x: f64, y: f64, reach: f64) -> bool {
        let [u, v] = self.to_local(x, y);
        u.abs() <= 0.5 * self.inner_width && v >= 0.0 && v <= self.wall_height + reach
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_and_containment_follow_the_nest_frame() {
        let nest = NestParams {
            angle: std::f64::consts::FRAC_PI_2,
            ..NestParams::default()
        };
        let [floor, left, right] = nest.boxes();
        assert!((floor.half[0] - 0.05).abs() < 1e-12 && (floor.centre[1] + 0.0025).abs() < 1e-12);
        assert!((left.centre[0] + 0.0475).abs() < 1e-12 && (right.centre[0] - 0.0475).abs() < 1e-12);
        // Turned by 90°: the nest's "up" is the cell's −x.
        let [x, y] = nest.to_cell(0.0, 0.01);
        assert!((x + 0.01).abs() < 1e-12 && (y - 0.4).abs() < 1e-12);
        assert!(nest.contains(-0.01, 0.41, 0.0) && !nest.contains(0.01, 0.4, 0.0));
        let level = NestParams::default();
        assert!(level.contains(0.0, 0.415, 0.034) && !level.contains(0.06, 0.415, 0.034));
        assert!(!level.contains(0.0, 0.39, 0.034) && !level.contains(0.0, 0.5, 0.034));
    }
}
