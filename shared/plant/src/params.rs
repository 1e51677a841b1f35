//! The plant's physical parameters: what the real cell is, as opposed to what the planner
//! believes it is (`throwcell-model`'s nominal cell).
//!
//! Every struct here deserialises with `#[serde(default, deny_unknown_fields)]`: a missing field
//! takes its default, an unknown one is an error. [`PlantParams::validate`] (in `validate.rs`)
//! names the first bad field.

use crate::camera::CameraParams;
use crate::nest::NestParams;
use crate::pallet::PalletParams;
use crate::solver::SolverParams;
use serde::{Deserialize, Serialize};

/// Everything the plant needs. SI units throughout (m, kg, s, rad, N, N·m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantParams {
    /// The arm, its motor and its joint.
    pub arm: ArmParams,
    /// The part that is thrown.
    pub part: PartParams,
    /// The two stoppers on the arm that hold the part along the arm.
    pub stoppers: StopperParams,
    /// The camera that sees the part in flight.
    pub camera: CameraParams,
    /// Nests fixed in the cell, outside any pallet: the first entries of the flat nest
    /// numbering ([`PlantParams::all_nests`]). A part resting in one leaves it at the next load.
    pub nests: Vec<NestParams>,
    /// Pallets: fixed bodies with nests; their nests follow [`PlantParams::nests`] in the flat
    /// numbering, pallet by pallet. A part resting in a pallet's nest stays there, as a fixed
    /// obstacle, until [`crate::Plant::swap_pallet`].
    pub pallets: Vec<PalletParams>,
    /// Height of the cell's floor (its top surface), m. A part touching it is lost.
    pub floor_y: f64,
    /// Friction coefficient of the floor against the part.
    pub floor_friction: f64,
    /// g, m/s², acting in −y.
    pub gravity: f64,
    /// Time stepping of the simulation.
    pub solver: SolverParams,
    /// Seed of the camera noise. The physics itself is deterministic.
    pub seed: u64,
}

/// The arm: a plate whose top surface passes through the joint axis at the plate's centre
/// (the nominal model's geometry), driven by a motor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmParams {
    /// Length of the plate along the arm, m; the joint is at its middle (reach = length / 2).
    pub length: f64,
    /// Width of the plate across the motion plane (along z), m. Only its mass depends on it.
    pub width: f64,
    /// Thickness of the plate, m; the plate lies below its top surface y = 0 (arm frame).
    pub thickness: f64,
    /// Density of the plate material, kg/m³ (aluminium 2700).
    pub density: f64,
    /// Inertia of motor rotor, gearbox and hub reflected to the joint, kg·m².
    pub motor_inertia: f64,
    /// Relative error of the motor torque constant: applied torque = (1 + error)·command.
    pub torque_constant_error: f64,
    /// Torque limit of the drive, N·m: the command saturates at ±tau_max before the torque
    /// constant error applies.
    pub tau_max: f64,
    /// Viscous joint friction, N·m·s/rad.
    pub viscous_friction: f64,
    /// Friction coefficient of the plate's top surface against the part.
    pub plate_friction: f64,
    /// The drive's watchdog, s: a drive that gets no command for this long brakes the arm to
    /// rest at `watchdog_deceleration` and then applies no torque until commands come again
    /// (a safe stop 1; 0: no watchdog). Until then it holds the last command, as drives do.
    pub watchdog: f64,
    /// Deceleration of the watchdog's stop, rad/s², within `tau_max`.
    pub watchdog_deceleration: f64,
}

/// The part: a uniform planar body lying on its lowest edge on the arm, a `length` × `height`
/// rectangle or the polygon `outline`. Constructors of the cell's kinds are in `kinds.rs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PartParams {
    /// Mass, kg.
    pub mass: f64,
    /// Length along its long axis, m (the axis that lies along the arm); with an `outline`,
    /// its extent along u.
    pub length: f64,
    /// Height across the long axis, m; with an `outline`, its extent along v.
    pub height: f64,
    /// Restitution of every contact of the part (0: no bounce).
    pub restitution: f64,
    /// The part's polygon [u, v], m, in either sense, in any frame with u along the arm and v
    /// away from the plate; empty: the `length` × `height` rectangle.
    pub outline: Vec<[f64; 2]>,
    /// Order of the outline's rotational symmetry (2: it looks the same turned by π);
    /// orientation errors are taken modulo 2π / symmetry.
    pub symmetry: u32,
}

/// The two stoppers: sharp-edged square-section bars on the plate's top surface, one beyond
/// the part's outer end and one before its inner end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StopperParams {
    /// Height above the plate, m.
    pub height: f64,
    /// Width along the arm, m.
    pub width: f64,
    /// Friction coefficient of both stoppers against the part.
    pub friction: f64,
    /// Gap between the part's outer end and the outer stopper, m (0: touching).
    pub outer_clearance: f64,
    /// Gap between the part's inner end and the inner stopper, m.
    pub inner_clearance: f64,
}

impl ArmParams {
    /// Mass of the plate, kg.
    pub fn plate_mass(&self) -> f64 {
        self.density * self.length * self.width * self.thickness
    }

    /// Inertia of the arm about the joint, kg·m²: the plate about its centroid, moved by half
    /// its thickness to the joint axis on its top surface, plus the reflected motor inertia.
    pub fn inertia(&self) -> f64 {
        let m = self.plate_mass();
        let t = self.thickness;
        m * (self.length * self.length + t * t) / 12.0 + m * (0.5 * t) * (0.5 * t) + self.motor_inertia
    }

    /// Distance from the joint to the plate's end, m.
    pub fn reach(&self) -> f64 {
        0.5 * self.length
    }
}

impl Default for PlantParams {
    fn default() -> Self {
        PlantParams {
            arm: ArmParams::default(),
            part: PartParams::default(),
            stoppers: StopperParams::default(),
            camera: CameraParams::default(),
            nests: vec![NestParams::default()],
            pallets: Vec::new(),
            floor_y: -0.40,
            floor_friction: 0.4,
            gravity: 9.81,
            solver: SolverParams::default(),
            seed: 1,
        }
    }
}

impl Default for ArmParams {
    /// A 0.62 × 0.15 × 0.005 m aluminium plate (1.2555 kg, 0.04023 kg·m² about the joint) and
    /// 0.0215 kg·m² of reflected motor inertia: J = 0.06173 kg·m², 2.9 % above the nominal 0.06.
    /// The motor gives 2 % less torque than commanded and the joint has 0.002 N·m·s/rad of
    /// viscous friction, neither of which the nominal model knows. The drive's watchdog stops
    /// the arm at 100 rad/s² after 20 ms without a command.
    fn default() -> Self {
        ArmParams {
            length: 0.62,
            width: 0.15,
            thickness: 0.005,
            density: 2700.0,
            motor_inertia: 0.0215,
            torque_constant_error: -0.02,
            tau_max: 18.0,
            viscous_friction: 0.002,
            plate_friction: 0.4,
            watchdog: 0.02,
            watchdog_deceleration: 100.0,
        }
    }
}

impl Default for PartParams {
    /// The nominal 60 × 30 mm block, 2 % heavier than its nominal 29 g.
    fn default() -> Self {
        PartParams {
            mass: 0.02958,
            length: 0.06,
            height: 0.03,
            restitution: 0.0,
            outline: Vec::new(),
            symmetry: 2,
        }
    }
}

impl Default for StopperParams {
    /// 2 × 2 mm stoppers, μ = 0.4; the outer one touches the part, the inner one leaves 1 mm.
    fn default() -> Self {
        StopperParams {
            height: 0.002,
            width: 0.002,
            friction: 0.4,
            outer_clearance: 0.0,
            inner_clearance: 0.001,
        }
    }
}
