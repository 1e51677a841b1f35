//! A part's outline: a simple polygon in the part frame u–v (u along the arm, v away from the
//! plate), its checks, its area moments, and its exact convex decomposition for rapier.

use crate::error::PlantError;
use rapier2d::geometry::SharedShape;
use rapier2d::math::{Pose, Vector};
use rapier2d::parry::shape::TriMesh;
use rapier2d::parry::transformation::hertel_mehlhorn;

/// How a part lies on the plate: as described, or mirrored (u → −u).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Presentation {
    /// The outline as given.
    #[default]
    Upright,
    /// The outline mirrored about its v axis (u → −u).
    Mirrored,
}

/// A checked outline with its centre of mass at the origin, counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Outline {
    /// Vertices about the centre of mass, m, counter-clockwise.
    pub vertices: Vec<[f64; 2]>,
    /// Where the centre of mass lies in the frame the vertices were given in (as presented), m.
    pub centroid: [f64; 2],
    /// Area, m².
    pub area: f64,
    /// Polar second moment of area about the centre of mass, m⁴ / m² (inertia per unit mass), m².
    pub gyration2: f64,
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Do the closed segments p–q and r–s share a point?
fn segments_meet(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> bool {
    let (d1, d2) = (cross(r, s, p), cross(r, s, q));
    let (d3, d4) = (cross(p, q, r), cross(p, q, s));
    let within = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        c[0] >= a[0].min(b[0]) && c[0] <= a[0].max(b[0]) && c[1] >= a[1].min(b[1]) && c[1] <= a[1].max(b[1])
    };
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return true;
    }
    (d1 == 0.0 && within(r, s, p))
        || (d2 == 0.0 && within(r, s, q))
        || (d3 == 0.0 && within(p, q, r))
        || (d4 == 0.0 && within(p, q, s))
}

/// The vertices' area moments by Green's theorem: signed area, centroid, polar second moment
/// about the origin per unit area.
fn moments(v: &[[f64; 2]]) -> (f64, [f64; 2], f64) {
    let (mut a2, mut cx6, mut cy6, mut j12) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..v.len() {
        let [x0, y0] = v[i];
        let [x1, y1] = v[(i + 1) % v.len()];
        let c = x0 * y1 - x1 * y0;
        a2 += c;
        cx6 += (x0 + x1) * c;
        cy6 += (y0 + y1) * c;
        j12 += (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1) * c;
    }
    let area = 0.5 * a2;
    (area, [cx6 / (3.0 * a2), cy6 / (3.0 * a2)], j12 / 12.0 / area)
}

impl Outline {
    /// Checks `vertices` (either sense) and moves them about their centroid; `field` names them
    /// in the error: fewer than 3 vertices, a non-finite coordinate, a zero-length or crossing
    /// edge, or no area.
    pub(crate) fn new(vertices: &[[f64; 2]], presentation: Presentation, field: &str) -> Result<Outline, PlantError> {
        let n = vertices.len();
        if n < 3 {
            return Err(PlantError::param(
                field,
                n as f64,
                "an outline needs at least 3 vertices",
            ));
        }
        if let Some(k) = vertices.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(PlantError::param(
                format!("{field}[{k}]"),
                f64::NAN,
                "must be finite numbers",
            ));
        }
        for i in 0..n {
            let (p, q) = (vertices[i], vertices[(i + 1) % n]);
            if (p[0] - q[0]).hypot(p[1] - q[1]) < 1.0e-9 {
                return Err(PlantError::param(
                    format!("{field}[{i}]"),
                    i as f64,
                    "repeats the next vertex",
                ));
            }
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                if segments_meet(p, q, vertices[j], vertices[(j + 1) % n]) {
                    let why = format!("edge {i} intersects edge {j}: the outline must be a simple polygon");
                    return Err(PlantError::param(field, i as f64, why));
                }
            }
        }
        let mut v: Vec<[f64; 2]> = match presentation {
            Presentation::Upright => vertices.to_vec(),
            Presentation::Mirrored => vertices.iter().map(|p| [-p[0], p[1]]).collect(),
        };
        let (area, _, _) = moments(&v);
        if area.abs() < 1.0e-10 {
            return Err(PlantError::param(field, area, "the outline encloses no area"));
        }
        if area < 0.0 {
            v.reverse();
        }
        let (area, c, j_origin) = moments(&v);
        let v: Vec<[f64; 2]> = v.iter().map(|p| [p[0] - c[0], p[1] - c[1]]).collect();
        Ok(Outline {
            vertices: v,
            centroid: c,
            area,
            gyration2: j_origin - (c[0] * c[0] + c[1] * c[1]),
        })
    }

    /// A `length` × `height` rectangle.
    pub(crate) fn rectangle(length: f64, height: f64) -> Outline {
        let (a, b) = (0.5 * length, 0.5 * height);
        Outline {
            vertices: vec![[-a, -b], [a, -b], [a, b], [-a, b]],
            centroid: [0.0, 0.0],
            area: length * height,
            gyration2: (length * length + height * height) / 12.0,
        }
    }

    /// Smallest and largest u, smallest and largest v of the vertices, m.
    pub(crate) fn bounds(&self) -> [f64; 4] {
        self.vertices.iter().fold(
            [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY],
            |b, p| [b[0].min(p[0]), b[1].max(p[0]), b[2].min(p[1]), b[3].max(p[1])],
        )
    }

    /// The resting edge (the vertices at the lowest v): its smallest and largest u, m.
    pub(crate) fn resting_edge(&self) -> (f64, f64) {
        let v_min = self.bounds()[2];
        self.vertices
            .iter()
            .filter(|p| p[1] - v_min < 1.0e-9)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[0]), hi.max(p[0]))
            })
    }

    /// Distance from the centre of mass to the farthest vertex, m.
    pub(crate) fn reach(&self) -> f64 {
        self.vertices.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max)
    }

    /// Is the outline convex?
    fn is_convex(&self) -> bool {
        let n = self.vertices.len();
        (0..n).all(|i| cross(self.vertices[i], self.vertices[(i + 1) % n], self.vertices[(i + 2) % n]) >= -1.0e-15)
    }

    /// The outline as a rapier shape: a convex polygon, or a compound of the convex pieces of
    /// its ear-clipping triangulation merged by Hertel–Mehlhorn (an exact partition). A piece
    /// that is an axis-aligned rectangle (the H's and the T's all are) is a cuboid, whose
    /// contacts parry computes with its box–box routine rather than the general polygon one.
    pub(crate) fn shape(&self) -> SharedShape {
        let points: Vec<Vector> = self.vertices.iter().map(|p| Vector::new(p[0], p[1])).collect();
        if self.is_convex() {
            if let Some(s) = SharedShape::convex_polyline(points.clone()) {
                return s;
            }
        }
        let triangles = TriMesh::from_polygon(points.clone())
            .map(|m| m.indices().to_vec())
            .unwrap_or_default();
        let pieces: Vec<(Pose, SharedShape)> = hertel_mehlhorn(&points, &triangles)
            .into_iter()
            .filter_map(|piece| match rectangle_of(&piece) {
                Some((centre, half)) => Some((Pose::from_translation(centre), SharedShape::cuboid(half.x, half.y))),
                None => SharedShape::convex_polyline(piece).map(|s| (Pose::IDENTITY, s)),
            })
            .collect();
        // A checked outline always triangulates; were it not to, its convex hull stands in.
        match pieces.is_empty() {
            true => SharedShape::convex_hull(&points).unwrap_or_else(|| SharedShape::ball(self.reach())),
            false => SharedShape::compound(pieces),
        }
    }
}

/// The centre and half extents of `piece` if it is an axis-aligned rectangle, m.
fn rectangle_of(piece: &[Vector]) -> Option<(Vector, Vector)> {
    if piece.len() != 4 {
        return None;
    }
    let (lo, hi) = piece.iter().fold(
        (Vector::splat(f64::INFINITY), Vector::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let on_corner = |p: &Vector| {
        ((p.x - lo.x).abs() < 1e-12 || (p.x - hi.x).abs() < 1e-12)
            && ((p.y - lo.y).abs() < 1e-12 || (p.y - hi.y).abs() < 1e-12)
    };
    let distinct = (0..4).all(|i| (piece[i] - piece[(i + 1) % 4]).length() > 1e-12);
    (piece.iter().all(on_corner) && distinct && hi.x - lo.x > 0.0 && hi.y - lo.y > 0.0)
        .then(|| ((lo + hi) * 0.5, (hi - lo) * 0.5))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_and_checks() {
        let r = Outline::new(
            &[[0.0, 0.0], [0.06, 0.0], [0.06, 0.03], [0.0, 0.03]],
            Presentation::Upright,
            "o",
        )
        .unwrap();
        let box_ = Outline::rectangle(0.06, 0.03);
        assert!((r.area - box_.area).abs() < 1e-15 && (r.gyration2 - box_.gyration2).abs() < 1e-15);
        let b = r.bounds();
        assert!(
            [-0.03, 0.03, -0.015, 0.015]
                .iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() < 1e-12),
            "{b:?}"
        );
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        let e = Outline::new(&bow, Presentation::Upright, "o").unwrap_err();
        assert!(e.to_string().contains("intersects"), "{e}");
        assert!(Outline::new(&[[0.0, 0.0], [1.0, 0.0]], Presentation::Upright, "o").is_err());
        let cw = [[0.0, 0.03], [0.06, 0.03], [0.06, 0.0], [0.0, 0.0]];
        let m = Outline::new(&cw, Presentation::Mirrored, "o").unwrap();
        assert!((m.area - 0.0018).abs() < 1e-12);
        // An H splits into convex pieces whose areas add up to the outline's.
        let h = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [2.0, 1.0],
            [2.0, 0.0],
            [3.0, 0.0],
            [3.0, 3.0],
            [2.0, 3.0],
            [2.0, 2.0],
            [1.0, 2.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ];
        let h = Outline::new(&h, Presentation::Upright, "o").unwrap();
        let shape = h.shape();
        let compound = shape.as_compound().expect("a non-convex outline is a compound");
        let area: f64 = compound
            .shapes()
            .iter()
            .map(|(_, s)| s.mass_properties(1.0).mass())
            .sum();
        assert!(
            compound.shapes().len() >= 3 && (area - h.area).abs() < 1e-9,
            "{area} vs {}",
            h.area
        );
    }
}
