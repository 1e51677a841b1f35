//! Drawing in the vertical plane: the cell's (x, y), y up, is Foxglove's (x, z), z up, seen
//! along +y; an angle θ in the cell is a turn about −y.

use foxglove::messages::line_primitive::Type as LineType;
use foxglove::messages::{
    Color, CubePrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SpherePrimitive, Timestamp, Vector3,
};

/// The cell frame, the root of the scene.
pub const CELL_FRAME: &str = "cell";
/// The arm's frame: turned by θ about the pivot.
pub const ARM_FRAME: &str = "arm";

/// A Foxglove time from cell time, ns.
pub fn stamp(ns: u64) -> Timestamp {
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}

/// The cell's point (x, y) in the scene.
pub fn point([x, y]: [f64; 2]) -> Point3 {
    Point3 { x, y: 0.0, z: y }
}

/// The turn by `theta` (rad, counter-clockwise in the cell) about −y.
pub fn turn(theta: f64) -> Quaternion {
    let (s, c) = (0.5 * theta).sin_cos();
    Quaternion {
        x: 0.0,
        y: -s,
        z: 0.0,
        w: c,
    }
}

/// The pose at the cell's (x, y), turned by `phi`.
pub fn pose([x, y]: [f64; 2], phi: f64) -> Pose {
    Pose {
        position: Some(Vector3 { x, y: 0.0, z: y }),
        orientation: Some(turn(phi)),
    }
}

pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

/// A closed outline (`closed`) or a polyline through `points`, cell coordinates.
pub fn line(points: &[[f64; 2]], closed: bool, thickness: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: match closed {
            true => LineType::LineLoop,
            false => LineType::LineStrip,
        } as i32,
        pose: Some(pose([0.0, 0.0], 0.0)),
        thickness,
        scale_invariant: false,
        points: points.iter().map(|&p| point(p)).collect(),
        color: Some(color),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// A box centred at the cell's `at`, `size` (along x, along y) and 2 cm deep, turned by `phi`.
pub fn block(at: [f64; 2], phi: f64, [w, h]: [f64; 2], color: Color) -> CubePrimitive {
    CubePrimitive {
        pose: Some(pose(at, phi)),
        size: Some(Vector3 { x: w, y: 0.02, z: h }),
        color: Some(color),
    }
}

/// A dot of diameter `size` at the cell's `at`.
pub fn dot(at: [f64; 2], size: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Some(pose(at, 0.0)),
        size: Some(Vector3 {
            x: size,
            y: size,
            z: size,
        }),
        color: Some(color),
    }
}

/// An entity `id` in `frame` at cell time `ns`, nothing drawn yet.
pub fn entity(id: &str, frame: &str, ns: u64) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp(ns)),
        frame_id: frame.to_owned(),
        id: id.to_owned(),
        ..SceneEntity::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_takes_x_to_up() {
        let q = turn(core::f64::consts::FRAC_PI_2);
        // v' = q v q*, for v = x: (1 − 2(y² + z²), 2(xy + wz), 2(xz − wy)).
        let (x, y, z) = (
            1.0 - 2.0 * (q.y * q.y + q.z * q.z),
            2.0 * (q.x * q.y + q.w * q.z),
            2.0 * (q.x * q.z - q.w * q.y),
        );
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12 && (z - 1.0).abs() < 1e-12);
        assert_eq!(stamp(1_500_000_000), Timestamp::new(1, 500_000_000));
        assert_eq!(point([0.1, 0.2]).z, 0.2);
    }
}
