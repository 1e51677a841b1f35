//! # throwcell-config — the cell configuration
//!
//! One TOML file describes a cell: its arm, its part, gravity and how the planner works. Every
//! field has a documented default (the paper's cell, see `ops/cell.toml`), unknown fields are
//! errors, and [`CellConfig::validate`] names the first field that no cell can have.
//! Parsing takes a string; reading the file is the caller's business (`throwcell-process`
//! reads it for the services). No I/O here.

mod assemble;
mod lying;
mod presentation;
mod sort;
mod supervise;

pub use assemble::{AssembleConfig, BaseConfig, StepConfig};
pub use presentation::{lying, lying_outline, PresentationConfig};
pub use sort::{Arrivals, NestConfig, PalletConfig, SortConfig};
pub use supervise::SuperviseConfig;
pub use throwcell_model::Lying;
use throwcell_plan::{PlannerSettings, PlannerSettingsError};

use serde::{Deserialize, Serialize};
pub use throwcell_bus_settings::{check_cell_name, WaitStrategy};
use throwcell_control::ServoSettings;
use throwcell_fit::FitSettings;
use throwcell_learn::{LearnSettings, Strategy, Threshold};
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
    /// `[part]`: the cell's first kind of part (kind 0), the one every scenario but the sort
    /// throws.
    pub part: PartConfig,
    /// `[[kinds]]`: further kinds of part (kinds 1, 2, …), as `[part]`, for the sort scenario.
    pub kinds: Vec<PartConfig>,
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
    pub learn: LearnConfig,
    /// `[sort]`: the pallets and nests of the sort scenario, see [`SortConfig`].
    pub sort: SortConfig,
    /// `[assemble]`: the assemble scenario's base and steps, see [`AssembleConfig`].
    pub assemble: AssembleConfig,
    /// `[supervise]`: the launcher's restart policy, see [`SuperviseConfig`].
    pub supervise: SuperviseConfig,
    /// `[sim]`: the simulated plant's parameters, read by the simulator (its own schema, which
    /// differs from the nominal cell above on purpose).
    pub sim: toml::Table,
}

/// `[learn]`: the learning loop of the learn scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearnConfig {
    /// How the virtual goal follows the error: "secant" (default) or "paper" (K = I in (27)).
    pub strategy: String,
    /// A throw is on its goal when its position error is under this, mm (the paper's 2.5) …
    pub threshold_pos_mm: f64,
    /// … its orientation error under this, degrees (0.1) …
    pub threshold_phi_deg: f64,
    /// … and its vertical-velocity error under this, m/s (0.01).
    pub threshold_y_dot: f64,
}

impl Default for LearnConfig {
    fn default() -> Self {
        LearnConfig {
            strategy: "secant".into(),
            threshold_pos_mm: 2.5,
            threshold_phi_deg: 0.1,
            threshold_y_dot: 0.01,
        }
    }
}

impl LearnConfig {
    /// The learning settings with strategy `strategy` (this section's when `None`).
    pub fn settings(&self, strategy: Option<&str>) -> Result<LearnSettings, ConfigError> {
        let name = strategy.unwrap_or(&self.strategy);
        let strategy = Strategy::from_name(name).ok_or_else(|| ConfigError::Invalid {
            field: "learn.strategy".into(),
            why: format!("\"{name}\" is not a strategy (paper, secant)"),
        })?;
        let mut settings = LearnSettings::with_threshold(Threshold {
            pos: self.threshold_pos_mm * 1e-3,
            phi: self.threshold_phi_deg.to_radians(),
            y_dot: self.threshold_y_dot,
        });
        settings.strategy = strategy;
        Ok(settings)
    }

    fn check(&self) -> Result<(), ConfigError> {
        for (field, v) in [
            ("threshold_pos_mm", self.threshold_pos_mm),
            ("threshold_phi_deg", self.threshold_phi_deg),
            ("threshold_y_dot", self.threshold_y_dot),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::Invalid {
                    field: format!("learn.{field}"),
                    why: format!("{v} must be positive"),
                });
            }
        }
        self.settings(None).map(|_| ())
    }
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
    /// Camera markers on the part, (u, v) in its frame from the centre of mass, m: 2 to 4 of
    /// them, inside the part's outline (the four corners of the 60 × 30 mm block, 1 mm in:
    /// [[−0.029, −0.014], [0.029, −0.014], [0.029, 0.014], [−0.029, 0.014]]). The fit's φ
    /// error scales as 1/√Σ|u_k − ū|².
    pub markers: Vec<[f64; 2]>,
    /// The kind's name, which nests ask for ("block").
    pub name: String,
    /// Rotational symmetry order: the part looks the same turned by 2π/`symmetry` (2 for the
    /// block).
    pub symmetry: u32,
    /// How its parts come lying on the conveyor, each drawn at random with the simulator's
    /// seed: which edge rests on the plate, and whether turned over. Empty: as the outline is
    /// given, on its lowest edge.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub presentations: Vec<PresentationConfig>,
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
            kinds: vec![PartConfig::h_part(), PartConfig::t_part()],
            flight: FlightConfig::default(),
            release: ReleaseParams::default(),
            planner: PlannerSettings::default(),
            bus: BusConfig::default(),
            servo: ServoSettings::default(),
            vision: FitSettings::default(),
            learn: LearnConfig::default(),
            sort: SortConfig::default(),
            assemble: AssembleConfig::default(),
            supervise: SuperviseConfig::default(),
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
            markers: vec![[-0.029, -0.014], [0.029, -0.014], [0.029, 0.014], [-0.029, 0.014]],
            name: "block".into(),
            symmetry: 2,
            // On either long face: as given, or turned round onto its top.
            presentations: vec![
                PresentationConfig {
                    edge: 0,
                    mirrored: false,
                },
                PresentationConfig {
                    edge: 2,
                    mirrored: false,
                },
            ],
        }
    }
}

impl PartConfig {
    /// An H standing on its two posts: 64 mm long, 30 mm high, 12 mm posts joined by a 10 mm
    /// bar at mid height, 30 g, a marker 2 mm inside each post's corners; symmetry 2.
    pub fn h_part() -> PartConfig {
        PartConfig {
            mass: 0.030,
            shape: PartShape::h_part(),
            markers: vec![[-0.030, -0.013], [0.030, -0.013], [0.030, 0.013], [-0.030, 0.013]],
            name: "h".into(),
            symmetry: 2,
            // On its posts' feet, or turned round onto their tops (edge 6, the right post's).
            presentations: vec![
                PresentationConfig {
                    edge: 0,
                    mirrored: false,
                },
                PresentationConfig {
                    edge: 6,
                    mirrored: false,
                },
            ],
        }
    }

    /// An upside-down T: a 66 × 10 mm bar with a 36 × 9 mm stem on its middle, 26 g, markers
    /// near the bar's ends and the stem's top; symmetry 1.
    pub fn t_part() -> PartConfig {
        PartConfig {
            mass: 0.026,
            shape: PartShape::t_part(),
            // (u, v) from the centre of mass, 8.1 mm above the bar's underside.
            markers: vec![[-0.031, -0.0063], [0.031, -0.0063], [0.0, 0.0089]],
            name: "t".into(),
            symmetry: 1,
            // On its bar, either face up.
            presentations: vec![
                PresentationConfig {
                    edge: 0,
                    mirrored: false,
                },
                PresentationConfig {
                    edge: 0,
                    mirrored: true,
                },
            ],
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
        self.cell_for(0)
    }

    /// Every kind of part: `[part]` (kind 0), then `[[kinds]]`.
    pub fn parts(&self) -> impl Iterator<Item = &PartConfig> {
        std::iter::once(&self.part).chain(&self.kinds)
    }

    /// Kind `kind` (an index into [`CellConfig::parts`]), if there is one.
    pub fn part_kind(&self, kind: usize) -> Option<&PartConfig> {
        self.parts().nth(kind)
    }

    /// The index of the kind named `name`.
    pub fn kind_index(&self, name: &str) -> Option<usize> {
        self.parts().position(|p| p.name == name)
    }

    /// How many ways kind `kind` comes lying on the conveyor (at least one).
    pub fn presentations(&self, kind: usize) -> usize {
        self.part_kind(kind).map_or(1, |p| p.presentations.len().max(1))
    }

    /// Kind `kind` lying as its presentation `presentation` says: its outline and markers
    /// turned (mirrored if it lies turned over) so that the edge it lies on is at the bottom,
    /// and that turn, rad (the angle from the arm's u axis to the kind's). Presentation 0 of a
    /// kind with none configured is the kind as given, unturned.
    pub fn presented(&self, kind: usize, presentation: usize) -> Result<(PartConfig, f64), ConfigError> {
        let p = self.part_kind(kind).ok_or_else(|| ConfigError::Invalid {
            field: "kind".into(),
            why: format!("there is no kind {kind}"),
        })?;
        if p.presentations.is_empty() && presentation == 0 {
            return Ok((p.clone(), 0.0));
        }
        let field = format!("{}.presentations[{presentation}]", kind_field(kind));
        let Some(how) = p.presentations.get(presentation) else {
            return Err(ConfigError::Invalid {
                field,
                why: format!("kind {:?} has {} presentations", p.name, self.presentations(kind)),
            });
        };
        let turn = presentation::turn(&p.shape, how, &field)?;
        let shape = match presentation::lying_outline(&p.shape.vertices(), how.mirrored, turn) {
            Some(vertices) => PartShape::Polygon { vertices },
            None => p.shape.clone(),
        };
        let lying = PartConfig {
            shape,
            markers: presentation::lying(&p.markers, how.mirrored, turn),
            presentations: Vec::new(),
            ..p.clone()
        };
        Ok((lying, turn))
    }

    /// The cell throwing kind `kind` (0 when there is no such kind), as its outline is given.
    pub fn cell_for(&self, kind: usize) -> Result<Cell, ConfigError> {
        let p = self.part_kind(kind).unwrap_or(&self.part);
        self.cell_throwing(kind, p)
    }

    /// The cell throwing kind `kind` lying as `presentation` says.
    pub fn cell_presented(&self, kind: usize, presentation: usize) -> Result<Cell, ConfigError> {
        self.cell_throwing(kind, &self.presented(kind, presentation)?.0)
    }

    /// The cell throwing `p`, kind `kind` (which names its fields in errors).
    fn cell_throwing(&self, kind: usize, p: &PartConfig) -> Result<Cell, ConfigError> {
        let part = Part::from_shape(p.mass, &p.shape).map_err(|e| kind_error(kind, e))?;
        let cell = Cell {
            arm: self.arm.clone(),
            part,
            gravity: self.gravity,
        };
        cell.validate().map_err(cell_error)?;
        Ok(cell)
    }

    /// The cell's kinds of part as layouts know them, each with its d, l_A and l_B, m.
    fn layout_kinds(&self) -> Result<Vec<(throwcell_schedule::PartKind, throwcell_model::Part)>, ConfigError> {
        self.parts()
            .enumerate()
            .map(|(k, p)| {
                let kind = throwcell_schedule::PartKind {
                    name: p.name.clone(),
                    shape: p.shape.clone(),
                    mass: p.mass,
                    symmetry: p.symmetry,
                };
                Ok((kind, self.cell_for(k)?.part))
            })
            .collect()
    }

    /// The sort scenario's layout: `[sort]`'s pallets holding the cell's kinds of part, checked.
    pub fn layout(&self) -> Result<throwcell_schedule::Layout, ConfigError> {
        let all = self.layout_kinds()?;
        let lengths: Vec<(String, f64, f64)> = all
            .iter()
            .map(|(k, part)| (k.name.clone(), part.l_a + part.l_b, part.l_b))
            .collect();
        let kinds = all.into_iter().map(|(k, part)| (k, part.d, part.l_b)).collect();
        // A pocket's floor, twice its part's length from the backstop, lies on the top face.
        for (i, p) in self.sort.pallets.iter().enumerate() {
            for (k, n) in p.nests.iter().enumerate() {
                let Some((_, length, back)) = lengths.iter().find(|(name, ..)| *name == n.kind) else {
                    continue;
                };
                let end = n.at - back + 2.0 * length;
                if end > 0.5 * p.size[0] + 1e-9 {
                    return Err(ConfigError::Invalid {
                        field: format!("sort.pallets[{i}].nests[{k}].at"),
                        why: format!(
                            "nest {}'s floor (twice the {:?}'s length from its backstop) runs to {end:.3} m, past the pallet's end at {:.3} m",
                            n.id,
                            n.kind,
                            0.5 * p.size[0]
                        ),
                    });
                }
            }
        }
        let layout = self.sort.layout(kinds);
        self.checked(layout, "sort")
    }

    /// The assemble scenario's layout: `[assemble]`'s base as pallet 1, each step's place on
    /// the stack as a nest on it, checked.
    pub fn assembly(&self) -> Result<throwcell_schedule::Layout, ConfigError> {
        let kinds = self.layout_kinds()?.into_iter().map(|(k, _)| k).collect();
        let layout = self.assemble.layout(kinds)?;
        self.checked(layout, "assemble")
    }

    /// The assemble scenario's settings: `[sort]`'s, with the steepest final approach
    /// preferred and a part counted in its place within `[assemble] capture`.
    pub fn assembly_settings(&self) -> throwcell_schedule::SortSettings {
        throwcell_schedule::SortSettings {
            preference: throwcell_schedule::Preference::MostVertical,
            position_tolerance: self.assemble.capture,
            ..self.sort.settings()
        }
    }

    /// `layout` once it passes its own check and keeps clear of the arm's sweep by `[sort]
    /// margin`; else the reason, under `field`.
    fn checked(
        &self,
        layout: throwcell_schedule::Layout,
        field: &str,
    ) -> Result<throwcell_schedule::Layout, ConfigError> {
        let reach = self.cell()?.arm.reach;
        layout
            .validate()
            .and_then(|()| layout.check_sweep(reach, self.sort.margin))
            .map_err(|e| ConfigError::Invalid {
                field: field.into(),
                why: e.to_string(),
            })?;
        Ok(layout)
    }

    /// The configured flight model for `cell` (of kind 0).
    pub fn flight_model(&self, cell: &Cell) -> Result<Box<dyn FlightModel>, ConfigError> {
        self.flight_model_for(0, cell)
    }

    /// The configured flight model for `cell`, throwing kind `kind`.
    pub fn flight_model_for(&self, kind: usize, cell: &Cell) -> Result<Box<dyn FlightModel>, ConfigError> {
        let shape = &self.part_kind(kind).unwrap_or(&self.part).shape;
        self.flight_model_of(kind, shape, cell)
    }

    /// The configured flight model for `cell` ([`CellConfig::cell_presented`]), throwing
    /// kind `kind` lying as `presentation` says.
    pub fn flight_model_presented(
        &self,
        kind: usize,
        presentation: usize,
        cell: &Cell,
    ) -> Result<Box<dyn FlightModel>, ConfigError> {
        self.flight_model_of(kind, &self.presented(kind, presentation)?.0.shape, cell)
    }

    fn flight_model_of(
        &self,
        kind: usize,
        shape: &PartShape,
        cell: &Cell,
    ) -> Result<Box<dyn FlightModel>, ConfigError> {
        Ok(match self.flight.model {
            FlightModelKind::Ideal => Box::new(IdealFlight::new(cell)),
            FlightModelKind::Release => Box::new(
                ReleaseFlight::new(cell, shape, &self.release, self.planner.braking_deceleration).map_err(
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
                            field: format!("{}.shape", kind_field(kind)),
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
        for (kind, p) in self.parts().enumerate() {
            self.cell_for(kind)?;
            check_part(kind, p)?;
            for presentation in 0..self.presentations(kind) {
                self.cell_presented(kind, presentation)?;
            }
            if let Some(first) = self.parts().position(|q| q.name == p.name).filter(|&i| i < kind) {
                return Err(ConfigError::Invalid {
                    field: format!("{}.name", kind_field(kind)),
                    why: format!("{:?} is the name of {} too", p.name, kind_field(first)),
                });
            }
        }
        if let Some(name) = self.sort.mix.iter().find(|n| self.kind_index(n).is_none()) {
            return Err(ConfigError::Invalid {
                field: "sort.mix".into(),
                why: format!("{name:?} is no kind of part ([part] or [[kinds]] name)"),
            });
        }
        let cell = self.cell()?;
        check_cell_name(&self.bus.cell).map_err(|e| ConfigError::Invalid {
            field: "bus.cell".into(),
            why: e.to_string(),
        })?;
        self.learn.check()?;
        self.sort.check()?;
        self.supervise.check()?;
        self.layout()?;
        self.assembly()?;
        let tick = self.servo.tick;
        if !(tick.is_finite() && (1.0e-5..=0.1).contains(&tick)) {
            return Err(ConfigError::Invalid {
                field: "servo.tick".into(),
                why: format!("{tick} s is not a control period in [1e-5, 0.1] s"),
            });
        }
        let arm = &cell.arm;
        for (field, v, max, unit) in [
            (
                "servo.move_speed",
                self.servo.move_speed,
                arm.theta_dot_max,
                "rad/s, θ̇_max",
            ),
            (
                "servo.move_accel",
                self.servo.move_accel,
                arm.tau_max / arm.inertia,
                "rad/s², τ_max / J_R",
            ),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return Err(ConfigError::Invalid {
                    field: field.into(),
                    why: format!("{v} is not in (0, {max:.4}] {unit}"),
                });
            }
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

/// Is `p` inside the simple polygon `outline` or on its edge (even–odd rule)?
fn inside(outline: &[[f64; 2]], p: [f64; 2]) -> bool {
    let on_edge = |a: [f64; 2], b: [f64; 2]| {
        let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0);
        (ap[0] - t * ab[0]).hypot(ap[1] - t * ab[1]) <= 1e-9
    };
    let mut odd = false;
    for (k, &a) in outline.iter().enumerate() {
        let b = outline[(k + 1) % outline.len()];
        if on_edge(a, b) {
            return true;
        }
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) {
            odd = !odd;
        }
    }
    odd
}

/// Where kind `kind` is configured: `part` (kind 0) or `kinds[i]`.
fn kind_field(kind: usize) -> String {
    match kind {
        0 => "part".into(),
        k => format!("kinds[{}]", k - 1),
    }
}

/// [`cell_error`] for kind `kind`, its fields named where the kind is configured.
fn kind_error(kind: usize, e: CellError) -> ConfigError {
    match cell_error(e) {
        ConfigError::Invalid { field, why } if field.starts_with("part.") => ConfigError::Invalid {
            field: format!("{}{}", kind_field(kind), &field[4..]),
            why,
        },
        other => other,
    }
}

/// A kind's markers (2 to 4, on its outline), its outline and its symmetry.
fn check_part(kind: usize, p: &PartConfig) -> Result<(), ConfigError> {
    let field = kind_field(kind);
    let m = &p.markers;
    if m.len() < 2 || m.len() > 4 || m.iter().flatten().any(|v| !v.is_finite()) {
        return Err(ConfigError::Invalid {
            field: format!("{field}.markers"),
            why: format!("needs 2 to 4 finite (u, v) positions, got {}", m.len()),
        });
    }
    let outline = p.shape.outline_about_com().map_err(|e| ConfigError::Invalid {
        field: format!("{field}.shape"),
        why: e.to_string(),
    })?;
    if let Some(k) = m.iter().position(|q| !inside(&outline, *q)) {
        return Err(ConfigError::Invalid {
            field: format!("{field}.markers[{k}]"),
            why: format!("({}, {}) m is not on the part's outline", m[k][0], m[k][1]),
        });
    }
    if p.symmetry == 0 || p.symmetry > 12 {
        return Err(ConfigError::Invalid {
            field: format!("{field}.symmetry"),
            why: format!("{} is not an order of rotational symmetry in 1..=12", p.symmetry),
        });
    }
    Ok(())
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
        let e = CellConfig::from_toml_str("[learn]\nthreshold_phi_deg = -0.1\n").unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, .. } if field == "learn.threshold_phi_deg"),
            "{e}"
        );
        let e = CellConfig::from_toml_str("[learn]\nstrategy = \"newton\"\n").unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, .. } if field == "learn.strategy"),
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
        let shape = "shape = { kind = \"polygon\", vertices = [[-0.03, 0.0], [0.03, 0.0], [0.03, 0.01], [0.005, 0.01], [0.005, 0.05], [-0.005, 0.05], [-0.005, 0.01], [-0.03, 0.01]] }";
        // The T's centre of mass is 15 mm above its base: markers on its bar and its stem.
        let text = format!("[part]\nmass = 0.02\n{shape}\nmarkers = [[-0.028, -0.01], [0.028, -0.01], [0.0, 0.03]]\n");
        let c = CellConfig::from_toml_str(&text).unwrap();
        assert!((c.cell().unwrap().part.d - 0.015).abs() < 1e-12);
        // The block's corner markers are off the T.
        let e = CellConfig::from_toml_str(&format!("[part]\nmass = 0.02\n{shape}\n")).unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, .. } if field == "part.markers[2]"),
            "{e}"
        );
    }

    #[test]
    fn the_sort_layout_is_checked_and_named() {
        let layout = CellConfig::default().layout().unwrap();
        assert_eq!(layout.nests().count(), 9);
        // Nest 1 is seated on pallet 1's face: d = 15 mm above it, at its tilt.
        let n = layout.nest(1).unwrap();
        assert!((n.pose[2] - 24f64.to_radians()).abs() < 1e-12);
        let overlap = "[[sort.pallets]]\nid = 1\npose = [-0.3, 0.3, 0.0]\nsize = [0.2, 0.02]\nnests = []\n\
                       [[sort.pallets]]\nid = 2\npose = [-0.25, 0.3, 0.0]\nsize = [0.2, 0.02]\nnests = []\n";
        let e = CellConfig::from_toml_str(overlap).unwrap_err();
        assert!(e.to_string().contains("pallets 1 and 2 overlap"), "{e}");
        let off =
            "[[sort.pallets]]\nid = 1\npose = [-0.3, 0.3, 0.0]\nsize = [0.2, 0.02]\nnests = [{ id = 1, at = 0.2 }]\n";
        let e = CellConfig::from_toml_str(off).unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, .. } if field == "sort.pallets[0].nests[0].at"),
            "{e}"
        );
        // A floor (2 × 60 mm from the backstop, 30 mm behind the seat) that runs off the face.
        let floor =
            "[[sort.pallets]]\nid = 1\npose = [-0.3, 0.3, 0.0]\nsize = [0.16, 0.02]\nnests = [{ id = 1, at = 0.0 }]\n";
        let e = CellConfig::from_toml_str(floor).unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, why } if field == "sort.pallets[0].nests[0].at" && why.contains("runs to 0.090 m")),
            "{e}"
        );
        // A pallet in the arm's sweep.
        let near =
            "[[sort.pallets]]\nid = 7\npose = [-0.25, 0.1, 0.0]\nsize = [0.3, 0.02]\nnests = [{ id = 1, at = -0.1 }]\n";
        let e = CellConfig::from_toml_str(near).unwrap_err();
        assert!(e.to_string().contains("pallet 7 comes within"), "{e}");
        let kind = "[[sort.pallets]]\nid = 1\npose = [-0.3, 0.3, 0.0]\nsize = [0.2, 0.02]\nnests = [{ id = 1, at = 0.0, kind = \"gear\" }]\n";
        let e = CellConfig::from_toml_str(kind).unwrap_err();
        assert!(e.to_string().contains("gear"), "{e}");
    }

    #[test]
    fn markers_must_lie_on_the_part() {
        let corners = "[part]\nmarkers = [[-0.03, -0.015], [0.03, 0.015]]\n";
        assert!(
            CellConfig::from_toml_str(corners).is_ok(),
            "the outline's corners are on it"
        );
        let e = CellConfig::from_toml_str("[part]\nmarkers = [[-0.02, 0.0], [0.031, 0.0]]\n").unwrap_err();
        assert!(
            matches!(&e, ConfigError::Invalid { field, .. } if field == "part.markers[1]"),
            "{e}"
        );
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(inside(&square, [0.5, 0.5]) && inside(&square, [1.0, 0.3]) && !inside(&square, [1.2, 0.5]));
    }
}
