//! Polygons as the clearance checks see them: simple-polygon checks (on the model's
//! [`throwcell_model::polygon`]), the split of a polygon into convex pieces (ear clipping and
//! Hertel–Mehlhorn, both parry's) and their distances.

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{self, PointQuery};
use parry2d_f64::shape::{ConvexPolygon, TriMesh};
use parry2d_f64::transformation::hertel_mehlhorn;
use throwcell_model::polygon::{first_crossing, orient, signed_area2};

pub use throwcell_model::polygon::segments_intersect;

/// Why a polygon cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolygonError {
    #[error("a polygon needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    #[error("vertex {0} is not a finite number")]
    NonFinite(usize),
    #[error("edges {0} and {1} cross: the polygon is not simple")]
    SelfIntersecting(usize, usize),
    #[error("the polygon encloses no area")]
    ZeroArea,
    #[error("the polygon could not be split into convex pieces")]
    Decomposition,
}

/// Checks that `p` is a simple polygon of finite vertices enclosing an area: no two edges meet
/// except neighbours at their shared vertex.
pub fn check_simple(p: &[[f64; 2]]) -> Result<(), PolygonError> {
    let n = p.len();
    if n < 3 {
        return Err(PolygonError::TooFewVertices(n));
    }
    if let Some(i) = p.iter().position(|v| !(v[0].is_finite() && v[1].is_finite())) {
        return Err(PolygonError::NonFinite(i));
    }
    if let Some((i, j)) = first_crossing(p) {
        return Err(PolygonError::SelfIntersecting(i, j));
    }
    if signed_area2(p).abs() < 1e-18 {
        return Err(PolygonError::ZeroArea);
    }
    Ok(())
}

/// The polygon counter-clockwise.
pub fn counter_clockwise(p: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut v = p.to_vec();
    if signed_area2(&v) < 0.0 {
        v.reverse();
    }
    v
}

/// A simple polygon as convex pieces, with a bounding circle for quick rejection.
#[derive(Debug, Clone)]
pub struct Pieces {
    pub pieces: Vec<ConvexPolygon>,
    /// Centre and radius of a circle holding the polygon, in the polygon's own frame.
    pub centre: [f64; 2],
    pub radius: f64,
}

impl Pieces {
    /// Splits a simple polygon (checked by [`check_simple`]) into convex pieces.
    pub fn new(p: &[[f64; 2]]) -> Result<Self, PolygonError> {
        check_simple(p)?;
        let ccw = counter_clockwise(p);
        let pts: Vec<Vector> = ccw.iter().map(|v| Vector::new(v[0], v[1])).collect();
        let pieces: Vec<ConvexPolygon> = if is_convex(&ccw) {
            vec![ConvexPolygon::from_convex_polyline(pts).ok_or(PolygonError::Decomposition)?]
        } else {
            let mesh = TriMesh::from_polygon(pts).ok_or(PolygonError::Decomposition)?;
            hertel_mehlhorn(mesh.vertices(), mesh.indices())
                .into_iter()
                .map(|piece| ConvexPolygon::from_convex_polyline(piece).ok_or(PolygonError::Decomposition))
                .collect::<Result<_, _>>()?
        };
        let n = ccw.len() as f64;
        let centre = [
            ccw.iter().map(|v| v[0]).sum::<f64>() / n,
            ccw.iter().map(|v| v[1]).sum::<f64>() / n,
        ];
        let radius = ccw
            .iter()
            .map(|v| (v[0] - centre[0]).hypot(v[1] - centre[1]))
            .fold(0.0, f64::max);
        Ok(Pieces { pieces, centre, radius })
    }

    /// The centre of the bounding circle with the polygon at `pose`.
    pub fn centre_at(&self, pose: &Pose) -> Vector {
        pose.transform_point(Vector::new(self.centre[0], self.centre[1]))
    }
}

fn is_convex(ccw: &[[f64; 2]]) -> bool {
    let n = ccw.len();
    (0..n).all(|i| orient(ccw[i], ccw[(i + 1) % n], ccw[(i + 2) % n]) >= 0.0)
}

/// The pose (x, y) + R(φ).
pub fn pose(x: f64, y: f64, phi: f64) -> Pose {
    Pose::new(Vector::new(x, y), phi)
}

/// The least distance between two polygons at their poses; 0 when they touch or overlap.
pub fn distance(a: &Pieces, pa: &Pose, b: &Pieces, pb: &Pose) -> f64 {
    let mut best = f64::INFINITY;
    for ca in &a.pieces {
        for cb in &b.pieces {
            // Convex polygon pairs are always supported by parry's dispatcher.
            let d = query::distance(pa, ca, pb, cb).map(|d| d.distance).unwrap_or(0.0);
            best = best.min(d);
            if best <= 0.0 {
                return 0.0;
            }
        }
    }
    best
}

/// The least distance from `point` to the polygon (in its own frame); 0 inside it.
pub fn distance_to_point(a: &Pieces, point: [f64; 2]) -> f64 {
    let p = Vector::new(point[0], point[1]);
    a.pieces
        .iter()
        .map(|c| c.distance_to_point(&Pose::IDENTITY, p, true))
        .fold(f64::INFINITY, f64::min)
}

/// Do two polygons at their poses share any point?
pub fn intersect(a: &Pieces, pa: &Pose, b: &Pieces, pb: &Pose) -> bool {
    a.pieces.iter().any(|ca| {
        b.pieces.iter().any(|cb| {
            query::intersection_test(pa, ca, pb, cb)
                .map(|r| r.intersecting)
                .unwrap_or(true)
        })
    })
}

/// The y of segment a–b above `x`, if it spans `x` and is not vertical.
fn y_above(a: [f64; 2], b: [f64; 2], x: f64) -> Option<f64> {
    let (lo, hi) = (a[0].min(b[0]), a[0].max(b[0]));
    (hi - lo > 1e-12 && (lo..=hi).contains(&x)).then(|| a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0]))
}

/// Where a part comes to rest lowered straight down onto `fixed` (polygons, cell frame): the
/// y of its centre of mass, at `x`, when its outline `moving` (about its centre of mass, as
/// turned) first touches one; `None` if nothing lies below it. Each of its vertices stops on
/// the highest edge of `fixed` in its column, and each vertex of `fixed` on the part's lowest
/// edge above it, so the part rests on top of whatever stands in its way.
pub fn rest_height(moving: &[[f64; 2]], x: f64, fixed: &[Vec<[f64; 2]>]) -> Option<f64> {
    let part: Vec<[f64; 2]> = moving.iter().map(|p| [p[0] + x, p[1]]).collect();
    let edges = |p: &[[f64; 2]]| (0..p.len()).map(|i| (p[i], p[(i + 1) % p.len()])).collect::<Vec<_>>();
    let mut best: Option<f64> = None;
    let mut keep = |y: f64| best = Some(best.map_or(y, |b: f64| b.max(y)));
    let part_edges = edges(&part);
    for body in fixed {
        for (a, b) in edges(body) {
            part.iter()
                .filter_map(|p| Some(y_above(a, b, p[0])? - p[1]))
                .for_each(&mut keep);
        }
        for q in body {
            part_edges
                .iter()
                .filter_map(|&(a, b)| Some(q[1] - y_above(a, b, q[0])?))
                .for_each(&mut keep);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The T standing on its bar, of the layout's tests.
    fn t_part() -> Vec<[f64; 2]> {
        crate::layout::tests::t_part().shape.vertices()
    }

    #[test]
    fn a_part_lowered_onto_a_stack_rests_on_its_highest_point_below() {
        // An H (40 × 10 mm slots) lowered onto a T whose 36 × 9 mm stem stands on a 10 mm bar:
        // its posts stop on the bar, 1 mm before its slot's ceiling would meet the stem.
        let t = vec![
            [-0.033, 0.0],
            [0.033, 0.0],
            [0.033, 0.01],
            [0.018, 0.01],
            [0.018, 0.019],
            [-0.018, 0.019],
            [-0.018, 0.01],
            [-0.033, 0.01],
        ];
        let h = vec![
            [-0.032, -0.015],
            [-0.02, -0.015],
            [-0.02, -0.005],
            [0.02, -0.005],
            [0.02, -0.015],
            [0.032, -0.015],
            [0.032, 0.015],
            [0.02, 0.015],
            [0.02, 0.005],
            [-0.02, 0.005],
            [-0.02, 0.015],
            [-0.032, 0.015],
        ];
        let y = rest_height(&h, 0.0, std::slice::from_ref(&t)).unwrap();
        assert!((y - 0.025).abs() < 1e-12, "{y}");
        // Beside the T, over nothing, it does not rest; half over it, on the bar's corner.
        assert_eq!(rest_height(&h, 0.2, std::slice::from_ref(&t)), None);
        let y = rest_height(&h, 0.06, &[t]).unwrap();
        assert!((y - 0.025).abs() < 1e-12, "{y}");
    }

    #[test]
    fn a_bow_tie_is_not_simple_and_a_t_is() {
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(check_simple(&bow), Err(PolygonError::SelfIntersecting(0, 2)));
        assert_eq!(check_simple(&t_part()), Ok(()));
        let spike = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 0.0], [0.5, 1.0]];
        assert!(matches!(check_simple(&spike), Err(PolygonError::SelfIntersecting(..))));
        assert_eq!(
            check_simple(&[[0.0, 0.0], [1.0, 0.0]]),
            Err(PolygonError::TooFewVertices(2))
        );
        assert_eq!(
            check_simple(&[[0.0, 0.0], [f64::INFINITY, 0.0], [0.0, 1.0]]),
            Err(PolygonError::NonFinite(1))
        );
    }

    #[test]
    fn a_t_splits_into_convex_pieces_that_keep_its_notch_free() {
        let mut cw = t_part();
        cw.reverse();
        let t = Pieces::new(&cw).unwrap();
        assert!(t.pieces.len() >= 2);
        let area: f64 = t
            .pieces
            .iter()
            .map(|c| {
                let p: Vec<[f64; 2]> = c.points().iter().map(|v| [v.x, v.y]).collect();
                signed_area2(&p) / 2.0
            })
            .sum();
        assert!((area - 1e-3).abs() < 1e-12, "area {area}");
        // A 2 mm square in the notch beside the stem, 1 mm from the stem and 1 mm above the bar.
        let dot = Pieces::new(&[[0.0, 0.0], [0.002, 0.0], [0.002, 0.002], [0.0, 0.002]]).unwrap();
        let (pt, pd) = (pose(0.0, 0.0, 0.0), pose(0.006, 0.011, 0.0));
        assert!((distance(&t, &pt, &dot, &pd) - 0.001).abs() < 1e-9);
        assert!(!intersect(&t, &pt, &dot, &pd));
        assert!(intersect(&t, &pt, &dot, &pose(0.004, 0.011, 0.0)));
        assert!(t.radius >= 0.03);
    }
}
