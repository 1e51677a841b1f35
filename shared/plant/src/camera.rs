//! The camera: noisy, miscalibrated positions of markers on the part while it flies.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// What the camera sees and how badly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraParams {
    /// Standard deviation of the Gaussian noise on each marker coordinate, m.
    pub noise_sigma: f64,
    /// Calibration offset added to every measured x, m.
    pub offset_x: f64,
    /// Calibration offset added to every measured y, m.
    pub offset_y: f64,
    /// Frames per second; at most one frame per control tick.
    pub frame_rate: f64,
    /// Marker positions on the part, m, in the part's frame: origin at its centre of mass,
    /// first axis along its long axis. At least two distinct markers, so that the part's
    /// orientation is observable.
    pub markers: Vec<[f64; 2]>,
}

impl Default for CameraParams {
    /// σ = 0.3 mm, a 1 mm calibration error in x and y, 1 kHz, four markers at the corners of
    /// the 60 × 30 mm part, 1 mm in from its edges.
    fn default() -> Self {
        CameraParams {
            noise_sigma: 0.3e-3,
            offset_x: 1.0e-3,
            offset_y: 1.0e-3,
            frame_rate: 1000.0,
            markers: vec![[-0.029, -0.014], [0.029, -0.014], [0.029, 0.014], [-0.029, 0.014]],
        }
    }
}

/// One camera frame: where the markers appeared, in the cell frame (x right, y up), m.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerFrame {
    /// Time of exposure, s.
    pub time: f64,
    /// Measured marker positions [x, y], m, in the order of [`CameraParams::markers`].
    pub markers: Vec<[f64; 2]>,
}

/// The camera's noise source and frame schedule. The plant runs one while the part flies;
/// it can also film any other motion (a fit's tests film exact free flights with it).
#[derive(Debug, Clone)]
pub struct Camera {
    params: CameraParams,
    rng: ChaCha8Rng,
    spare: Option<f64>,
    next_frame: f64,
}

impl Camera {
    /// A camera with the noise of `params`, seeded by `seed`.
    pub fn new(params: &CameraParams, seed: u64) -> Self {
        Camera {
            params: params.clone(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
            next_frame: f64::NEG_INFINITY,
        }
    }

    /// A second camera of the same kind, on the same frame clock, with noise of its own: its
    /// seed is drawn from this one's noise (a flight handed over keeps the first).
    pub fn fork(&mut self) -> Camera {
        Camera {
            rng: ChaCha8Rng::seed_from_u64(self.rng.next_u64()),
            spare: None,
            ..self.clone()
        }
    }

    /// Films parts carrying `markers` (their own frame, m) from now on: at least two finite
    /// markers 0.1 mm or more apart, else the camera keeps its markers and says why.
    pub fn set_markers(&mut self, markers: &[[f64; 2]]) -> Result<(), crate::PlantError> {
        let params = CameraParams {
            markers: markers.to_vec(),
            ..self.params.clone()
        };
        crate::validate::check_markers(&params)?;
        self.params = params;
        Ok(())
    }

    /// Is a frame due at `time`, s? Advances the schedule when it is. Frames fall on the first
    /// tick at or after each frame time; after a pause the schedule restarts at once.
    pub fn frame_due(&mut self, time: f64) -> bool {
        if time + 1.0e-9 < self.next_frame {
            return false;
        }
        let period = 1.0 / self.params.frame_rate;
        self.next_frame = if time - self.next_frame > period {
            time + period
        } else {
            self.next_frame + period
        };
        true
    }

    /// A frame of the part at (x, y, φ) (m, m, rad) at `time`, s.
    pub fn capture(&mut self, time: f64, x: f64, y: f64, phi: f64) -> MarkerFrame {
        let (s, c) = phi.sin_cos();
        let mut markers = Vec::with_capacity(self.params.markers.len());
        for k in 0..self.params.markers.len() {
            let [u, v] = self.params.markers[k];
            let true_x = x + c * u - s * v;
            let true_y = y + s * u + c * v;
            let nx = self.params.noise_sigma * self.gaussian();
            let ny = self.params.noise_sigma * self.gaussian();
            markers.push([true_x + self.params.offset_x + nx, true_y + self.params.offset_y + ny]);
        }
        MarkerFrame { time, markers }
    }

    /// A standard normal sample (Box–Muller, both values used).
    fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.rng.random::<f64>();
        let u2 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_follow_the_frame_rate_on_ticks() {
        let params = CameraParams {
            frame_rate: 500.0,
            ..CameraParams::default()
        };
        let mut camera = Camera::new(&params, 3);
        let due: Vec<bool> = (1..=6).map(|k| camera.frame_due(f64::from(k) * 1e-3)).collect();
        assert_eq!(due, [true, false, true, false, true, false]);
        // After a pause the schedule restarts at once.
        assert!(camera.frame_due(1.0) && !camera.frame_due(1.001));
    }

    #[test]
    fn noise_is_seeded_and_has_the_configured_spread() {
        let params = CameraParams::default();
        let mut a = Camera::new(&params, 9);
        let mut b = Camera::new(&params, 9);
        assert_eq!(a.capture(0.0, 0.1, 0.2, 0.3), b.capture(0.0, 0.1, 0.2, 0.3));
        let n = 20_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let z = a.gaussian();
            sum += z;
            sum2 += z * z;
        }
        let mean = sum / f64::from(n);
        assert!(mean.abs() < 0.03 && (sum2 / f64::from(n) - 1.0).abs() < 0.05);
        let quiet = CameraParams {
            noise_sigma: 0.0,
            ..CameraParams::default()
        };
        let frame = Camera::new(&quiet, 1).capture(0.5, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
        // Turned by 90°: (u, v) → (−v, u), then offset by 1 mm.
        let expect = [[0.015, -0.028], [0.015, 0.030], [-0.013, 0.030], [-0.013, -0.028]];
        for (m, e) in frame.markers.iter().zip(expect) {
            assert!((m[0] - e[0]).abs() < 1e-12 && (m[1] - e[1]).abs() < 1e-12, "{m:?}");
        }
    }
}
