//! `arm/state` (simulator → servo) and `arm/command` (servo → simulator): the lock-step pair.

use iceoryx2::prelude::*;

use super::wire::wire_enum;
use super::{topic, wire_struct, Header};
use crate::topic::{check_at_most, check_finite};
use crate::{Delivery, SampleError};

wire_struct! {
    /// The joint's state at one servo tick. Topic `arm/state`, may drop old samples.
    #[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::ArmState")]
    pub struct ArmState {
        pub header: Header,
        /// Servo tick the state belongs to (the command for this tick answers it).
        pub tick: u64,
        /// Joint angle θ, rad.
        pub theta: f64,
        /// Joint velocity θ̇, rad/s.
        pub theta_dot: f64,
        /// Torque acting on the joint during the last tick, N·m.
        pub tau_applied: f64,
    }
}

const _: () = assert!(size_of::<ArmState>() == 56);
topic!(ArmState, "arm/state", Delivery::LatestWins);

impl ArmState {
    fn check(&self) -> Result<(), SampleError> {
        check_finite("arm/state", "theta", &[self.theta])?;
        check_finite("arm/state", "theta_dot", &[self.theta_dot])?;
        check_finite("arm/state", "tau_applied", &[self.tau_applied])
    }
}

wire_enum! {
    /// What the servo does with the arm.
    pub enum ArmMode: u32 {
        /// At rest, holding an angle: home, a plan's start θ_0, or where a safe stop ended.
        Hold = 0,
        /// Tracking the planned trajectory up to release.
        Tracking = 1,
        /// Braking at the plan's deceleration after release.
        Braking = 2,
        /// The quickest move within the servo's limits: home after a throw, or to the next
        /// plan's start θ_0.
        Returning = 3,
        /// Braking to rest at the servo's stop deceleration after bad or stale input; then it holds
        /// where the arm stopped.
        SafeStop = 4,
    }
}

wire_struct! {
    /// The torque to apply during one servo tick. Topic `arm/command`, may drop old samples.
    #[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize)]
    #[type_name("throwcell::ArmCommand")]
    pub struct ArmCommand {
        pub header: Header,
        /// The tick of the [`ArmState`] this command answers.
        pub tick: u64,
        /// Commanded joint torque, N·m.
        pub tau: f64,
        /// [`ArmMode`] code: 0 hold, 1 tracking, 2 braking, 3 returning, 4 safe stop.
        #[code(ArmMode)]
        pub mode: u32,
        pub _pad: u32,
        /// In real time, the host's monotonic clock when the servo sent the command, ns (0 in
        /// lock-step, whose samples do not depend on the wall clock): the loop's statistics time a
        /// late answer by it, never a decision.
        pub sent_mono_ns: u64,
    }
}

const _: () = assert!(size_of::<ArmCommand>() == 56);
topic!(ArmCommand, "arm/command", Delivery::LatestWins);

impl ArmCommand {
    /// The command's mode, `None` when the code is unknown.
    pub const fn mode(&self) -> Option<ArmMode> {
        ArmMode::from_code(self.mode)
    }

    fn check(&self) -> Result<(), SampleError> {
        check_finite("arm/command", "tau", &[self.tau])?;
        check_at_most("arm/command", "mode", self.mode, ArmMode::MAX, ArmMode::RANGE)
    }
}
