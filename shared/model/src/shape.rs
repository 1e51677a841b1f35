//! The part's outline and its mass properties.
//!
//! A part is a uniform planar polygon in its own frame u–v (u along the arm, v away from the
//! arm surface). The edge it rests on is its lowest edge (smallest v). From the polygon follow
//! the quantities of the paper's Fig. 2: the height d of the centre of mass above the arm
//! surface and the distances l_A (to the outer vertex A, +u) and l_B (to the inner vertex B, −u).
//! Rectangles, H- and T-shaped parts are all simple polygons; an outline that crosses itself is
//! refused.

use serde::{Deserialize, Serialize};

/// Errors in a part's outline.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// Fewer than three vertices.
    #[error("a part polygon needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    /// A coordinate is NaN or infinite.
    #[error("vertex {0} of the part polygon is not a finite number")]
    NonFinite(usize),
    /// Two edges cross or touch (or neighbours fold onto each other): the outline is not a
    /// simple polygon. Edge k runs from vertex k to vertex k + 1.
    #[error("edges {0} and {1} of the part polygon meet: it is not a simple polygon (it crosses itself)")]
    SelfIntersecting(usize, usize),
    /// The polygon encloses no area.
    #[error("the part polygon encloses no area")]
    ZeroArea,
    /// The centre of mass is not above the resting edge, so the part would tip off.
    #[error("the centre of mass (u = {com_u:.4} m) is not above the resting edge [{edge_min:.4}, {edge_max:.4}] m")]
    ComOutsideEdge { com_u: f64, edge_min: f64, edge_max: f64 },
}

/// The outline of a part, in metres, in the part's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PartShape {
    /// A `width` (along the arm) × `height` rectangle, the paper's block.
    Rectangle { width: f64, height: f64 },
    /// Any simple polygon, vertices `[u, v]` in order (either sense).
    Polygon { vertices: Vec<[f64; 2]> },
}

/// Mass properties of a uniform part of a given mass (Fig. 2 of the paper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// J, moment of inertia about the centre of mass, kg·m².
    pub inertia: f64,
    /// d, height of the centre of mass above the resting edge, m.
    pub d: f64,
    /// l_A, distance along u from the centre of mass to the outer vertex A, m.
    pub l_a: f64,
    /// l_B, distance along u from the centre of mass to the inner vertex B, m.
    pub l_b: f64,
}

impl PartShape {
    /// An H standing on its two posts: 64 mm long, 30 mm high, 12 mm posts joined by a 10 mm
    /// bar at mid height.
    pub fn h_part() -> PartShape {
        let (a, p, b, h) = (0.032, 0.020, 0.005, 0.015);
        PartShape::Polygon {
            vertices: vec![
                [-a, -h],
                [-p, -h],
                [-p, -b],
                [p, -b],
                [p, -h],
                [a, -h],
                [a, h],
                [p, h],
                [p, b],
                [-p, b],
                [-p, h],
                [-a, h],
            ],
        }
    }

    /// An upside-down T: a 66 × 10 mm bar with a 36 × 9 mm stem on its middle, which fits
    /// either slot of the H ([`PartShape::h_part`], 40 × 10 mm) with 2 mm on each side and
    /// 1 mm at its end.
    pub fn t_part() -> PartShape {
        let (a, s, bar, top) = (0.033, 0.018, 0.010, 0.019);
        PartShape::Polygon {
            vertices: vec![
                [-a, 0.0],
                [a, 0.0],
                [a, bar],
                [s, bar],
                [s, top],
                [-s, top],
                [-s, bar],
                [-a, bar],
            ],
        }
    }

    /// The polygon's vertices, counter-clockwise.
    pub fn vertices(&self) -> Vec<[f64; 2]> {
        match self {
            PartShape::Rectangle { width, height } => {
                let (w, h) = (width / 2.0, height / 2.0);
                vec![[-w, -h], [w, -h], [w, h], [-w, h]]
            }
            PartShape::Polygon { vertices } => vertices.clone(),
        }
    }

    /// Mass properties of a uniform part of mass `mass` (kg) with this outline.
    pub fn mass_properties(&self, mass: f64) -> Result<MassProperties, ShapeError> {
        let v = self.vertices();
        if v.len() < 3 {
            return Err(ShapeError::TooFewVertices(v.len()));
        }
        if let Some(i) = v.iter().position(|p| !p[0].is_finite() || !p[1].is_finite()) {
            return Err(ShapeError::NonFinite(i));
        }
        if let Some((a, b)) = crate::polygon::first_crossing(&v) {
            return Err(ShapeError::SelfIntersecting(a, b));
        }
        // Green's theorem: area, first and second moments of a polygon.
        let (mut a2, mut cx6, mut cy6, mut ixx12, mut iyy12) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..v.len() {
            let [x0, y0] = v[i];
            let [x1, y1] = v[(i + 1) % v.len()];
            let cross = x0 * y1 - x1 * y0;
            a2 += cross;
            cx6 += (x0 + x1) * cross;
            cy6 += (y0 + y1) * cross;
            ixx12 += (y0 * y0 + y0 * y1 + y1 * y1) * cross;
            iyy12 += (x0 * x0 + x0 * x1 + x1 * x1) * cross;
        }
        let area = a2 / 2.0;
        if area.abs() < 1e-12 {
            return Err(ShapeError::ZeroArea);
        }
        let (cx, cy) = (cx6 / (3.0 * a2), cy6 / (3.0 * a2));
        // Polar second moment about the origin, then about the centroid (parallel axes).
        let polar_origin = (ixx12 + iyy12) / 12.0 / area;
        let polar_com = polar_origin - (cx * cx + cy * cy);
        let v_min = v.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        let tol = 1e-9_f64.max(1e-9 * v_min.abs());
        let edge = v.iter().filter(|p| (p[1] - v_min).abs() <= tol);
        let (edge_min, edge_max) = edge.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p[0]), hi.max(p[0]))
        });
        if !(edge_min < cx && cx < edge_max) {
            return Err(ShapeError::ComOutsideEdge {
                com_u: cx,
                edge_min,
                edge_max,
            });
        }
        Ok(MassProperties {
            inertia: mass * polar_com,
            d: cy - v_min,
            l_a: edge_max - cx,
            l_b: cx - edge_min,
        })
    }
}

impl PartShape {
    /// The outline with the centre of mass at the origin (the resting edge at v = −d), after
    /// checking it as [`PartShape::mass_properties`] does.
    pub fn outline_about_com(&self) -> Result<Vec<[f64; 2]>, ShapeError> {
        let p = self.mass_properties(1.0)?;
        let v = self.vertices();
        let v_min = v.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min);
        let u_max = v
            .iter()
            .filter(|q| (q[1] - v_min).abs() <= 1e-9_f64.max(1e-9 * v_min.abs()));
        let edge_max = u_max.map(|q| q[0]).fold(f64::NEG_INFINITY, f64::max);
        let (cu, cv) = (edge_max - p.l_a, v_min + p.d);
        Ok(v.iter().map(|q| [q[0] - cu, q[1] - cv]).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_block_matches_the_paper() {
        let m = 0.029;
        let p = PartShape::Rectangle {
            width: 0.06,
            height: 0.03,
        }
        .mass_properties(m)
        .unwrap();
        assert!((p.inertia - m * (0.06f64.powi(2) + 0.03f64.powi(2)) / 12.0).abs() < 1e-12);
        assert!((p.d - 0.015).abs() < 1e-12);
        assert!((p.l_a - 0.03).abs() < 1e-12 && (p.l_b - 0.03).abs() < 1e-12);
    }

    #[test]
    fn clockwise_polygon_gives_the_same_properties() {
        let ccw = PartShape::Rectangle {
            width: 0.06,
            height: 0.03,
        };
        let mut v = ccw.vertices();
        v.reverse();
        let a = ccw.mass_properties(1.0).unwrap();
        let b = PartShape::Polygon { vertices: v }.mass_properties(1.0).unwrap();
        assert!((a.inertia - b.inertia).abs() < 1e-12 && (a.d - b.d).abs() < 1e-12);
    }

    #[test]
    fn t_shape_stands_on_its_bar_with_the_com_low() {
        // A T upside down: a 60 × 10 mm bar on the arm, a 10 × 40 mm stem above it.
        let t = PartShape::Polygon {
            vertices: vec![
                [-0.03, 0.0],
                [0.03, 0.0],
                [0.03, 0.01],
                [0.005, 0.01],
                [0.005, 0.05],
                [-0.005, 0.05],
                [-0.005, 0.01],
                [-0.03, 0.01],
            ],
        };
        let p = t.mass_properties(0.02).unwrap();
        // Areas 6e-4 at v = 0.005 and 4e-4 at v = 0.03: centroid at 0.015.
        assert!((p.d - 0.015).abs() < 1e-12, "d = {}", p.d);
        assert!((p.l_a - 0.03).abs() < 1e-12);
        assert!(p.inertia > 0.0);
    }

    #[test]
    fn bad_polygons_are_named() {
        // A line folds back onto itself: its closing edge runs back over the first.
        let line = PartShape::Polygon {
            vertices: vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
        };
        assert_eq!(line.mass_properties(1.0), Err(ShapeError::SelfIntersecting(0, 2)));
        let speck = PartShape::Polygon {
            vertices: vec![[0.0, 0.0], [1e-6, 0.0], [0.0, 1e-6]],
        };
        assert_eq!(speck.mass_properties(1.0), Err(ShapeError::ZeroArea));
        let two = PartShape::Polygon {
            vertices: vec![[0.0, 0.0], [1.0, 0.0]],
        };
        assert_eq!(two.mass_properties(1.0), Err(ShapeError::TooFewVertices(2)));
        let nan = PartShape::Polygon {
            vertices: vec![[0.0, 0.0], [f64::NAN, 0.0], [0.0, 1.0]],
        };
        assert_eq!(nan.mass_properties(1.0), Err(ShapeError::NonFinite(1)));
        // An L standing on its short foot with the mass overhanging.
        let overhang = PartShape::Polygon {
            vertices: vec![
                [0.0, 0.0],
                [0.01, 0.0],
                [0.01, 0.01],
                [0.1, 0.01],
                [0.1, 0.02],
                [0.0, 0.02],
            ],
        };
        assert!(matches!(
            overhang.mass_properties(1.0),
            Err(ShapeError::ComOutsideEdge { .. })
        ));
    }

    #[test]
    fn a_bow_tie_is_refused_though_its_area_and_centre_of_mass_pass() {
        // A 60 mm base whose sides cross 22.5 mm up, closed by a 20 mm top: the lower
        // triangle outweighs the upper, so the signed area is positive and the centre of
        // mass lies over the base.
        let vertices = vec![[-0.03, 0.0], [0.03, 0.0], [-0.01, 0.03], [0.01, 0.03]];
        let area2: f64 = (0..4)
            .map(|i| {
                let (a, b) = (vertices[i], vertices[(i + 1) % 4]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum();
        assert!(area2 > 1e-4, "signed area {}", area2 / 2.0);
        let bow = PartShape::Polygon { vertices };
        assert_eq!(bow.mass_properties(0.02), Err(ShapeError::SelfIntersecting(1, 3)));
        assert_eq!(bow.outline_about_com(), Err(ShapeError::SelfIntersecting(1, 3)));
        let shown = ShapeError::SelfIntersecting(1, 3).to_string();
        assert!(
            shown.contains("edges 1 and 3") && shown.contains("not a simple polygon"),
            "{shown}"
        );
    }
}
