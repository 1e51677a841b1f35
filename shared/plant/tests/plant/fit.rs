//! Least-squares helpers.

/// Fits y = a + b x; returns (a, b, residuals).
pub fn line(x: &[f64], y: &[f64]) -> (f64, f64, Vec<f64>) {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx) * (v - mx)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(u, v)| (u - mx) * (v - my)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let res = x.iter().zip(y).map(|(u, v)| v - a - b * u).collect();
    (a, b, res)
}

/// Standard deviation of residuals of a two-parameter fit.
pub fn residual_std(res: &[f64]) -> f64 {
    let n = res.len() as f64;
    (res.iter().map(|r| r * r).sum::<f64>() / (n - 2.0)).sqrt()
}

/// Largest absolute residual.
pub fn max_abs(res: &[f64]) -> f64 {
    res.iter().fold(0.0, |m, r| m.max(r.abs()))
}

/// Fits y = a + b u + c u² with u = x − mean(x); returns the residuals.
pub fn quadratic(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let u: Vec<f64> = x.iter().map(|v| v - mx).collect();
    let s = |k: i32| u.iter().map(|v| v.powi(k)).sum::<f64>();
    let t = |k: i32| u.iter().zip(y).map(|(v, w)| v.powi(k) * w).sum::<f64>();
    let m = [[n, s(1), s(2)], [s(1), s(2), s(3)], [s(2), s(3), s(4)]];
    let r = [t(0), t(1), t(2)];
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    // Cramer's rule.
    let c: Vec<f64> = (0..3)
        .map(|j| {
            let mut mj = m;
            (0..3).for_each(|i| mj[i][j] = r[i]);
            det(&mj) / d
        })
        .collect();
    u.iter()
        .zip(y)
        .map(|(v, w)| w - c[0] - c[1] * v - c[2] * v * v)
        .collect()
}
