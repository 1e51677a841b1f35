//! Parameters of one cell: the arm, the part it throws, and gravity.

use crate::shape::{PartShape, ShapeError};
use serde::{Deserialize, Serialize};

/// The arm: a plate on a revolute joint through its top surface (Fig. 2). Deserialised with
/// the paper's values ([`Arm::paper`]) for missing fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Arm {
    /// J_R, inertia of the arm and reflected motor about the pivot, kg·m².
    pub inertia: f64,
    /// Mass of the arm, kg (only its gravity torque matters).
    pub mass: f64,
    /// Distance of the arm's centre of mass from the pivot along the arm, m (0 for a centrally mounted plate).
    pub com_offset: f64,
    /// Distance from the pivot to the plate's outer end, m: the part's outer vertex must stay inside it.
    pub reach: f64,
    /// Smallest distance from the pivot of the part's inner vertex, m (a hub or clamp).
    pub hub: f64,
    /// θ_min, θ_max, rad (eq 7).
    pub theta_min: f64,
    pub theta_max: f64,
    /// θ̇_max, rad/s; the speed range is symmetric (eq 8).
    pub theta_dot_max: f64,
    /// τ_max, N·m; the torque range is symmetric (eqs 9–10).
    pub tau_max: f64,
    /// Viscous joint friction, N·m·s/rad (part of h in eq 20).
    pub viscous_friction: f64,
}

/// The part, as the paper's Fig. 2 describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// m, kg.
    pub mass: f64,
    /// J, about the centre of mass, kg·m².
    pub inertia: f64,
    /// d, height of the centre of mass above the arm surface, m.
    pub d: f64,
    /// l_A, centre of mass to the outer vertex A along the arm, m.
    pub l_a: f64,
    /// l_B, centre of mass to the inner vertex B along the arm, m.
    pub l_b: f64,
}

/// One throwing cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub arm: Arm,
    pub part: Part,
    /// g, m/s², acting in −y.
    pub gravity: f64,
}

/// A parameter that no cell can have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellError {
    /// The named parameter is NaN, infinite, or outside its physical range.
    #[error("{name} = {value} is invalid: {why}")]
    Invalid {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
    /// The part's outline is unusable.
    #[error("part shape: {0}")]
    Shape(#[from] ShapeError),
    /// The part does not fit on the arm at any radius.
    #[error("the part ({length:.3} m along the arm) does not fit between hub {hub:.3} m and reach {reach:.3} m")]
    PartDoesNotFit { length: f64, hub: f64, reach: f64 },
}

impl Part {
    /// A uniform part of `mass` kg with the given outline.
    pub fn from_shape(mass: f64, shape: &PartShape) -> Result<Self, CellError> {
        positive("part.mass", mass)?;
        let p = shape.mass_properties(mass)?;
        Ok(Part {
            mass,
            inertia: p.inertia,
            d: p.d,
            l_a: p.l_a,
            l_b: p.l_b,
        })
    }

    /// The paper's wooden block: 29 g, 6 × 3 cm.
    pub fn paper_block() -> Self {
        Part::from_shape(
            0.029,
            &PartShape::Rectangle {
                width: 0.06,
                height: 0.03,
            },
        )
        .expect("the paper's block is a valid part")
    }
}

impl Arm {
    /// The paper's arm: 0.62 m centrally mounted plate, τ_max 18 N·m, θ̇_max 4π rad/s, |θ| < π/2,
    /// with J_R = 0.06 kg·m².
    pub fn paper() -> Self {
        Arm {
            inertia: 0.06,
            mass: 1.2555,
            com_offset: 0.0,
            reach: 0.31,
            hub: 0.0,
            theta_min: -std::f64::consts::FRAC_PI_2,
            theta_max: std::f64::consts::FRAC_PI_2,
            theta_dot_max: 4.0 * std::f64::consts::PI,
            tau_max: 18.0,
            viscous_friction: 0.0,
        }
    }
}

impl Default for Arm {
    fn default() -> Self {
        Arm::paper()
    }
}

impl Cell {
    /// The paper's cell: its arm and its block under g = 9.81 m/s².
    pub fn paper() -> Self {
        Cell {
            arm: Arm::paper(),
            part: Part::paper_block(),
            gravity: 9.81,
        }
    }

    /// Smallest admissible radius r of the part's centre of mass: its inner vertex B on the plate.
    pub fn radius_min(&self) -> f64 {
        self.arm.hub + self.part.l_b
    }

    /// Largest admissible radius r: the outer vertex A still on the plate.
    pub fn radius_max(&self) -> f64 {
        self.arm.reach - self.part.l_a
    }

    /// Checks every parameter; the error names the first bad one.
    pub fn validate(&self) -> Result<(), CellError> {
        let a = &self.arm;
        positive("arm.inertia", a.inertia)?;
        non_negative("arm.mass", a.mass)?;
        finite("arm.com_offset", a.com_offset)?;
        positive("arm.reach", a.reach)?;
        non_negative("arm.hub", a.hub)?;
        finite("arm.theta_min", a.theta_min)?;
        finite("arm.theta_max", a.theta_max)?;
        if a.theta_min >= a.theta_max {
            return Err(CellError::Invalid {
                name: "arm.theta_max",
                value: a.theta_max,
                why: "must exceed arm.theta_min",
            });
        }
        if a.theta_min < -std::f64::consts::FRAC_PI_2 || a.theta_max > std::f64::consts::FRAC_PI_2 {
            return Err(CellError::Invalid {
                name: "arm.theta_max",
                value: a.theta_max.max(-a.theta_min),
                why: "the arm throws into the right half plane: |θ| ≤ π/2",
            });
        }
        positive("arm.theta_dot_max", a.theta_dot_max)?;
        positive("arm.tau_max", a.tau_max)?;
        non_negative("arm.viscous_friction", a.viscous_friction)?;
        let p = &self.part;
        positive("part.mass", p.mass)?;
        positive("part.inertia", p.inertia)?;
        non_negative("part.d", p.d)?;
        positive("part.l_a", p.l_a)?;
        positive("part.l_b", p.l_b)?;
        positive("gravity", self.gravity)?;
        if self.radius_min() >= self.radius_max() {
            return Err(CellError::PartDoesNotFit {
                length: p.l_a + p.l_b,
                hub: a.hub,
                reach: a.reach,
            });
        }
        Ok(())
    }
}

fn finite(name: &'static str, value: f64) -> Result<(), CellError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(CellError::Invalid {
            name,
            value,
            why: "must be a finite number",
        })
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), CellError> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(CellError::Invalid {
            name,
            value,
            why: "must be positive",
        })
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<(), CellError> {
    finite(name, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(CellError::Invalid {
            name,
            value,
            why: "must not be negative",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_cell_is_valid_and_radius_range_is_the_plate() {
        let c = Cell::paper();
        c.validate().unwrap();
        assert!((c.radius_min() - 0.03).abs() < 1e-12);
        assert!((c.radius_max() - 0.28).abs() < 1e-12);
    }

    #[test]
    fn invalid_parameters_are_named() {
        let mut c = Cell::paper();
        c.arm.tau_max = f64::NAN;
        assert!(matches!(
            c.validate(),
            Err(CellError::Invalid {
                name: "arm.tau_max",
                ..
            })
        ));
        let mut c = Cell::paper();
        c.arm.reach = 0.05;
        assert!(matches!(c.validate(), Err(CellError::PartDoesNotFit { .. })));
    }
}
