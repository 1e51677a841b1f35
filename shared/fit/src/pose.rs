//! The part's pose from one camera frame.

/// A planar pose: position of the part's reference point (m) and orientation φ (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub phi: f64,
}

/// The rigid pose that best maps the marker `layout` (part frame, m) onto the `seen` positions
/// (world frame, m), in the least-squares sense (2-D Procrustes). `None` with fewer than two
/// markers, coincident markers, or non-finite input.
pub fn pose(layout: &[[f64; 2]], seen: &[[f64; 2]]) -> Option<Pose> {
    let n = layout.len().min(seen.len());
    if n < 2
        || layout[..n]
            .iter()
            .chain(&seen[..n])
            .any(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return None;
    }
    let mean = |pts: &[[f64; 2]]| {
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
        [sx / n as f64, sy / n as f64]
    };
    let (cl, cs) = (mean(&layout[..n]), mean(&seen[..n]));
    let (mut dot, mut cross) = (0.0, 0.0);
    for (l, s) in layout[..n].iter().zip(&seen[..n]) {
        let (lx, ly) = (l[0] - cl[0], l[1] - cl[1]);
        let (sx, sy) = (s[0] - cs[0], s[1] - cs[1]);
        dot += lx * sx + ly * sy;
        cross += lx * sy - ly * sx;
    }
    if dot.abs() + cross.abs() < 1e-12 {
        return None;
    }
    let phi = cross.atan2(dot);
    let (s, c) = phi.sin_cos();
    // The layout's origin maps to cs − R cl.
    Some(Pose {
        x: cs[0] - (c * cl[0] - s * cl[1]),
        y: cs[1] - (s * cl[0] + c * cl[1]),
        phi,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_rigid_motion() {
        let layout = [[-0.02, 0.0], [0.02, 0.0], [0.0, 0.01]];
        let (x, y, phi) = (0.1, 0.35, 2.5_f64);
        let (s, c) = phi.sin_cos();
        let seen: Vec<[f64; 2]> = layout
            .iter()
            .map(|p| [x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]])
            .collect();
        let p = pose(&layout, &seen).unwrap();
        assert!(
            (p.x - x).abs() < 1e-12 && (p.y - y).abs() < 1e-12 && (p.phi - phi).abs() < 1e-12,
            "{p:?}"
        );
    }

    #[test]
    fn refuses_too_little_or_bad_data() {
        assert!(pose(&[[0.0, 0.0]], &[[1.0, 1.0]]).is_none());
        assert!(pose(&[[0.0, 0.0], [0.01, 0.0]], &[[f64::NAN, 0.0], [0.0, 0.0]]).is_none());
        assert!(pose(&[[0.0, 0.0], [0.0, 0.0]], &[[0.0, 0.0], [0.0, 0.0]]).is_none());
    }
}
