//! # throwcell-plant — the simulated throwing cell
//!
//! A rigid-body simulation (rapier2d 0.36) of the cell the planner throws with: a one-joint arm
//! rotating in the vertical x–y plane carries a part between two stoppers, accelerates, brakes
//! hard so that the part leaves it, and the part flies into a pallet nest. It is a pure library:
//! time advances only through [`Plant::step`], one control tick at a time, and nothing here
//! reads a clock or does I/O.
//!
//! ## What is modelled
//! - **Arm**: a plate whose top surface passes through the joint axis at its centre, its
//!   centre of mass on the axis, inertia from the plate's dimensions and density plus the
//!   reflected motor inertia. The joint is exact (the arm's translation is locked) and has
//!   viscous friction.
//! - **Drive**: the torque command is held over the tick, saturates at ±τ_max and is scaled by
//!   (1 + torque-constant error). A NaN or infinite command is applied as 0 and flagged in the
//!   [`ArmReading`] (and counted by [`Plant::invalid_commands`]).
//! - **Part**: a uniform planar body on its lowest edge on the plate, its outer end against
//!   the outer stopper; the inner stopper leaves a clearance. By default the 60 × 30 mm block;
//!   [`PartParams::outline`] makes it any simple polygon ([`PartParams::polygon`]), presented
//!   as described or mirrored ([`Presentation`]), a non-convex one a compound of the convex
//!   pieces of an exact partition. Stoppers are sharp-edged square bars. Contacts have
//!   Coulomb friction, no restitution by default, and are stiff: the part sinks about 2 µm
//!   into the plate at rest.
//! - **Release**: the part leaves the arm when neither the plate nor a stopper pushes on it any
//!   more ([`Plant::released_at`], [`Plant::separation`]). On hard braking the plate lets go
//!   within a physics step, but the part slides up the outer stopper for about 9 ms, which
//!   pushes below its centre of mass and cuts its spin: braking at 270 rad/s² from 9.3 rad/s
//!   with r = 0.27 m, the part leaves spinning at 4.1 rad/s.
//! - **Flight and landing**: free flight under gravity into nests fixed in the cell: open
//!   boxes, or pockets that catch a part and seat it at a goal pose ([`NestStyle::Pocket`],
//!   [`NestParams::seated`]). Pallets ([`PalletParams`]) are fixed polygon bodies holding
//!   nests; all nests are numbered flat, the cell's `nests` first, then each pallet's
//!   ([`PlantParams::all_nests`]). A part touching the cell's floor is lost, one coming to
//!   rest is in the nest that contains it or lost ([`Plant::landing`], with its orientation
//!   and position errors from the nest's goal). A part at rest in a pallet's nest stays there
//!   as a fixed obstacle for later flights until [`Plant::swap_pallet`]. The flight's least
//!   clearance to the obstacles other than its target nest is watched from release until the
//!   part enters the target's mouth ([`Plant::clearance`]).
//! - **Two parts at once**: [`Plant::load_part_as`] rebuilds the physics for the part on the
//!   arm, so a part still in the air or settling goes on in a plant of its own
//!   ([`Plant::take_flight`]): the same cell with the arm fixed where it rests, stepped
//!   beside this one, and once at rest in a pallet's nest it is placed here too
//!   ([`Plant::absorb`]). The two parts do not touch each other meanwhile.
//! - **Camera**: once per frame while the part flies (after release, before it touches
//!   anything) it reports the positions of markers on the part with Gaussian noise and a
//!   calibration offset ([`Plant::camera`]). The true state is always available
//!   ([`Plant::part_state`], [`Plant::true_state_at_time`]).
//!
//! ## How it differs from the nominal model, by default
//! The planner's model (`throwcell-model`, `Cell::paper()`) is what the cell is believed to
//! be; [`PlantParams::default`] is what a real cell might be, so that errors of planning and
//! control show up as they would on hardware:
//!
//! | quantity | nominal | plant |
//! |---|---|---|
//! | arm inertia J_R | 0.06 kg·m² | 0.0617 kg·m² (+2.9 %: 0.62 × 0.15 × 0.005 m aluminium plate + 0.0215 kg·m² motor) |
//! | torque | as commanded | 2 % low (torque-constant error) |
//! | joint friction | 0 | 0.002 N·m·s/rad viscous |
//! | part mass | 29 g | 29.58 g (+2 %) |
//! | grasp | ideal: the part follows the arm until N < 0, then flies | 2 mm stoppers, μ = 0.4 on plate and stoppers, 1 mm inner clearance: the part slides up the stopper on release |
//! | sensing | exact state | camera σ 0.3 mm, 1 mm offset in x and y, four markers (the part's corners), 1 kHz |
//!
//! ## Time stepping
//! One tick is 1 ms ([`SolverParams::tick`]), made of 16 physics steps of 62.5 µs with one
//! solver substep each. While the part leaves the arm (from the tick in which braking starts,
//! when the plate may let go of it, until it is released, about 12 to 20 ticks) the steps
//! adapt to what the part does: 3.9 µs (256 a tick) until 0.25 ms after the plate last pushed
//! on it with a tenth of its weight or more, 7.8 µs (128 a tick) until 0.25 ms after the plate
//! last touched it more lightly (an H held up by the stopper's friction rests a corner on the
//! plate with a few per cent of its weight for a millisecond or more; these steps lie on the
//! tick's grid of 7.8 µs, since a step cut short on that contact kicks the part), 31 µs (32 a
//! tick) while it then slides up the outer stopper, each step cut on the way to a stopper's
//! edge so that it covers at most half the part corner's distance to the band within 5 µm of
//! the edge (at the speed the corner closes in), and 0.49 µs (2048 a tick) within that band
//! until the stopper's contact has ended and the corner draws away (then it moves freely).
//! Only the lift-off and the passage of the edge decide the part's spin; the slide between
//! them takes steps 32 times shorter than the 1 ms contact period. In steps of 62.5 µs the part, lifting off and rocking
//! between the plate and the stopper from step to step, would leave the tick of the lift-off
//! with one of two spins about 1.5 mrad/s apart, the choice flipping between neighbouring
//! commands. When the step changes, the contact impulses that start the next step's solve
//! are scaled by the ratio of the steps, so that they carry the contact forces across. The
//! stopper contact ends abruptly when the part's lower outer corner clears the sharp stopper
//! edge, and the last contact step's impulse is of the order of the contact force times the
//! step, so the outcome jumps each time the end of the contact moves by a step: at 62.5 µs
//! throughout, the orientation 0.26 s after release jumps by 0.4° about every 0.05 rad/s of
//! release speed. Refining the steps where the contact ends, and only there, keeps the cost
//! of a throw low. In a plant of its own ([`Plant::take_flight`]) a released part that was
//! still at the end of a tick (as it waits out the time that makes it at rest in a nest)
//! takes 4 steps of 250 µs a tick. Contact points are made from 1 mm apart
//! ([`SolverParams::contact_prediction`]), more than any two bodies close in a step. A
//! non-convex part's convex pieces that are rectangles are boxes, whose contacts parry
//! computes with its box–box routine. Rapier computes in f64 (`rapier2d-f64`): in f32 a step
//! of 1 µs moves the part by little more than the resolution of its position. The stale-contact issue of
//! parry's box–box manifolds is avoided by recomputing every manifold each step, and contact
//! recycling is off.
//!
//! ## Units and frames
//! SI throughout (m, kg, s, rad, N, N·m). The cell frame has x to the right and y up, the
//! joint at the origin, gravity along −y. θ is the arm's angle counter-clockwise from the x
//! axis (θ = 0 level), φ the angle of the part's long axis, both unwrapped (continuous over
//! turns).

mod camera;
mod clearance;
mod conveyor;
mod dispatcher;
mod drive;
mod error;
mod flight;
mod handover;
mod kinds;
mod landing;
mod motor;
mod nest;
mod observe;
mod outline;
mod pallet;
mod params;
mod placed;
mod plant;
mod reading;
mod record;
mod scene;
mod sim_table;
mod solver;
mod validate;

pub use camera::{Camera, CameraParams, MarkerFrame};
pub use conveyor::Conveyor;
pub use drive::{DrivenOutcome, DrivenThrow};
pub use error::PlantError;
pub use flight::Separation;
pub use landing::{Landing, LandingSite, LostReason};
pub use nest::{wrap_symmetric, NestParams, NestStyle, POCKET_TILT};
pub use outline::Presentation;
pub use pallet::PalletParams;
pub use params::{ArmParams, PartParams, PlantParams, StopperParams};
pub use plant::Plant;
pub use reading::{ArmReading, PartPose, PartState, PartVelocity};
pub use solver::SolverParams;
