//! `[supervise]`: what the launcher does when a process of the cell dies.

use crate::ConfigError;
use serde::{Deserialize, Serialize};

/// The restart policy, as systemd's `Restart=`, `RestartSec=` and `StartLimitBurst=` within
/// `StartLimitIntervalSec=` set it. The simulator stands in for the physical world and is not
/// restarted: its end ends the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SuperviseConfig {
    /// Restart a control process (servo, vision, planner, scheduler, recorder) that died
    /// (true); false: its death stops the cell.
    pub restart: bool,
    /// Wait before a restart, s (0.05).
    pub restart_delay: f64,
    /// Most restarts of one process within `window` (3); one more stops the cell safely.
    pub max_restarts: u32,
    /// s (60).
    pub window: f64,
}

impl Default for SuperviseConfig {
    fn default() -> Self {
        SuperviseConfig {
            restart: true,
            restart_delay: 0.05,
            max_restarts: 3,
            window: 60.0,
        }
    }
}

impl SuperviseConfig {
    pub(crate) fn check(&self) -> Result<(), ConfigError> {
        for (field, v, max) in [
            ("restart_delay", self.restart_delay, 60.0),
            ("window", self.window, 86_400.0),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(ConfigError::Invalid {
                    field: format!("supervise.{field}"),
                    why: format!("{v} s is not in [0, {max}] s"),
                });
            }
        }
        Ok(())
    }

    /// Whether a process that has restarted at the times `restarts` (s, on any clock) may
    /// restart again at `now`: fewer than `max_restarts` within the last `window`.
    pub fn may_restart(&self, restarts: &[f64], now: f64) -> bool {
        let recent = restarts.iter().filter(|&&t| now - t < self.window).count();
        self.restart && recent < self.max_restarts as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restarts_are_limited_within_the_window() {
        let s = SuperviseConfig::default();
        assert!(s.may_restart(&[], 0.0));
        assert!(s.may_restart(&[1.0, 2.0], 3.0));
        assert!(!s.may_restart(&[1.0, 2.0, 3.0], 4.0));
        // The first restart left the window.
        assert!(s.may_restart(&[1.0, 2.0, 3.0], 61.5));
        let off = SuperviseConfig {
            restart: false,
            ..s.clone()
        };
        assert!(!off.may_restart(&[], 0.0));
    }

    #[test]
    fn bad_times_name_their_field() {
        let bad = SuperviseConfig {
            restart_delay: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(bad.check(), Err(ConfigError::Invalid { field, .. }) if field == "supervise.restart_delay"));
        let bad = SuperviseConfig {
            window: -1.0,
            ..Default::default()
        };
        assert!(bad.check().is_err());
    }
}
