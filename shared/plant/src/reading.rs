//! What the plant reports: the arm's encoder reading and the part's true state.

/// The arm after one control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmReading {
    /// Time at the end of the tick, s.
    pub time: f64,
    /// θ, joint angle, rad, counter-clockwise from the x axis, unwrapped.
    pub theta: f64,
    /// θ̇, joint speed, rad/s.
    pub theta_dot: f64,
    /// Torque the motor applied during the tick, N·m: the command after saturation and the
    /// torque-constant error, without the joint's friction.
    pub tau_applied: f64,
    /// The command exceeded the drive's torque limit and was clipped.
    pub saturated: bool,
    /// The command was NaN or infinite and was replaced by 0.
    pub invalid_command: bool,
}

/// The part's true pose in the cell frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartPose {
    /// x of the centre of mass, m.
    pub x: f64,
    /// y of the centre of mass, m.
    pub y: f64,
    /// φ, angle of the part's long axis, rad, counter-clockwise, unwrapped; equal to θ while
    /// the part sits on the arm.
    pub phi: f64,
}

/// The part's true velocity in the cell frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartVelocity {
    /// ẋ of the centre of mass, m/s.
    pub x_dot: f64,
    /// ẏ of the centre of mass, m/s.
    pub y_dot: f64,
    /// φ̇, spin, rad/s.
    pub phi_dot: f64,
}

/// The part's true state at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartState {
    /// Time, s.
    pub time: f64,
    /// Pose.
    pub pose: PartPose,
    /// Velocity.
    pub velocity: PartVelocity,
}

impl PartState {
    /// z = (x, y, φ, ẏ) in m, m, rad, m/s: the state the planner's flight model predicts.
    pub fn z(&self) -> [f64; 4] {
        [self.pose.x, self.pose.y, self.pose.phi, self.velocity.y_dot]
    }

    /// Linear interpolation between `a` and `b` at `time`, s.
    pub(crate) fn lerp(a: &PartState, b: &PartState, time: f64) -> PartState {
        let span = b.time - a.time;
        let w = if span > 0.0 {
            ((time - a.time) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mix = |p: f64, q: f64| p + w * (q - p);
        PartState {
            time,
            pose: PartPose {
                x: mix(a.pose.x, b.pose.x),
                y: mix(a.pose.y, b.pose.y),
                phi: mix(a.pose.phi, b.pose.phi),
            },
            velocity: PartVelocity {
                x_dot: mix(a.velocity.x_dot, b.velocity.x_dot),
                y_dot: mix(a.velocity.y_dot, b.velocity.y_dot),
                phi_dot: mix(a.velocity.phi_dot, b.velocity.phi_dot),
            },
        }
    }
}
