//! # throwcell-config — the cell configuration
//!
//! One TOML file describes a cell: its arm, its part, gravity and how the planner works. Every
//! field has a documented default (the paper's cell, see `ops/cell.toml`), unknown fields are
//! errors, and [`CellConfig::validate`] names the first field that no cell can have.
//! Parsing takes a string; reading the file is the caller's business.

use serde::{Deserialize, Serialize};
use throwcell_model::{Arm, Cell, CellError, FlightModel, IdealFlight, Part, PartShape};
use throwcell_plan::{Objective, PlanError, Planner, PlannerSettings};

/// Why a configuration is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// Not valid TOML, a field of the wrong type, or an unknown field; the message names it.
    #[error("{0}")]
    Parse(String),
    /// A field with a value no cell can have.
    #[error("{field}: {why}")]
    Invalid { field: String, why: String },
}

/// The whole cell configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CellConfig {
    /// g, m/s² (default 9.81).
    pub gravity: f64,
    pub arm: ArmConfig,
    pub part: PartConfig,
    pub planner: PlannerConfig,
}

/// `[arm]`: see [`Arm`]; defaults are the paper's arm with J_R = 0.06 kg·m².
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmConfig {
    /// J_R, kg·m² (0.06).
    pub inertia: f64,
    /// kg (1.2555).
    pub mass: f64,
    /// Centre of mass from the pivot along the arm, m (0: centrally mounted).
    pub com_offset: f64,
    /// Pivot to the plate's outer end, m (0.31).
    pub reach: f64,
    /// Least distance of the part's inner vertex from the pivot, m (0).
    pub hub: f64,
    /// rad (−π/2, π/2).
    pub theta_min: f64,
    pub theta_max: f64,
    /// rad/s (4π).
    pub theta_dot_max: f64,
    /// N·m (18).
    pub tau_max: f64,
    /// N·m·s/rad (0).
    pub viscous_friction: f64,
}

/// `[part]`: a uniform part of `mass` kg with outline `shape`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PartConfig {
    /// kg (0.029).
    pub mass: f64,
    /// `{ kind = "rectangle", width, height }` or `{ kind = "polygon", vertices = [[u, v], …] }`,
    /// m (the paper's 0.06 × 0.03 block).
    pub shape: PartShape,
}

/// Which model predicts the flight from release to the goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightModelKind {
    /// Instantaneous release and ballistic flight (eq 11).
    Ideal,
}

/// `[planner]`: see [`PlannerSettings`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerConfig {
    /// n (10).
    pub segments: usize,
    /// s (0.02).
    pub dt_max: f64,
    /// s (0.002).
    pub dt_min: f64,
    /// W for (ΔN, ΔM_A, ΔM_B, Δθ, Δθ̇, Δτ), SI units ([1, 1, 1, 1, 1, 1]).
    pub weights: [f64; 6],
    /// "paper_quadratic" (½dᵀWd, default) or "max_min_normalized".
    pub objective: ObjectiveConfig,
    /// Random initial guesses (32).
    pub starts: usize,
    /// Seed of the guesses (0).
    pub seed: u64,
    /// Threads, 0 for all cores (0); the answer does not depend on it.
    pub threads: usize,
    /// Extra constraint points per segment (0, the paper's knots only).
    pub intermediate_points: usize,
    /// Samples per segment of the dense check (40).
    pub dense_samples: usize,
    /// Arm deceleration after release, rad/s² (250).
    pub braking_deceleration: f64,
    /// "ideal" (default).
    pub flight_model: FlightModelKind,
}

/// The objective, as spelled in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveConfig {
    PaperQuadratic,
    MaxMinNormalized,
}

impl Default for CellConfig {
    fn default() -> Self {
        CellConfig {
            gravity: 9.81,
            arm: ArmConfig::default(),
            part: PartConfig::default(),
            planner: PlannerConfig::default(),
        }
    }
}

impl Default for ArmConfig {
    fn default() -> Self {
        let a = Arm::paper();
        ArmConfig {
            inertia: a.inertia,
            mass: a.mass,
            com_offset: a.com_offset,
            reach: a.reach,
            hub: a.hub,
            theta_min: a.theta_min,
            theta_max: a.theta_max,
            theta_dot_max: a.theta_dot_max,
            tau_max: a.tau_max,
            viscous_friction: a.viscous_friction,
        }
    }
}

impl Default for PartConfig {
    fn default() -> Self {
        PartConfig {
            mass: 0.029,
            shape: PartShape::Rectangle {
                width: 0.06,
                height: 0.03,
            },
        }
    }
}

impl Default for PlannerConfig {
    fn default() -> Self {
        let s = PlannerSettings::default();
        PlannerConfig {
            segments: s.segments,
            dt_max: s.dt_max,
            dt_min: s.dt_min,
            weights: s.weights,
            objective: ObjectiveConfig::PaperQuadratic,
            starts: s.starts,
            seed: s.seed,
            threads: s.threads,
            intermediate_points: s.intermediate_points,
            dense_samples: s.dense_samples,
            braking_deceleration: s.braking_deceleration,
            flight_model: FlightModelKind::Ideal,
        }
    }
}

impl CellConfig {
    /// Parses and validates a TOML document.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let config: CellConfig = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// The cell these parameters describe.
    pub fn cell(&self) -> Result<Cell, ConfigError> {
        let a = &self.arm;
        let arm = Arm {
            inertia: a.inertia,
            mass: a.mass,
            com_offset: a.com_offset,
            reach: a.reach,
            hub: a.hub,
            theta_min: a.theta_min,
            theta_max: a.theta_max,
            theta_dot_max: a.theta_dot_max,
            tau_max: a.tau_max,
            viscous_friction: a.viscous_friction,
        };
        let part = Part::from_shape(self.part.mass, &self.part.shape).map_err(cell_error)?;
        let cell = Cell {
            arm,
            part,
            gravity: self.gravity,
        };
        cell.validate().map_err(cell_error)?;
        Ok(cell)
    }

    /// The planner settings of `[planner]`.
    pub fn planner_settings(&self) -> PlannerSettings {
        let p = &self.planner;
        PlannerSettings {
            segments: p.segments,
            dt_max: p.dt_max,
            dt_min: p.dt_min,
            weights: p.weights,
            objective: match p.objective {
                ObjectiveConfig::PaperQuadratic => Objective::PaperQuadratic,
                ObjectiveConfig::MaxMinNormalized => Objective::MaxMinNormalized,
            },
            starts: p.starts,
            seed: p.seed,
            threads: p.threads,
            intermediate_points: p.intermediate_points,
            dense_samples: p.dense_samples,
            braking_deceleration: p.braking_deceleration,
            ..PlannerSettings::default()
        }
    }

    /// The configured flight model for `cell`.
    pub fn flight_model(&self, cell: &Cell) -> Box<dyn FlightModel> {
        match self.planner.flight_model {
            FlightModelKind::Ideal => Box::new(IdealFlight::new(cell)),
        }
    }

    /// Checks every field: the cell's parameters and the planner's settings.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let cell = self.cell()?;
        let model = self.flight_model(&cell);
        Planner::new(&cell, model.as_ref(), self.planner_settings()).map_err(|e| match e {
            PlanError::Settings { field, why } => ConfigError::Invalid {
                field: format!("planner.{field}"),
                why,
            },
            PlanError::BrakingTorque { .. } => ConfigError::Invalid {
                field: "planner.braking_deceleration".into(),
                why: e.to_string(),
            },
            PlanError::Cell(c) => cell_error(c),
            other => ConfigError::Invalid {
                field: "planner".into(),
                why: other.to_string(),
            },
        })?;
        Ok(())
    }
}

fn cell_error(e: CellError) -> ConfigError {
    match e {
        CellError::Invalid { name, value, why } => ConfigError::Invalid {
            field: name.to_string(),
            why: format!("{value} {why}"),
        },
        CellError::Shape(s) => ConfigError::Invalid {
            field: "part.shape".into(),
            why: s.to_string(),
        },
        CellError::PartDoesNotFit { .. } => ConfigError::Invalid {
            field: "part.shape".into(),
            why: e.to_string(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_cell_file_is_the_default() {
        let text = include_str!("../../../ops/cell.toml");
        assert_eq!(CellConfig::from_toml_str(text).unwrap(), CellConfig::default());
    }

    #[test]
    fn empty_file_is_the_paper_cell() {
        let c = CellConfig::from_toml_str("").unwrap();
        assert_eq!(c.cell().unwrap(), Cell::paper());
    }

    #[test]
    fn unknown_field_is_named() {
        let e = CellConfig::from_toml_str("[arm]\ninertai = 0.06\n").unwrap_err();
        assert!(e.to_string().contains("inertai"), "{e}");
    }

    #[test]
    fn wrong_type_is_named() {
        let e = CellConfig::from_toml_str("[arm]\ntau_max = \"lots\"\n").unwrap_err();
        assert!(e.to_string().contains("tau_max"), "{e}");
    }

    #[test]
    fn nan_and_out_of_range_values_are_named() {
        let e = CellConfig::from_toml_str("[arm]\ntau_max = nan\n").unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, .. } if field == "arm.tau_max"),
            "{e}"
        );
        let e = CellConfig::from_toml_str("[planner]\nstarts = 0\n").unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, .. } if field == "planner.starts"),
            "{e}"
        );
        let e = CellConfig::from_toml_str("[planner]\nbraking_deceleration = 1000.0\n").unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, .. } if field == "planner.braking_deceleration"),
            "{e}"
        );
        let e =
            CellConfig::from_toml_str("[part]\nshape = { kind = \"polygon\", vertices = [[0.0, 0.0], [1.0, 0.0]] }\n")
                .unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, .. } if field == "part.shape"),
            "{e}"
        );
    }

    #[test]
    fn polygon_parts_parse() {
        let text = "[part]\nmass = 0.02\nshape = { kind = \"polygon\", vertices = [[-0.03, 0.0], [0.03, 0.0], [0.03, 0.01], [0.005, 0.01], [0.005, 0.05], [-0.005, 0.05], [-0.005, 0.01], [-0.03, 0.01]] }\n";
        let c = CellConfig::from_toml_str(text).unwrap();
        assert!((c.cell().unwrap().part.d - 0.015).abs() < 1e-12);
    }
}
