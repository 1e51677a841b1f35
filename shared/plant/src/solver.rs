//! Time stepping: the control tick, the physics steps inside it, and the contact model.

use rapier2d::dynamics::{IntegrationParameters, SpringCoefficients};
use serde::{Deserialize, Serialize};

/// How the plant advances time. One [`crate::Plant::step`] is one control tick of
/// `tick` seconds, made of `steps_per_tick` physics steps of rapier, each solved with
/// `substeps` solver substeps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverParams {
    /// Control period, s: the torque command is held over it.
    pub tick: f64,
    /// Physics steps per tick (1–64).
    pub steps_per_tick: u32,
    /// Physics steps per tick while the part leaves the arm (1–1024): from the tick in which
    /// the plate may let go of it (the braking torque would have to pull it onto the plate),
    /// or else the first tick after the plate stopped pushing on it, until it is released.
    /// The outer stopper's push ends abruptly when the part's lower outer corner clears the
    /// stopper's edge, and the last contact step still applies the whole contact force for the
    /// whole step, so the part's spin jumps each time that end moves by a step; the jumps
    /// shrink in proportion to the step.
    pub release_steps_per_tick: u32,
    /// Physics steps per tick while a corner of the part is within `edge_band` of a
    /// stopper's top corner as it leaves the arm, closing in on it or pushed by a stopper in the
    /// last step (a multiple of `release_steps_per_tick`, at most 16384): the steps are refined
    /// where the contact ends, and only there; a corner drawing away after the contact ended
    /// moves freely, in the steps it would take outside the band.
    pub edge_steps_per_tick: u32,
    /// Distance between a corner of the part and a stopper's top corner under which the
    /// finest steps are taken, m.
    pub edge_band: f64,
    /// Physics steps per tick while the part leaves the arm but neither lifts off the plate
    /// nor passes a stopper's edge (1 to `release_steps_per_tick`): it slides up the outer
    /// stopper. The steps of `release_steps_per_tick` are taken until `liftoff_time` after the
    /// plate last pushed on the part; approaching a stopper's edge, each step is cut so that
    /// the part's corner, at the speed it closes in, covers at most half its distance to the
    /// `edge_band`.
    pub slide_steps_per_tick: u32,
    /// How long after the plate's last firm push on the part the steps of
    /// `release_steps_per_tick` go on, s: the part lifts off the plate, and may touch it again,
    /// meanwhile.
    pub liftoff_time: f64,
    /// The least push of the plate that counts as firm for `liftoff_time`, a fraction of the
    /// part's weight (0 to 1). A part held up by the stopper's friction (an H) may rest a
    /// corner on the plate for a millisecond or more after it lifted off, pushing with a few
    /// per cent of its weight and fading smoothly; those steps are `touch_steps_per_tick`'s.
    pub liftoff_push: f64,
    /// Physics steps per tick while the part leaves the arm and the plate, after its last firm
    /// push, still touched it within `liftoff_time` (1 to `release_steps_per_tick`), on the
    /// tick's grid of these steps.
    pub touch_steps_per_tick: u32,
    /// Physics steps per tick in a plant of its own ([`crate::Plant::take_flight`]: the arm
    /// fixed) once its part, released, has been still at the end of a tick (1 to
    /// `steps_per_tick`): a part resting in a nest, its contacts steady, while it waits out the
    /// time that makes it at rest.
    pub rest_steps_per_tick: u32,
    /// Solver substeps per physics step (1–64).
    pub substeps: u32,
    /// Natural frequency of the contact constraint's error correction, Hz. Higher is stiffer:
    /// the part sinks less into the plate and the stoppers.
    pub contact_frequency: f64,
    /// Damping ratio of the contact constraint's error correction.
    pub contact_damping_ratio: f64,
    /// Penetration that contacts tolerate without correcting it, m.
    pub allowed_penetration: f64,
    /// Distance within which two shapes get contact points before they touch, m: at least
    /// what they may close in one physics step (a part at 5 m/s covers 0.3 mm in a 62.5 µs
    /// step). rapier's default, 2 cm, is meant for 60 Hz steps; contacts farther apart carry
    /// no impulse but cost the narrow phase and the solver every step.
    pub contact_prediction: f64,
}

impl Default for SolverParams {
    /// A 1 ms tick of 16 physics steps (62.5 µs); while the part leaves the arm, of 256
    /// (3.9 µs) until 0.25 ms after the plate's last push of a tenth of the part's weight or
    /// more, of 128 (7.8 µs) until 0.25 ms after its last lighter touch, of 32 (31 µs) as it
    /// slides up the stopper, and of 2048 (0.49 µs) while its corner passes within 5 µm of a
    /// stopper's edge and the contact there may still end; 4 (250 µs) in a plant of its own
    /// whose part rests; one substep each, stiff contacts, and contact points from 1 mm apart.
    fn default() -> Self {
        SolverParams {
            tick: 1.0e-3,
            steps_per_tick: 16,
            release_steps_per_tick: 256,
            edge_steps_per_tick: 2048,
            edge_band: 5.0e-6,
            slide_steps_per_tick: 32,
            liftoff_time: 2.5e-4,
            liftoff_push: 0.1,
            touch_steps_per_tick: 128,
            rest_steps_per_tick: 4,
            substeps: 1,
            contact_frequency: 1000.0,
            contact_damping_ratio: 1.0,
            allowed_penetration: 1.0e-5,
            contact_prediction: 1.0e-3,
        }
    }
}

impl SolverParams {
    /// Length of one physics step, s.
    pub fn physics_dt(&self) -> f64 {
        self.tick / f64::from(self.steps_per_tick.max(1))
    }

    /// Length of one physics step while the part leaves the arm, s.
    pub fn release_physics_dt(&self) -> f64 {
        self.tick / f64::from(self.release_steps_per_tick.max(1))
    }

    /// rapier's integration parameters for these settings. Contact recycling is off: reusing
    /// contacts across steps lets the part sink into the 2 mm stoppers.
    pub(crate) fn integration_parameters(&self) -> IntegrationParameters {
        let spring = SpringCoefficients::new(self.contact_frequency, self.contact_damping_ratio);
        IntegrationParameters {
            dt: self.physics_dt(),
            contact_softness: spring,
            static_contact_softness: spring,
            num_solver_iterations: self.substeps.max(1) as usize,
            normalized_allowed_linear_error: self.allowed_penetration,
            normalized_prediction_distance: self.contact_prediction,
            contact_recycling: false,
            ..IntegrationParameters::default()
        }
    }
}
