//! The drive: from a torque command to the torque the motor really applies.

/// The motor's torque for one command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MotorOutput {
    /// Torque applied to the arm, N·m (joint friction not included).
    pub torque: f64,
    /// The command exceeded the torque limit.
    pub saturated: bool,
    /// The command was NaN or infinite and was replaced by 0.
    pub invalid: bool,
}

/// A drive with a torque limit and a torque-constant error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Motor {
    /// Torque limit of the command, N·m.
    pub tau_max: f64,
    /// Relative torque-constant error: applied = (1 + error)·command.
    pub torque_constant_error: f64,
}

impl Motor {
    /// The torque for `command`, N·m: a non-finite command counts as 0, the command saturates
    /// at ±tau_max (the drive's current limit) and is then scaled by the torque-constant error.
    pub(crate) fn apply(&self, command: f64) -> MotorOutput {
        let invalid = !command.is_finite();
        let command = if invalid { 0.0 } else { command };
        let limited = command.clamp(-self.tau_max, self.tau_max);
        MotorOutput {
            torque: (1.0 + self.torque_constant_error) * limited,
            saturated: limited != command,
            invalid,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MOTOR: Motor = Motor {
        tau_max: 18.0,
        torque_constant_error: -0.02,
    };

    #[test]
    fn scales_and_saturates() {
        let out = MOTOR.apply(10.0);
        assert!((out.torque - 9.8).abs() < 1e-12 && !out.saturated && !out.invalid);
        let out = MOTOR.apply(-30.0);
        assert!((out.torque + 18.0 * 0.98).abs() < 1e-12 && out.saturated);
    }

    #[test]
    fn non_finite_commands_are_zero() {
        for c in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let out = MOTOR.apply(c);
            assert_eq!(out.torque, 0.0);
            assert!(out.invalid && !out.saturated);
        }
    }
}
