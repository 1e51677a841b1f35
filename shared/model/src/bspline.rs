//! The uniform cubic B-spline of eq (12).
//!
//! The arm's motion over [0, t_t] is split into n segments of length Δt. With control points
//! θ̂_{−1} … θ̂_{n+1} (n + 3 of them, stored from index 0), segment i ∈ [t_i, t_{i+1}] is
//! θ_i(s) = Σ_{j=i−1}^{i+2} θ̂_j B_j(s), t = t_i + s Δt, 0 ≤ s ≤ 1. At the knots
//! θ(t_i) = (θ̂_{i−1} + 4θ̂_i + θ̂_{i+1})/6, θ̇(t_i) = (θ̂_{i+1} − θ̂_{i−1})/(2Δt),
//! θ̈(t_i) = (θ̂_{i−1} − 2θ̂_i + θ̂_{i+1})/Δt². The curve is C² everywhere.

/// Basis weights at local time s: rows θ, dθ/ds, d²θ/ds², columns the four control points
/// θ̂_{i−1} … θ̂_{i+2} of the segment.
pub fn basis(s: f64) -> [[f64; 4]; 3] {
    let u = 1.0 - s;
    let s2 = s * s;
    let s3 = s2 * s;
    [
        [
            u * u * u / 6.0,
            (3.0 * s3 - 6.0 * s2 + 4.0) / 6.0,
            (-3.0 * s3 + 3.0 * s2 + 3.0 * s + 1.0) / 6.0,
            s3 / 6.0,
        ],
        [
            -u * u / 2.0,
            (3.0 * s2 - 4.0 * s) / 2.0,
            (-3.0 * s2 + 2.0 * s + 1.0) / 2.0,
            s2 / 2.0,
        ],
        [u, 3.0 * s - 2.0, 1.0 - 3.0 * s, s],
    ]
}

/// A point of the trajectory: segment, local time and the weights that give θ, θ̇, θ̈ there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplinePoint {
    /// Segment i; its control points are stored at indices i … i + 3.
    pub segment: usize,
    /// Local time s ∈ [0, 1].
    pub s: f64,
}

impl SplinePoint {
    /// The point at knot i of a spline with `segments` segments.
    pub fn knot(i: usize, segments: usize) -> Self {
        if i >= segments {
            SplinePoint {
                segment: segments - 1,
                s: 1.0,
            }
        } else {
            SplinePoint { segment: i, s: 0.0 }
        }
    }

    /// Time from the start of the motion, s.
    pub fn time(&self, dt: f64) -> f64 {
        (self.segment as f64 + self.s) * dt
    }
}

/// A uniform cubic B-spline over control points (θ̂_{−1} … θ̂_{n+1}) with knot spacing Δt.
#[derive(Debug, Clone, Copy)]
pub struct BSpline<'a> {
    pub control: &'a [f64],
    pub dt: f64,
}

impl<'a> BSpline<'a> {
    /// `control` must hold n + 3 ≥ 4 points.
    pub fn new(control: &'a [f64], dt: f64) -> Self {
        debug_assert!(control.len() >= 4);
        BSpline { control, dt }
    }

    /// Number of segments n.
    pub fn segments(&self) -> usize {
        self.control.len() - 3
    }

    /// t_t = n Δt.
    pub fn duration(&self) -> f64 {
        self.segments() as f64 * self.dt
    }

    /// (θ, θ̇, θ̈) at a point.
    pub fn at(&self, p: SplinePoint) -> (f64, f64, f64) {
        let w = basis(p.s);
        let c = &self.control[p.segment..p.segment + 4];
        let dot = |row: &[f64; 4]| row.iter().zip(c).map(|(a, b)| a * b).sum::<f64>();
        (dot(&w[0]), dot(&w[1]) / self.dt, dot(&w[2]) / (self.dt * self.dt))
    }

    /// (θ, θ̇, θ̈) at time t, clamped to [0, t_t].
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let n = self.segments();
        let tau = (t / self.dt).clamp(0.0, n as f64);
        let segment = (tau.floor() as usize).min(n - 1);
        self.at(SplinePoint {
            segment,
            s: tau - segment as f64,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CONTROL: [f64; 8] = [-0.6, -0.55, -0.6, -0.4, 0.0, 0.3, 0.5, 0.9];

    #[test]
    fn knot_formulas_hold() {
        let sp = BSpline::new(&CONTROL, 0.02);
        for i in 0..=sp.segments() {
            let (th, w, a) = sp.at(SplinePoint::knot(i, sp.segments()));
            let (p, c, n) = (CONTROL[i], CONTROL[i + 1], CONTROL[i + 2]);
            assert!((th - (p + 4.0 * c + n) / 6.0).abs() < 1e-12);
            assert!((w - (n - p) / (2.0 * 0.02)).abs() < 1e-9);
            assert!((a - (p - 2.0 * c + n) / (0.02 * 0.02)).abs() < 1e-6);
        }
    }

    #[test]
    fn is_c2_across_knots() {
        let sp = BSpline::new(&CONTROL, 0.02);
        for i in 1..sp.segments() {
            let left = sp.at(SplinePoint { segment: i - 1, s: 1.0 });
            let right = sp.at(SplinePoint { segment: i, s: 0.0 });
            assert!((left.0 - right.0).abs() < 1e-12);
            assert!((left.1 - right.1).abs() < 1e-9);
            assert!((left.2 - right.2).abs() < 1e-6);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let sp = BSpline::new(&CONTROL, 0.02);
        let h = 1e-6;
        for &t in &[0.013, 0.05, 0.071, 0.099] {
            let (th, w, a) = sp.eval(t);
            let (thp, wp, _) = sp.eval(t + h);
            let (thm, wm, _) = sp.eval(t - h);
            assert!((w - (thp - thm) / (2.0 * h)).abs() < 1e-5 * (1.0 + w.abs()));
            assert!((a - (wp - wm) / (2.0 * h)).abs() < 1e-4 * (1.0 + a.abs()));
            assert!(th.is_finite());
        }
    }

    #[test]
    fn basis_is_a_partition_of_unity() {
        for k in 0..=10 {
            let b = basis(k as f64 / 10.0);
            assert!((b[0].iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(b[1].iter().sum::<f64>().abs() < 1e-12);
            assert!(b[2].iter().sum::<f64>().abs() < 1e-12);
        }
    }
}
