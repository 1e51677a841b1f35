//! # throwcell-config — the cell configuration
//!
//! One TOML file describes a cell: its arm, its part, gravity and how the planner works. Every
//! field has a documented default (the paper's cell, see `ops/cell.toml`), unknown fields are
//! errors, and [`CellConfig::validate`] names the first field that no cell can have.
//! Parsing takes a string; reading the file is the caller's business.

use serde::{Deserialize, Serialize};
use throwcell_model::{Arm, Cell, CellError, FlightModel, IdealFlight, Part, PartShape};
use throwcell_plan::{PlanError, Planner, PlannerSettings};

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
    /// `[arm]`: see [`Arm`]; defaults are the paper's arm with J_R = 0.06 kg·m².
    pub arm: Arm,
    pub part: PartConfig,
    pub flight: FlightConfig,
    /// `[planner]`: see [`PlannerSettings`].
    pub planner: PlannerSettings,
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

/// `[flight]`: how the planner predicts the flight from release to the goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlightConfig {
    /// "ideal" (default).
    pub model: FlightModelKind,
}

/// Which model predicts the flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightModelKind {
    /// Instantaneous release and ballistic flight (eq 11).
    #[default]
    Ideal,
}

impl Default for CellConfig {
    fn default() -> Self {
        CellConfig {
            gravity: 9.81,
            arm: Arm::paper(),
            part: PartConfig::default(),
            flight: FlightConfig::default(),
            planner: PlannerSettings::default(),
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

impl Default for FlightConfig {
    fn default() -> Self {
        FlightConfig {
            model: FlightModelKind::Ideal,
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
        let part = Part::from_shape(self.part.mass, &self.part.shape).map_err(cell_error)?;
        let cell = Cell {
            arm: self.arm.clone(),
            part,
            gravity: self.gravity,
        };
        cell.validate().map_err(cell_error)?;
        Ok(cell)
    }

    /// The configured flight model for `cell`.
    pub fn flight_model(&self, cell: &Cell) -> Box<dyn FlightModel> {
        match self.flight.model {
            FlightModelKind::Ideal => Box::new(IdealFlight::new(cell)),
        }
    }

    /// Checks every field: the cell's parameters and the planner's settings.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let cell = self.cell()?;
        let model = self.flight_model(&cell);
        Planner::new(&cell, model.as_ref(), self.planner.clone()).map_err(|e| match e {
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
