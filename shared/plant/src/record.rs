//! The part's recorded trajectory: its true state at every tick, for looking up the true
//! state at any time.

use crate::reading::PartState;

/// Ticks kept at most (60 s at 1 kHz); later states are not recorded.
const MAX_SAMPLES: usize = 60_000;

/// The part's true states, one per tick, in time order.
#[derive(Debug, Clone, Default)]
pub(crate) struct Trajectory {
    samples: Vec<PartState>,
}

impl Trajectory {
    /// Forgets everything.
    pub(crate) fn clear(&mut self) {
        self.samples.clear();
    }

    /// Appends a state later than every recorded one.
    pub(crate) fn push(&mut self, state: PartState) {
        if self.samples.len() < MAX_SAMPLES {
            self.samples.push(state);
        }
    }

    /// All recorded states.
    pub(crate) fn samples(&self) -> &[PartState] {
        &self.samples
    }

    /// The state at `time`, s, linearly interpolated between the neighbouring ticks; `None`
    /// outside the recorded span or for a non-finite time.
    pub(crate) fn at(&self, time: f64) -> Option<PartState> {
        let first = self.samples.first()?;
        let last = self.samples.last()?;
        if !time.is_finite() || time < first.time || time > last.time {
            return None;
        }
        let k = self.samples.partition_point(|s| s.time <= time);
        if k == 0 {
            return Some(*first);
        }
        if k >= self.samples.len() {
            return Some(PartState { time, ..*last });
        }
        Some(PartState::lerp(&self.samples[k - 1], &self.samples[k], time))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reading::{PartPose, PartVelocity};

    fn state(time: f64, x: f64, phi: f64) -> PartState {
        PartState {
            time,
            pose: PartPose { x, y: 2.0 * x, phi },
            velocity: PartVelocity {
                x_dot: x,
                y_dot: -x,
                phi_dot: 0.0,
            },
        }
    }

    #[test]
    fn interpolates_between_samples_and_refuses_outside() {
        let mut t = Trajectory::default();
        assert!(t.at(0.0).is_none());
        t.push(state(1.0, 0.0, 3.0));
        t.push(state(1.001, 1.0, 3.5));
        let mid = t.at(1.00025).unwrap();
        assert!((mid.pose.x - 0.25).abs() < 1e-9 && (mid.pose.y - 0.5).abs() < 1e-9);
        assert!((mid.pose.phi - 3.125).abs() < 1e-9 && (mid.velocity.y_dot + 0.25).abs() < 1e-9);
        assert_eq!(t.at(1.001).unwrap().pose.x, 1.0);
        assert_eq!(t.at(1.0).unwrap().pose.x, 0.0);
        assert!(t.at(0.999).is_none() && t.at(1.002).is_none() && t.at(f64::NAN).is_none());
        t.clear();
        assert!(t.samples().is_empty());
    }
}
