//! Generalised least-squares ballistic fit of a sequence of poses, robust to outliers.

use crate::pose::Pose;
use crate::stats::median;
use nalgebra::{Matrix3, Matrix3x6, Matrix6, Vector3, Vector6};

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

/// One frame's pose and how much it tells: the information matrix of (x, y, φ) in units of
/// 1/σ² (σ the camera's noise per marker coordinate), from the marker layout that gave it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time of the frame, s.
    pub time: f64,
    pub pose: Pose,
    /// Σ Jᵀ J over the markers seen, J = ∂(marker position)/∂(x, y, φ).
    pub information: [[f64; 3]; 3],
}

impl Sample {
    /// A frame's pose seen through `layout` (the markers used for it, part frame, m). The
    /// information is that of the rigid-body model m_k = p + R(φ) u_k linearised at the pose:
    /// n I for the position, Σ|u_k|² for φ, and the coupling n·(R ū)⊥ when the layout's
    /// centroid ū is off the part's centre of mass.
    pub fn new(time: f64, pose: Pose, layout: &[[f64; 2]]) -> Sample {
        let n = layout.len() as f64;
        let (s, c) = pose.phi.sin_cos();
        let (mut ux, mut uy, mut uu) = (0.0, 0.0, 0.0);
        for u in layout {
            ux += u[0];
            uy += u[1];
            uu += u[0] * u[0] + u[1] * u[1];
        }
        // ∂m/∂φ = (−(R u)_y, (R u)_x), summed over the markers.
        let (px, py) = (-(s * ux + c * uy), c * ux - s * uy);
        Sample {
            time,
            pose,
            information: [[n, 0.0, px], [0.0, n, py], [px, py, uu]],
        }
    }
}

/// A fitted flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightFit {
    /// Reference time t_c of the fit, s: the mean time of the samples used, weighted by their
    /// information's trace (with equal frames, where the estimates of φ₀ and φ̇ are
    /// uncorrelated).
    pub t_ref: f64,
    /// x₀, y₀, φ₀ at t_c and ẋ₀, ẏ₀, φ̇ (m, rad, m/s, rad/s).
    pub x0: f64,
    pub y0: f64,
    pub phi0: f64,
    pub vx: f64,
    pub vy: f64,
    pub omega: f64,
    pub gravity: f64,
    /// Times of the first and last samples used, s.
    pub first_time: f64,
    pub last_time: f64,
    /// RMS residuals of the samples used: position (m) and φ (rad).
    pub residual_pos: f64,
    pub residual_phi: f64,
    /// The camera's noise per marker coordinate, m, as the weighted residuals show it.
    pub noise_sigma: f64,
    /// Samples used and rejected as outliers.
    pub samples: usize,
    pub outliers: usize,
    /// Inverse of the normal matrix of (x₀, ẋ₀, y₀, ẏ₀, φ₀, φ̇), in units of σ²: the
    /// estimates' covariance is `noise_sigma² · covariance`.
    covariance: [[f64; 6]; 6],
}

impl FlightFit {
    /// z = (x, y, φ, ẏ) at time t (φ unwrapped, continuing the fit).
    pub fn z_at(&self, t: f64) -> [f64; 4] {
        let s = t - self.t_ref;
        [
            self.x0 + self.vx * s,
            self.y0 + self.vy * s - 0.5 * self.gravity * s * s,
            self.phi0 + self.omega * s,
            self.vy - self.gravity * s,
        ]
    }

    /// Standard deviations of z = (x, y, φ, ẏ) at time t from the camera noise alone (m, rad,
    /// m/s): σ_φ(t)² = σ² (C₄₄ + 2 s C₄₅ + s² C₅₅), s = t − t_c, and likewise for the others.
    /// With equal frames, σ_φ at the window's end is 2 σ_φ,frame / √N.
    pub fn sigma_at(&self, t: f64) -> [f64; 4] {
        let s = t - self.t_ref;
        let c = &self.covariance;
        let line = |a: usize| {
            (c[a][a] + 2.0 * s * c[a][a + 1] + s * s * c[a + 1][a + 1])
                .max(0.0)
                .sqrt()
        };
        [
            self.noise_sigma * line(0),
            self.noise_sigma * line(2),
            self.noise_sigma * line(4),
            self.noise_sigma * c[3][3].max(0.0).sqrt(),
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

/// Fits the `samples` of one flight.
pub fn fit_flight(samples: &[Sample], settings: &FitSettings) -> Result<FlightFit, FitError> {
    let mut usable: Vec<Sample> = samples
        .iter()
        .copied()
        .filter(|s| {
            s.time.is_finite()
                && s.pose.x.is_finite()
                && s.pose.y.is_finite()
                && s.pose.phi.is_finite()
                && s.information.iter().flatten().all(|w| w.is_finite())
        })
        .collect();
    if usable.len() < settings.min_samples {
        return Err(FitError::TooFewSamples {
            got: usable.len(),
            need: settings.min_samples,
        });
    }
    // Unwrap φ along the flight.
    let mut last = usable[0].pose.phi;
    for s in &mut usable {
        while s.pose.phi - last > std::f64::consts::PI {
            s.pose.phi -= std::f64::consts::TAU;
        }
        while s.pose.phi - last < -std::f64::consts::PI {
            s.pose.phi += std::f64::consts::TAU;
        }
        last = s.pose.phi;
    }
    let mut keep = vec![true; usable.len()];
    let mut fit = solve(&usable, &keep, settings)?;
    for _ in 0..4 {
        let (rp, rf): (Vec<f64>, Vec<f64>) = usable
            .iter()
            .map(|s| {
                let z = fit.z_at(s.time);
                ((s.pose.x - z[0]).hypot(s.pose.y - z[1]), (s.pose.phi - z[2]).abs())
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
        fit = solve(&usable, &keep, settings)?;
    }
    Ok(fit)
}

/// Generalised least squares (Gauss–Markov) on the kept samples: minimises Σ rᵢᵀ Wᵢ rᵢ over
/// the pose residuals rᵢ of x = x₀ + ẋ₀ s, y = y₀ + ẏ₀ s − ½ g s², φ = φ₀ + φ̇ s (eq 11) with
/// each frame's information Wᵢ, s = t − t_c.
fn solve(samples: &[Sample], keep: &[bool], settings: &FitSettings) -> Result<FlightFit, FitError> {
    let g = settings.gravity;
    let used: Vec<&Sample> = samples.iter().zip(keep).filter(|(_, k)| **k).map(|(s, _)| s).collect();
    if used.len() < settings.min_samples {
        return Err(FitError::TooFewSamples {
            got: used.len(),
            need: settings.min_samples,
        });
    }
    // t_c: the mean time weighted by the trace of the information.
    let (tw, w) = used.iter().fold((0.0, 0.0), |(tw, w), s| {
        let tr = s.information[0][0] + s.information[1][1] + s.information[2][2];
        (tw + tr * s.time, w + tr)
    });
    let t_ref = if w > 0.0 { tw / w } else { used[0].time };
    let mut normal = Matrix6::zeros();
    let mut rhs = Vector6::zeros();
    for s in &used {
        let dt = s.time - t_ref;
        let a = design(dt);
        let info = Matrix3::from_fn(|r, c| s.information[r][c]);
        let obs = Vector3::new(s.pose.x, s.pose.y + 0.5 * g * dt * dt, s.pose.phi);
        let atw = a.transpose() * info;
        normal += atw * a;
        rhs += atw * obs;
    }
    if used.iter().all(|s| s.time == used[0].time) {
        return Err(FitError::NoTimeSpan);
    }
    let Some(covariance) = normal.try_inverse().filter(|c| c.iter().all(|v| v.is_finite())) else {
        return Err(FitError::NoTimeSpan);
    };
    let beta = covariance * rhs;
    let mut fit = FlightFit {
        t_ref,
        x0: beta[0],
        vx: beta[1],
        y0: beta[2],
        vy: beta[3],
        phi0: beta[4],
        omega: beta[5],
        gravity: g,
        first_time: used.iter().map(|s| s.time).fold(f64::INFINITY, f64::min),
        last_time: used.iter().map(|s| s.time).fold(f64::NEG_INFINITY, f64::max),
        residual_pos: 0.0,
        residual_phi: 0.0,
        noise_sigma: 0.0,
        samples: used.len(),
        outliers: samples.len() - used.len(),
        covariance: std::array::from_fn(|r| std::array::from_fn(|c| covariance[(r, c)])),
    };
    let (mut sp, mut sf, mut chi2) = (0.0, 0.0, 0.0);
    for s in &used {
        let z = fit.z_at(s.time);
        let r = Vector3::new(s.pose.x - z[0], s.pose.y - z[1], s.pose.phi - z[2]);
        sp += r[0] * r[0] + r[1] * r[1];
        sf += r[2] * r[2];
        chi2 += (r.transpose() * Matrix3::from_fn(|a, b| s.information[a][b]) * r)[0];
    }
    let n = used.len() as f64;
    fit.residual_pos = (sp / n).sqrt();
    fit.residual_phi = (sf / n).sqrt();
    // A frame's pose has covariance σ² W⁻¹, so E[Σ rᵀ W r] = (3N − 6) σ².
    fit.noise_sigma = (chi2 / (3.0 * n - 6.0).max(1.0)).sqrt();
    Ok(fit)
}

/// The rows of (x, y + ½ g s², φ) in the parameters (x₀, ẋ₀, y₀, ẏ₀, φ₀, φ̇) at s.
fn design(s: f64) -> Matrix3x6<f64> {
    let mut a = Matrix3x6::zeros();
    a[(0, 0)] = 1.0;
    a[(0, 1)] = s;
    a[(1, 2)] = 1.0;
    a[(1, 3)] = s;
    a[(2, 4)] = 1.0;
    a[(2, 5)] = s;
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn flight(t: f64) -> Pose {
        Pose {
            x: 0.25 - 1.0 * t,
            y: 0.1 + 2.4 * t - 0.5 * 9.81 * t * t,
            phi: 0.36 + 9.0 * t,
        }
    }

    const LAYOUT: [[f64; 2]; 2] = [[-0.02, 0.0], [0.02, 0.0]];

    fn sample(t: f64, pose: Pose) -> Sample {
        Sample::new(t, pose, &LAYOUT)
    }

    /// A deterministic ±1 pseudo-noise.
    fn noise(i: usize) -> f64 {
        ((i * 7919 % 1000) as f64 / 500.0) - 1.0
    }

    #[test]
    fn exact_flight_is_recovered() {
        let samples: Vec<Sample> = (0..100)
            .map(|i| sample(0.01 + i as f64 * 1e-3, flight(0.01 + i as f64 * 1e-3)))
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
        let mut samples: Vec<Sample> = (0..150)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let p = flight(t);
                sample(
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
            samples[k].pose.x += 0.05;
            samples[k].pose.phi += 1.0;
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
        let samples: Vec<Sample> = (0..60)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let mut p = flight(t);
                p.phi = (p.phi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
                sample(t, p)
            })
            .collect();
        let fit = fit_flight(&samples, &FitSettings::default()).unwrap();
        assert!((fit.omega - 9.0).abs() < 1e-9);
    }

    #[test]
    fn too_few_or_bad_samples_are_errors() {
        let few: Vec<Sample> = (0..3).map(|i| sample(i as f64, flight(i as f64))).collect();
        assert!(matches!(
            fit_flight(&few, &FitSettings::default()),
            Err(FitError::TooFewSamples { .. })
        ));
        let same: Vec<Sample> = (0..10).map(|_| sample(0.1, flight(0.1))).collect();
        assert_eq!(fit_flight(&same, &FitSettings::default()), Err(FitError::NoTimeSpan));
        let nan: Vec<Sample> = (0..10).map(|i| sample(f64::NAN, flight(i as f64))).collect();
        assert!(fit_flight(&nan, &FitSettings::default()).is_err());
    }
    /// Marker frames of `flight` through `layout` over `n` frames 1 ms apart, each coordinate
    /// off by Gaussian noise of standard deviation `sigma` from `rng`.
    fn filmed(layout: &[[f64; 2]], sigma: f64, n: usize, rng: &mut ChaCha8Rng) -> Vec<Sample> {
        let mut gauss = || {
            // Box–Muller.
            let (u1, u2): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random());
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        };
        (0..n)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let p = flight(t);
                let (s, c) = p.phi.sin_cos();
                let seen: Vec<[f64; 2]> = layout
                    .iter()
                    .map(|u| {
                        [
                            p.x + c * u[0] - s * u[1] + sigma * gauss(),
                            p.y + s * u[0] + c * u[1] + sigma * gauss(),
                        ]
                    })
                    .collect();
                Sample::new(t, crate::pose::pose(layout, &seen).unwrap(), layout)
            })
            .collect()
    }

    fn rng() -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(11)
    }

    #[test]
    fn information_follows_the_layout() {
        let at = |phi: f64| Pose { x: 0.0, y: 0.0, phi };
        let centred = Sample::new(0.0, at(0.7), &[[-0.02, -0.01], [0.02, 0.01]]);
        assert_eq!(centred.information[0], [2.0, 0.0, 0.0]);
        assert!(centred.information[2][..2].iter().all(|w| w.abs() < 1e-15));
        assert!((centred.information[2][2] - 2.0 * 0.0005).abs() < 1e-15);
        // Off the centre of mass, position and φ are coupled: ∂m/∂φ = (R u)⊥.
        let off = Sample::new(0.0, at(0.0), &[[0.01, 0.0], [0.03, 0.0]]);
        assert_eq!(off.information[1][2], 0.04);
        assert_eq!(off.information[0][2], 0.0);
        let turned = Sample::new(0.0, at(std::f64::consts::FRAC_PI_2), &[[0.01, 0.0], [0.03, 0.0]]);
        assert!((turned.information[0][2] + 0.04).abs() < 1e-15 && turned.information[1][2].abs() < 1e-15);
    }

    #[test]
    fn a_layout_off_the_centre_of_mass_is_fitted_exactly() {
        let layout = [[0.01, 0.005], [0.03, 0.0], [0.02, 0.012]];
        let fit = fit_flight(&filmed(&layout, 0.0, 200, &mut rng()), &FitSettings::default()).unwrap();
        let (z, p) = (fit.z_at(0.25), flight(0.25));
        assert!((z[0] - p.x).abs() < 1e-9 && (z[1] - p.y).abs() < 1e-9 && (z[2] - p.phi).abs() < 1e-9);
        assert!(fit.sigma_at(0.25).iter().all(|s| *s < 1e-9), "no noise, no uncertainty");
    }

    #[test]
    fn the_fit_predicts_its_own_uncertainty() {
        // Two markers 40 mm apart: σ_φ,frame = σ/√(8e-4).
        let (layout, n) = ([[-0.02, 0.0], [0.02, 0.0]], 300);
        let fit = fit_flight(&filmed(&layout, 3e-4, n, &mut rng()), &FitSettings::default()).unwrap();
        assert!((fit.noise_sigma - 3e-4).abs() < 0.2e-4, "σ {}", fit.noise_sigma);
        assert!(
            (fit.t_ref - 0.1495).abs() < 1e-12,
            "the reference is the samples' mean time"
        );
        assert_eq!((fit.first_time, fit.last_time), (0.0, 0.299));
        let frame = fit.noise_sigma / 8e-4f64.sqrt();
        let root_n = (n as f64).sqrt();
        // At the window's end: 2 σ_φ,frame/√N; at the centroid half as much.
        let end = fit.sigma_at(fit.last_time)[2];
        assert!((end / (2.0 * frame / root_n) - 1.0).abs() < 0.01, "{end}");
        let mid = fit.sigma_at(fit.t_ref)[2];
        assert!((mid / (frame / root_n) - 1.0).abs() < 1e-9, "{mid}");
    }

    #[test]
    fn frames_with_fewer_markers_weigh_less() {
        // Half the frames see the four corners, half only two markers 10 mm apart with the same
        // noise (σ_φ 9× larger). Weighted by information, the fit is as good as the
        // four-marker frames alone; equal weights would give the poor frames the same say.
        let four = [[-0.029, -0.014], [0.029, -0.014], [0.029, 0.014], [-0.029, 0.014]];
        let two = [[-0.005, 0.0], [0.005, 0.0]];
        let s = FitSettings::default();
        let err = |f: &FlightFit| (f.z_at(0.4)[2] - flight(0.4).phi).powi(2);
        let (mut weighted, mut alone, mut equal) = (0.0, 0.0, 0.0);
        let mut r = rng();
        for _ in 0..40 {
            let (all4, all2) = (filmed(&four, 3e-4, 400, &mut r), filmed(&two, 3e-4, 400, &mut r));
            let mixed: Vec<Sample> = (0..400).map(|i| if i % 2 == 0 { all4[i] } else { all2[i] }).collect();
            let only4: Vec<Sample> = mixed.iter().copied().step_by(2).collect();
            let same: Vec<Sample> = mixed
                .iter()
                .map(|m| Sample {
                    information: all4[0].information,
                    ..*m
                })
                .collect();
            weighted += err(&fit_flight(&mixed, &s).unwrap());
            alone += err(&fit_flight(&only4, &s).unwrap());
            equal += err(&fit_flight(&same, &s).unwrap());
        }
        let (weighted, alone, equal) = (weighted.sqrt(), alone.sqrt(), equal.sqrt());
        assert!(weighted < 1.05 * alone, "{weighted} vs {alone}");
        assert!(equal > 2.5 * weighted, "equal weights {equal} vs {weighted}");
    }
}
