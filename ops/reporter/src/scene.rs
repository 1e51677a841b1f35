//! The throw drawn to scale (the paper's Figs. 3 and 10): the arm at moments of its motion,
//! the part on it and along its flight, the goal pose, the pallet nests. Everything in the cell
//! frame, m.

use throwcell_fit::Pose;

/// A closed polygon, m.
pub type Polygon = Vec<[f64; 2]>;

/// What the throw figure shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// The arm plate's top surface at moments of the motion: its two ends.
    pub arm: Vec<[[f64; 2]; 2]>,
    /// The part on the arm at the same moments.
    pub part_on_arm: Vec<Polygon>,
    /// The part as the camera saw it along its flight.
    pub flight: Vec<Polygon>,
    /// The path of its centre of mass in flight.
    pub path: Vec<[f64; 2]>,
    /// The part at the goal pose z_d.
    pub goal: Polygon,
    /// The nests' outlines.
    pub nests: Vec<Polygon>,
}

/// `outline` (about the centre of mass) placed at `pose`.
pub fn placed(outline: &[[f64; 2]], pose: &Pose) -> Polygon {
    let (s, c) = pose.phi.sin_cos();
    outline
        .iter()
        .map(|p| [pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]])
        .collect()
}

/// The arm's top surface at angle θ: from −reach to +reach through the pivot.
pub fn arm_at(theta: f64, reach: f64) -> [[f64; 2]; 2] {
    let (s, c) = theta.sin_cos();
    [[-reach * c, -reach * s], [reach * c, reach * s]]
}

/// The pose of the part resting on the arm at angle θ, its centre of mass at `radius` along
/// the arm and `d` above it.
pub fn on_arm(theta: f64, radius: f64, d: f64) -> Pose {
    let (s, c) = theta.sin_cos();
    Pose {
        x: radius * c - d * s,
        y: radius * s + d * c,
        phi: theta,
    }
}

/// A nest's outline (floor and walls as one U-shaped polygon) from its centre of the floor's
/// top surface `(x, y)`, `angle`, inner width, wall height and thickness, m.
pub fn nest_outline(x: f64, y: f64, angle: f64, inner_width: f64, wall_height: f64, thickness: f64) -> Polygon {
    let (w, h, t) = (0.5 * inner_width, wall_height, thickness);
    let local = [
        [-w - t, -t],
        [w + t, -t],
        [w + t, h],
        [w, h],
        [w, 0.0],
        [-w, 0.0],
        [-w, h],
        [-w - t, h],
    ];
    placed(&local, &Pose { x, y, phi: angle })
}

/// Every `every`-th item of `items`, and the last one.
pub fn thinned<T: Clone>(items: &[T], every: usize) -> Vec<T> {
    let every = every.max(1);
    let mut out: Vec<T> = items.iter().step_by(every).cloned().collect();
    if let Some(last) = items.last() {
        if !(items.len() - 1).is_multiple_of(every) {
            out.push(last.clone());
        }
    }
    out
}

/// The bounding box of the scene, (x_min, x_max, y_min, y_max), with `pad` m around it and the
/// same scale on both axes once drawn into `aspect` (width / height).
pub fn bounds(scene: &Scene, pad: f64, aspect: f64) -> (f64, f64, f64, f64) {
    let points = scene
        .arm
        .iter()
        .flatten()
        .chain(scene.part_on_arm.iter().flatten())
        .chain(scene.flight.iter().flatten())
        .chain(scene.goal.iter())
        .chain(scene.nests.iter().flatten());
    bounds_of(points, pad, aspect)
}

/// The bounding box of `points` as [`bounds`] makes it.
pub fn bounds_of<'a>(points: impl Iterator<Item = &'a [f64; 2]>, pad: f64, aspect: f64) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in points.filter(|p| p[0].is_finite() && p[1].is_finite()) {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    if !x0.is_finite() {
        return (-1.0, 1.0, -1.0, 1.0);
    }
    let (mut w, mut h) = (x1 - x0 + 2.0 * pad, y1 - y0 + 2.0 * pad);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    if w / h < aspect {
        w = h * aspect;
    } else {
        h = w / aspect;
    }
    (cx - 0.5 * w, cx + 0.5 * w, cy - 0.5 * h, cy + 0.5 * h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outlines_are_placed_about_the_centre_of_mass() {
        let o = [[-0.03, -0.015], [0.03, -0.015], [0.03, 0.015], [-0.03, 0.015]];
        let p = placed(
            &o,
            &Pose {
                x: 1.0,
                y: 2.0,
                phi: std::f64::consts::FRAC_PI_2,
            },
        );
        // Turned by 90°: the corner (−0.03, −0.015) goes to (1.015, 1.97).
        assert!((p[0][0] - 1.015).abs() < 1e-12 && (p[0][1] - 1.97).abs() < 1e-12);
    }

    #[test]
    fn the_part_rests_on_the_arm() {
        let pose = on_arm(0.0, 0.25, 0.015);
        assert_eq!((pose.x, pose.y, pose.phi), (0.25, 0.015, 0.0));
        let arm = arm_at(std::f64::consts::FRAC_PI_2, 0.31);
        assert!((arm[1][1] - 0.31).abs() < 1e-12 && arm[1][0].abs() < 1e-12);
        let nest = nest_outline(-0.17, 0.27, 0.0, 0.12, 0.025, 0.005);
        assert_eq!(nest.len(), 8);
        assert!((nest[0][0] + 0.235).abs() < 1e-12 && (nest[0][1] - 0.265).abs() < 1e-12);
    }

    #[test]
    fn bounds_keep_the_scale_and_thinning_keeps_the_last() {
        let scene = Scene {
            arm: vec![[[-1.0, 0.0], [1.0, 0.0]]],
            goal: vec![[0.0, 0.5]],
            ..Scene::default()
        };
        let (x0, x1, y0, y1) = bounds(&scene, 0.0, 1.0);
        assert!(((x1 - x0) - (y1 - y0)).abs() < 1e-12 && x0 == -1.0 && (y0 + 0.75).abs() < 1e-12);
        assert_eq!(thinned(&[1, 2, 3, 4, 5, 6], 4), vec![1, 5, 6]);
        assert_eq!(thinned(&[1, 2, 3], 1), vec![1, 2, 3]);
    }
}
