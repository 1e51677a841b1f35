//! Collecting one flight's camera frames and measuring it.

use crate::ballistic::{fit_flight, FitError, FitSettings, FlightFit, Sample};
use crate::pose::pose;

/// The frames of one throw's flight, as poses.
#[derive(Debug, Clone, Default)]
pub struct Flight {
    /// The pose of every frame where the layout could be fitted, with its information.
    samples: Vec<Sample>,
    /// Frames that gave no pose (too few or bad markers).
    rejected: usize,
}

/// What the camera fit measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// z = (x, y, φ, ẏ) at the requested time.
    pub z: [f64; 4],
    pub fit: FlightFit,
}

impl Flight {
    pub fn new() -> Self {
        Flight::default()
    }

    /// Adds a frame seen at `time` (s): marker positions in the world (m) for the marker
    /// `layout` of the part (its frame, m), in the same order; a frame with fewer markers than
    /// the layout holds its first ones.
    pub fn push(&mut self, time: f64, layout: &[[f64; 2]], seen: &[[f64; 2]]) {
        let n = layout.len().min(seen.len());
        match pose(layout, seen) {
            Some(p) if time.is_finite() => self.samples.push(Sample::new(time, p, &layout[..n])),
            _ => self.rejected += 1,
        }
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Frames that gave no pose.
    pub fn rejected(&self) -> usize {
        self.rejected
    }

    /// Fits the flight and reads z at `goal_time` (s).
    pub fn measure(&self, goal_time: f64, settings: &FitSettings) -> Result<Measurement, FitError> {
        let fit = fit_flight(&self.samples, settings)?;
        Ok(Measurement {
            z: fit.z_at(goal_time),
            fit,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measures_a_flight_from_marker_frames() {
        let layout = [[-0.025, 0.0], [0.025, 0.0]];
        let mut f = Flight::new();
        for i in 0..120 {
            let t = 0.2 + i as f64 * 1e-3;
            let s = t - 0.2;
            let (x, y, phi) = (0.26 - 1.04 * s, 0.1 + 2.37 * s - 0.5 * 9.81 * s * s, 0.36 + 9.32 * s);
            let (sn, cs) = phi.sin_cos();
            let seen: Vec<[f64; 2]> = layout
                .iter()
                .map(|p| [x + cs * p[0] - sn * p[1], y + sn * p[0] + cs * p[1]])
                .collect();
            f.push(t, &layout, &seen);
        }
        f.push(0.5, &layout, &[[f64::NAN, 0.0], [0.0, 0.0]]);
        assert_eq!((f.len(), f.rejected()), (120, 1));
        let m = f.measure(0.2 + 0.2419, &FitSettings::default()).unwrap();
        let s = 0.2419;
        assert!((m.z[0] - (0.26 - 1.04 * s)).abs() < 1e-9);
        assert!((m.z[3] - (2.37 - 9.81 * s)).abs() < 1e-9);
    }
}
