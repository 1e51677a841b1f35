//! Least-squares ballistic fit of a sequence of poses, robust to outliers.

use crate::pose::Pose;
use crate::stats::median;
use nalgebra::{Matrix2, Vector2};

/// Settings of the fit, with their defaults (the `[vision]` section of the cell configuration).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitSettings {
    /// g, m/s² (9.81).
    pub gravity: f64,
    /// Samples beyond this many robust standard deviations are outliers (4).
    pub outlier_sigmas: f64,
    /// Floor of the robust standard deviation of position, m (1e-4), and of φ, rad (1e-3),
    /// so that a perfect fit does not call every tiny deviation an outlier.
    pub min_sigma_pos: f64,
    pub min_sigma_phi: f64,
    /// Fewest samples to fit (5).
    pub min_samples: usize,
}

impl Default for FitSettings {
    fn default() -> Self {
        FitSettings {
            gravity: 9.81,
            outlier_sigmas: 4.0,
            min_sigma_pos: 1e-4,
            min_sigma_phi: 1e-3,
            min_samples: 5,
        }
    }
}

/// A fitted flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightFit {
    /// Reference time t₀ of the fit, s (the first sample's).
    pub t0: f64,
    /// x₀, y₀, φ₀ at t₀ and ẋ₀, ẏ₀, φ̇ (m, rad, m/s, rad/s).
    pub x0: f64,
    pub y0: f64,
    pub phi0: f64,
    pub vx: f64,
    pub vy: f64,
    pub omega: f64,
    pub gravity: f64,
    /// RMS residuals of the samples used: position (m) and φ (rad).
    pub residual_pos: f64,
    pub residual_phi: f64,
    /// Samples used and rejected as outliers.
    pub samples: usize,
    pub outliers: usize,
}

impl FlightFit {
    /// z = (x, y, φ, ẏ) at time t (φ unwrapped, continuing the fit).
    pub fn z_at(&self, t: f64) -> [f64; 4] {
        let s = t - self.t0;
        [
            self.x0 + self.vx * s,
            self.y0 + self.vy * s - 0.5 * self.gravity * s * s,
            self.phi0 + self.omega * s,
            self.vy - self.gravity * s,
        ]
    }
}

/// Why no fit could be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("{got} usable samples, the fit needs at least {need}")]
    TooFewSamples { got: usize, need: usize },
    #[error("the samples span no time")]
    NoTimeSpan,
}

/// Fits `samples` (time s, pose) of one flight.
pub fn fit_flight(samples: &[(f64, Pose)], settings: &FitSettings) -> Result<FlightFit, FitError> {
    let usable: Vec<(f64, Pose)> = samples
        .iter()
        .copied()
        .filter(|(t, p)| t.is_finite() && p.x.is_finite() && p.y.is_finite() && p.phi.is_finite())
        .collect();
    if usable.len() < settings.min_samples {
        return Err(FitError::TooFewSamples {
            got: usable.len(),
            need: settings.min_samples,
        });
    }
    let t0 = usable[0].0;
    // Unwrap φ along the flight.
    let mut phis = Vec::with_capacity(usable.len());
    let mut last = usable[0].1.phi;
    for (_, p) in &usable {
        let mut phi = p.phi;
        while phi - last > std::f64::consts::PI {
            phi -= std::f64::consts::TAU;
        }
        while phi - last < -std::f64::consts::PI {
            phi += std::f64::consts::TAU;
        }
        phis.push(phi);
        last = phi;
    }
    let mut keep = vec![true; usable.len()];
    let mut fit = solve(&usable, &phis, &keep, t0, settings)?;
    for _ in 0..4 {
        let (rp, rf): (Vec<f64>, Vec<f64>) = usable
            .iter()
            .zip(&phis)
            .map(|((t, p), phi)| {
                let z = fit.z_at(*t);
                ((p.x - z[0]).hypot(p.y - z[1]), (phi - z[2]).abs())
            })
            .unzip();
        let sp = (1.4826 * median(&rp).unwrap_or(0.0)).max(settings.min_sigma_pos);
        let sf = (1.4826 * median(&rf).unwrap_or(0.0)).max(settings.min_sigma_phi);
        let next: Vec<bool> = rp
            .iter()
            .zip(&rf)
            .map(|(a, b)| *a <= settings.outlier_sigmas * sp && *b <= settings.outlier_sigmas * sf)
            .collect();
        if next == keep {
            break;
        }
        keep = next;
        fit = solve(&usable, &phis, &keep, t0, settings)?;
    }
    Ok(fit)
}

/// Least squares on the kept samples: each of x, y + ½ g s², φ is a line a + b s.
fn solve(
    samples: &[(f64, Pose)],
    phis: &[f64],
    keep: &[bool],
    t0: f64,
    settings: &FitSettings,
) -> Result<FlightFit, FitError> {
    let g = settings.gravity;
    let used: Vec<usize> = (0..samples.len()).filter(|&i| keep[i]).collect();
    if used.len() < settings.min_samples {
        return Err(FitError::TooFewSamples {
            got: used.len(),
            need: settings.min_samples,
        });
    }
    let mut ata = Matrix2::zeros();
    let (mut bx, mut by, mut bf) = (Vector2::zeros(), Vector2::zeros(), Vector2::zeros());
    for &i in &used {
        let (t, p) = samples[i];
        let s = t - t0;
        let row = Vector2::new(1.0, s);
        ata += row * row.transpose();
        bx += row * p.x;
        by += row * (p.y + 0.5 * g * s * s);
        bf += row * phis[i];
    }
    let lu = ata.lu();
    let (Some(cx), Some(cy), Some(cf)) = (lu.solve(&bx), lu.solve(&by), lu.solve(&bf)) else {
        return Err(FitError::NoTimeSpan);
    };
    let mut fit = FlightFit {
        t0,
        x0: cx[0],
        vx: cx[1],
        y0: cy[0],
        vy: cy[1],
        phi0: cf[0],
        omega: cf[1],
        gravity: g,
        residual_pos: 0.0,
        residual_phi: 0.0,
        samples: used.len(),
        outliers: samples.len() - used.len(),
    };
    let (mut sp, mut sf) = (0.0, 0.0);
    for &i in &used {
        let z = fit.z_at(samples[i].0);
        sp += (samples[i].1.x - z[0]).powi(2) + (samples[i].1.y - z[1]).powi(2);
        sf += (phis[i] - z[2]).powi(2);
    }
    fit.residual_pos = (sp / used.len() as f64).sqrt();
    fit.residual_phi = (sf / used.len() as f64).sqrt();
    Ok(fit)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flight(t: f64) -> Pose {
        Pose {
            x: 0.25 - 1.0 * t,
            y: 0.1 + 2.4 * t - 0.5 * 9.81 * t * t,
            phi: 0.36 + 9.0 * t,
        }
    }

    /// A deterministic ±1 pseudo-noise.
    fn noise(i: usize) -> f64 {
        ((i * 7919 % 1000) as f64 / 500.0) - 1.0
    }

    #[test]
    fn exact_flight_is_recovered() {
        let samples: Vec<(f64, Pose)> = (0..100)
            .map(|i| (0.01 + i as f64 * 1e-3, flight(0.01 + i as f64 * 1e-3)))
            .collect();
        let fit = fit_flight(&samples, &FitSettings::default()).unwrap();
        let z = fit.z_at(0.24);
        let p = flight(0.24);
        assert!((z[0] - p.x).abs() < 1e-9 && (z[1] - p.y).abs() < 1e-9 && (z[2] - p.phi).abs() < 1e-9);
        assert!((z[3] - (2.4 - 9.81 * 0.24)).abs() < 1e-9);
        assert_eq!(fit.outliers, 0);
    }

    #[test]
    fn noise_averages_out_and_outliers_are_rejected() {
        let mut samples: Vec<(f64, Pose)> = (0..150)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let p = flight(t);
                (
                    t,
                    Pose {
                        x: p.x + 3e-4 * noise(i),
                        y: p.y + 3e-4 * noise(i + 31),
                        phi: p.phi + 5e-3 * noise(i + 77),
                    },
                )
            })
            .collect();
        // Three wild frames (a marker mistaken for another).
        for &k in &[20, 70, 120] {
            samples[k].1.x += 0.05;
            samples[k].1.phi += 1.0;
        }
        let fit = fit_flight(&samples, &FitSettings::default()).unwrap();
        assert_eq!(fit.outliers, 3, "{fit:?}");
        let z = fit.z_at(0.2);
        let p = flight(0.2);
        assert!((z[0] - p.x).abs() < 2e-4 && (z[1] - p.y).abs() < 2e-4, "{z:?} vs {p:?}");
        assert!((z[2] - p.phi).abs() < 0.003);
    }

    #[test]
    fn phi_wrapping_is_undone() {
        let samples: Vec<(f64, Pose)> = (0..60)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let mut p = flight(t);
                p.phi = (p.phi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
                (t, p)
            })
            .collect();
        let fit = fit_flight(&samples, &FitSettings::default()).unwrap();
        assert!((fit.omega - 9.0).abs() < 1e-9);
    }

    #[test]
    fn too_few_or_bad_samples_are_errors() {
        let few: Vec<(f64, Pose)> = (0..3).map(|i| (i as f64, flight(i as f64))).collect();
        assert!(matches!(
            fit_flight(&few, &FitSettings::default()),
            Err(FitError::TooFewSamples { .. })
        ));
        let same: Vec<(f64, Pose)> = (0..10).map(|_| (0.1, flight(0.1))).collect();
        assert_eq!(fit_flight(&same, &FitSettings::default()), Err(FitError::NoTimeSpan));
        let nan: Vec<(f64, Pose)> = (0..10).map(|i| (f64::NAN, flight(i as f64))).collect();
        assert!(fit_flight(&nan, &FitSettings::default()).is_err());
    }
}
