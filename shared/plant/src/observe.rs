//! What can be observed of the plant: the arm's last reading, the camera, the part's true
//! state and the events of the current throw.

use crate::camera::MarkerFrame;
use crate::flight::Separation;
use crate::landing::Landing;
use crate::plant::Plant;
use crate::reading::{ArmReading, PartPose, PartState, PartVelocity};

impl Plant {
    /// The reading of the last tick (or of the last reset).
    pub fn arm(&self) -> ArmReading {
        self.last
    }

    /// How many non-finite torque commands were replaced by 0 so far.
    pub fn invalid_commands(&self) -> u64 {
        self.invalid_commands
    }

    /// Times the drive's watchdog stopped the arm ([`Plant::step_uncommanded`]).
    pub fn watchdog_stops(&self) -> u64 {
        self.watchdog_stops
    }

    /// How many physics steps the last tick took: [`SolverParams::steps_per_tick`](crate::SolverParams)
    /// in ordinary ticks, more while the part leaves the arm (0 before the first tick).
    pub fn last_tick_steps(&self) -> u32 {
        self.last_tick_steps
    }

    /// The camera frame of the last tick: the part's markers, noisy and offset, taken while
    /// the part flies (after it left the arm and before it touches anything).
    pub fn camera(&self) -> Option<MarkerFrame> {
        self.frame.clone()
    }

    /// The camera films parts carrying `markers` (their own frame, m) from now on: for a cell
    /// whose kinds of part carry different markers.
    pub fn set_camera_markers(&mut self, markers: &[[f64; 2]]) -> Result<(), crate::PlantError> {
        self.camera.set_markers(markers)
    }

    /// The part's true state now, if there is a part.
    pub fn part_state(&self) -> Option<PartState> {
        let (body, _) = self.scene.part?;
        let rb = &self.scene.world.bodies[body];
        let c = rb.center_of_mass();
        let v = rb.linvel();
        Some(PartState {
            time: self.time(),
            pose: PartPose {
                x: c.x,
                y: c.y,
                phi: self.phi,
            },
            velocity: PartVelocity {
                x_dot: v.x,
                y_dot: v.y,
                phi_dot: rb.angvel(),
            },
        })
    }

    /// The part's true pose now: centre of mass and angle of its long axis.
    pub fn part_pose(&self) -> Option<PartPose> {
        self.part_state().map(|s| s.pose)
    }

    /// The part's true velocity now.
    pub fn part_velocity(&self) -> Option<PartVelocity> {
        self.part_state().map(|s| s.velocity)
    }

    /// When the part left the arm, s: the end of the last physics step in which the plate or
    /// a stopper pushed on it. Known one tick after that.
    pub fn released_at(&self) -> Option<f64> {
        self.events.as_ref()?.released_at
    }

    /// When the plate and the stoppers last pushed on the part (updated until release).
    pub fn separation(&self) -> Option<Separation> {
        Some(self.events.as_ref()?.separation)
    }

    /// When the part, after release, first touched anything (a nest, the floor, the arm), s.
    pub fn touchdown_at(&self) -> Option<f64> {
        self.events.as_ref()?.touchdown_at
    }

    /// Where the part ended up, once it is at rest or lost.
    pub fn landing(&self) -> Option<Landing> {
        self.events.as_ref()?.landing
    }

    /// The part's true state at `time`, s, interpolated between ticks, from loading until it
    /// landed; φ is unwrapped. `None` outside that span.
    pub fn true_state_at_time(&self, time: f64) -> Option<PartState> {
        self.trajectory.at(time)
    }

    /// The recorded true states, one per tick, from loading until landing.
    pub fn trajectory(&self) -> &[PartState] {
        self.trajectory.samples()
    }
}
