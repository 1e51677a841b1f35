//! Polygons as vertex lists: their signed area, turning them, and whether an outline is a
//! simple polygon (no two of its edges meet except neighbours at their shared vertex). Edge k
//! runs from vertex k to vertex k + 1 (the last back to the first).

/// Twice the signed area of `v` (positive: counter-clockwise), by the shoelace formula.
pub fn signed_area2(v: &[[f64; 2]]) -> f64 {
    (0..v.len())
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % v.len()]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum()
}

/// `v` turned by `phi` (rad, counter-clockwise) about the origin.
pub fn turned(v: &[[f64; 2]], phi: f64) -> Vec<[f64; 2]> {
    let (s, c) = phi.sin_cos();
    v.iter().map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]]).collect()
}

/// Twice the signed area of the triangle abc (positive: counter-clockwise).
pub fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Is `p`, on the line through a and b, between them?
fn on_segment(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> bool {
    p[0] >= a[0].min(b[0]) && p[0] <= a[0].max(b[0]) && p[1] >= a[1].min(b[1]) && p[1] <= a[1].max(b[1])
}

/// Do the closed segments ab and cd share a point?
pub fn segments_intersect(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// The first pair of edges (i, j), i < j, that meet other than as neighbours at their shared
/// vertex — crossing, touching, or neighbours folding back onto each other — or `None` when
/// the outline is a simple polygon. The vertices are taken as finite.
pub fn first_crossing(p: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = p.len();
    for i in 0..n {
        for j in i + 1..n {
            let (a, b, c, d) = (p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]);
            if j == i + 1 || (i == 0 && j == n - 1) {
                // Neighbours share one vertex; they may not fold back onto each other.
                let (shared, x, y) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let dot = (x[0] - shared[0]) * (y[0] - shared[0]) + (x[1] - shared[1]) * (y[1] - shared[1]);
                if orient(shared, x, y) == 0.0 && dot > 0.0 {
                    return Some((i, j));
                }
            } else if segments_intersect(a, b, c, d) {
                return Some((i, j));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_area_has_the_sense_of_the_vertices_and_turning_keeps_it() {
        let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]];
        assert_eq!(signed_area2(&square), 4.0);
        let mut cw = square;
        cw.reverse();
        assert_eq!(signed_area2(&cw), -4.0);
        let t = turned(&square, std::f64::consts::FRAC_PI_2);
        assert!((t[1][0]).abs() < 1e-12 && (t[1][1] - 2.0).abs() < 1e-12);
        assert!((signed_area2(&t) - 4.0).abs() < 1e-12);
    }

    #[test]
    fn a_bow_tie_crosses_and_a_square_does_not() {
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(first_crossing(&bow), Some((0, 2)));
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(first_crossing(&square), None);
        // A spike back along the base folds edge 2 onto edge 1.
        let spike = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 0.0], [0.5, 1.0]];
        assert!(first_crossing(&spike).is_some());
        // A vertex touching a far edge is not simple either.
        let touch = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.0], [0.0, 2.0]];
        assert!(first_crossing(&touch).is_some());
        assert!(segments_intersect([0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 1.0]));
        assert!(!segments_intersect([0.0, 0.0], [1.0, 0.0], [0.0, 0.1], [1.0, 0.1]));
    }
}
