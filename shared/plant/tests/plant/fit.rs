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
