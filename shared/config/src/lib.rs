//! # throwcell-config — the cell configuration
//!
//! One TOML file describes a cell: its arm, its part, gravity and how the planner works. Every
//! field has a documented default (the paper's cell, see `ops/cell.toml`), unknown fields are
//! errors, and [`CellConfig::validate`] names the first field that no cell can have.
//! Parsing takes a string; reading the file is the caller's business (`throwcell-process`
//! reads it for the services). No I/O here.

mod planner;

pub use planner::{Objective, PlannerSettings, PlannerSettingsError};

use serde::{Deserialize, Serialize};
pub use throwcell_bus_settings::{check_cell_name, WaitStrategy};
use throwcell_control::ServoSettings;
use throwcell_fit::FitSettings;
use throwcell_model::{
    Arm, Cell, CellError, FlightModel, IdealFlight, Part, PartShape, ReleaseError, ReleaseFlight, ReleaseParams,
};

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
    /// `[release]`: the stoppers and surfaces the part leaves from, see [`ReleaseParams`].
    pub release: ReleaseParams,
    /// `[planner]`: see [`PlannerSettings`].
    pub planner: PlannerSettings,
    pub bus: BusConfig,
    /// `[servo]`: gains and behaviour of the servo, see [`ServoSettings`].
    pub servo: ServoSettings,
    /// `[vision]`: the camera fit, see [`FitSettings`].
    pub vision: FitSettings,
    /// `[sim]`: the simulated plant's parameters, read by the simulator (its own schema, which
    /// differs from the nominal cell above on purpose).
    pub sim: toml::Table,
}

/// `[bus]`: how the cell's processes meet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BusConfig {
    /// Name of the cell: processes of different cells on one host never see each other
    /// ("throwcell"); 1 to 24 of `A–Z a–z 0–9 -` (see [`check_cell_name`]). The launcher adds its
    /// process id so that runs never meet either.
    pub cell: String,
    /// How subscribers wait (`"spin"`, `"block"` or `{ spin_then_block = { spin_us = 100 } }`).
    pub wait: WaitStrategy,
}

impl Default for BusConfig {
    fn default() -> Self {
        BusConfig {
            cell: "throwcell".into(),
            wait: WaitStrategy::default(),
        }
    }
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
    /// Camera markers on the part, (u, v) in its frame from the centre of mass, m; at least two
    /// ([[−0.02, 0.0], [0.02, 0.0]]).
    pub markers: Vec<[f64; 2]>,
}

/// `[flight]`: how the planner predicts the flight from release to the goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlightConfig {
    /// "release" (default) or "ideal".
    pub model: FlightModelKind,
}

/// Which model predicts the flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightModelKind {
    /// The part's lift-off against the stopper (`[release]`), then ballistic flight.
    #[default]
    Release,
    /// The paper's instantaneous release and ballistic flight (eq 11).
    Ideal,
}

impl Default for CellConfig {
    fn default() -> Self {
        CellConfig {
            gravity: 9.81,
            arm: Arm::paper(),
            part: PartConfig::default(),
            flight: FlightConfig::default(),
            release: ReleaseParams::default(),
            planner: PlannerSettings::default(),
            bus: BusConfig::default(),
            servo: ServoSettings::default(),
            vision: FitSettings::default(),
            sim: toml::Table::new(),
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
            markers: vec![[-0.02, 0.0], [0.02, 0.0]],
        }
    }
}

impl Default for FlightConfig {
    fn default() -> Self {
        FlightConfig {
            model: FlightModelKind::Release,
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
    pub fn flight_model(&self, cell: &Cell) -> Result<Box<dyn FlightModel>, ConfigError> {
        Ok(match self.flight.model {
            FlightModelKind::Ideal => Box::new(IdealFlight::new(cell)),
            FlightModelKind::Release => Box::new(
                ReleaseFlight::new(cell, &self.part.shape, &self.release, self.planner.braking_deceleration).map_err(
                    |e| match e {
                        ReleaseError::Invalid { name: "braking", .. } => ConfigError::Invalid {
                            field: "planner.braking_deceleration".into(),
                            why: e.to_string(),
                        },
                        ReleaseError::Invalid { name, .. } => ConfigError::Invalid {
                            field: format!("release.{name}"),
                            why: e.to_string(),
                        },
                        ReleaseError::Shape(_) | ReleaseError::TooManyVertices(_) => ConfigError::Invalid {
                            field: "part.shape".into(),
                            why: e.to_string(),
                        },
                    },
                )?,
            ),
        })
    }

    /// Checks every field: the cell's parameters, the bus's cell name and the planner's settings
    /// (the `[sim]` section is checked by the simulator, which owns its schema).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let cell = self.cell()?;
        let m = &self.part.markers;
        if m.len() < 2 || m.len() > 4 || m.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ConfigError::Invalid {
                field: "part.markers".into(),
                why: format!("needs 2 to 4 finite (u, v) positions, got {}", m.len()),
            });
        }
        check_cell_name(&self.bus.cell).map_err(|e| ConfigError::Invalid {
            field: "bus.cell".into(),
            why: e.to_string(),
        })?;
        let tick = self.servo.tick;
        if !(tick.is_finite() && (1.0e-5..=0.1).contains(&tick)) {
            return Err(ConfigError::Invalid {
                field: "servo.tick".into(),
                why: format!("{tick} s is not a control period in [1e-5, 0.1] s"),
            });
        }
        // Builds the flight model, which checks `[release]` against the part.
        self.flight_model(&cell)?;
        self.planner.check(&cell).map_err(|e| match e {
            PlannerSettingsError::Invalid { field, why } => ConfigError::Invalid {
                field: format!("planner.{field}"),
                why: why.to_string(),
            },
            PlannerSettingsError::BrakingTorque { .. } => ConfigError::Invalid {
                field: "planner.braking_deceleration".into(),
                why: e.to_string(),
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
        // Everything but the simulator's section, which the simulator owns.
        let text = include_str!("../../../ops/cell.toml");
        let mut shipped = CellConfig::from_toml_str(text).unwrap();
        assert!(shipped.sim.contains_key("nests"));
        shipped.sim = toml::Table::new();
        assert_eq!(shipped, CellConfig::default());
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
    fn cell_names_follow_the_bus_rule() {
        assert!(CellConfig::from_toml_str("[bus]\ncell = \"north-2\"\n").is_ok());
        for bad in ["a_b", "", "a b"] {
            let e = CellConfig::from_toml_str(&format!("[bus]\ncell = \"{bad}\"\n")).unwrap_err();
            assert!(
                matches!(&e, ConfigError::Invalid { field, .. } if field == "bus.cell"),
                "{bad:?}: {e}"
            );
        }
    }

    #[test]
    fn polygon_parts_parse() {
        let text = "[part]\nmass = 0.02\nshape = { kind = \"polygon\", vertices = [[-0.03, 0.0], [0.03, 0.0], [0.03, 0.01], [0.005, 0.01], [0.005, 0.05], [-0.005, 0.05], [-0.005, 0.01], [-0.03, 0.01]] }\n";
        let c = CellConfig::from_toml_str(text).unwrap();
        assert!((c.cell().unwrap().part.d - 0.015).abs() < 1e-12);
    }
}
