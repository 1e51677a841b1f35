//! `[sort]`: the sortation cell's pallets and how the scheduler places parts in their nests.
//!
//! Each pallet is a slab in the vertical plane, placed by the pose of the middle of its top
//! face (x, y and its tilt); its nests are pockets on that face. A nest's goal is the pose of
//! the part seated in it: its centre of mass the part's d above the face, its φ the pallet's
//! tilt plus the nest's `turn`.

use crate::ConfigError;
use serde::{Deserialize, Serialize};
use throwcell_schedule::{ClearanceOptions, Layout, Nest, Pallet, PartKind, Preference, SortSettings, YDotCandidates};

/// `[sort]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SortConfig {
    /// The ẏ values tried for each throw, m/s.
    pub y_dot: YDotCandidates,
    /// Least clearance kept between a flight and every pallet and placed part, m.
    pub margin: f64,
    /// Sorting takes the largest clearance (`largest_clearance`); assembly the steepest final
    /// approach (`most_vertical`).
    pub preference: Preference,
    /// Largest motion of a vertex of the part between two clearance checks, m.
    pub clearance_step: f64,
    /// The clearance check ends when the part's centre of mass is this close to its goal, m:
    /// it is in its nest's mouth.
    pub mouth: f64,
    /// How far the camera may see a part from its nest's goal and still count it placed, m.
    pub position_tolerance: f64,
    /// Samples of each predicted flight; the clearance check interpolates between them.
    pub flight_samples: usize,
    /// The pallets, in the order their nests are numbered.
    pub pallets: Vec<PalletConfig>,
}

/// `[[sort.pallets]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PalletConfig {
    pub id: u32,
    /// x m, y m of the middle of the top face, and its tilt, rad counter-clockwise.
    pub pose: [f64; 3],
    /// Length along the top face and thickness of the slab, m.
    pub size: [f64; 2],
    /// Height of the nests' walls above the top face, m: the pallet's outline reaches that high.
    #[serde(default = "default_wall")]
    pub wall: f64,
    pub nests: Vec<NestConfig>,
}

/// A nest of a pallet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NestConfig {
    /// Unique over the cell.
    pub id: u32,
    /// Where along the pallet's top face, from its middle, m.
    pub at: f64,
    /// The kind of part it holds (`[part] name`).
    #[serde(default = "default_kind")]
    pub kind: String,
    /// The seated part's φ relative to the pallet's tilt, rad (π: turned over).
    #[serde(default)]
    pub turn: f64,
    /// How far a seated part's φ may be from the nest's, modulo the kind's symmetry, rad.
    #[serde(default = "default_tolerance")]
    pub tolerance_phi: f64,
}

fn default_wall() -> f64 {
    0.02
}

fn default_kind() -> String {
    "block".into()
}

fn default_tolerance() -> f64 {
    5f64.to_radians()
}

impl Default for SortConfig {
    /// Three pallets as in Fig. 10 of the paper, two nests each: one high, reached near the
    /// flight's apex; one low, reached descending; and one beyond, between the two.
    fn default() -> Self {
        let pallet = |id: u32, pose: [f64; 3]| PalletConfig {
            id,
            pose,
            size: [0.18, 0.02],
            wall: default_wall(),
            nests: (0..2)
                .map(|k| NestConfig {
                    id: 2 * id + k - 1,
                    at: if k == 0 { -0.045 } else { 0.045 },
                    kind: default_kind(),
                    turn: 0.0,
                    tolerance_phi: default_tolerance(),
                })
                .collect(),
        };
        SortConfig {
            y_dot: YDotCandidates::Range {
                from: -2.0,
                to: 0.5,
                step: 0.25,
            },
            margin: 0.005,
            preference: Preference::LargestClearance,
            clearance_step: 0.002,
            mouth: 0.05,
            position_tolerance: 0.01,
            flight_samples: 24,
            pallets: vec![
                pallet(1, [-0.14, 0.44, -0.45]),
                pallet(2, [-0.4, 0.2, -0.4]),
                pallet(3, [-0.6, 0.31, -0.4]),
            ],
        }
    }
}

impl SortConfig {
    /// The layout of pallets and nests, for a cell whose one kind of part is `kind` with its
    /// centre of mass `d` above its resting edge.
    pub fn layout(&self, kind: PartKind, d: f64) -> Layout {
        let pallets = self
            .pallets
            .iter()
            .map(|p| {
                let [x, y, tilt] = p.pose;
                let (s, c) = tilt.sin_cos();
                let at = |u: f64, v: f64| [x + c * u - s * v, y + s * u + c * v];
                let [l, t] = [0.5 * p.size[0], p.size[1]];
                Pallet {
                    id: p.id,
                    outline: vec![at(-l, -t), at(l, -t), at(l, p.wall), at(-l, p.wall)],
                    nests: p
                        .nests
                        .iter()
                        .map(|n| {
                            let [nx, ny] = at(n.at, d);
                            Nest {
                                id: n.id,
                                pallet: p.id,
                                pose: [nx, ny, tilt + n.turn],
                                kind: n.kind.clone(),
                                tolerance_phi: n.tolerance_phi,
                            }
                        })
                        .collect(),
                }
            })
            .collect();
        Layout {
            kinds: vec![kind],
            pallets,
        }
    }

    /// The scheduler's settings.
    pub fn settings(&self) -> SortSettings {
        SortSettings {
            y_dot: self.y_dot.clone(),
            margin: self.margin,
            preference: self.preference,
            clearance: ClearanceOptions {
                step: self.clearance_step,
                mouth: self.mouth,
            },
            position_tolerance: self.position_tolerance,
        }
    }

    /// Checks the numbers that the layout's own check does not see.
    pub(crate) fn check(&self) -> Result<(), ConfigError> {
        let bad = |field: String, why: String| Err(ConfigError::Invalid { field, why });
        for (name, v, lo, hi) in [
            ("margin", self.margin, 0.0, 0.5),
            ("clearance_step", self.clearance_step, 1e-4, 0.05),
            ("mouth", self.mouth, 0.0, 0.5),
            ("position_tolerance", self.position_tolerance, 1e-4, 0.5),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return bad(format!("sort.{name}"), format!("{v} m is outside [{lo}, {hi}] m"));
            }
        }
        if !(2..=1000).contains(&self.flight_samples) {
            return bad(
                "sort.flight_samples".into(),
                format!("{} is outside [2, 1000]", self.flight_samples),
            );
        }
        if let Err(e) = self.y_dot.values() {
            return bad("sort.y_dot".into(), e.to_string());
        }
        for (i, p) in self.pallets.iter().enumerate() {
            let field = |f: &str| format!("sort.pallets[{i}].{f}");
            if p.pose.iter().any(|v| !v.is_finite()) {
                return bad(field("pose"), "must be three finite numbers".into());
            }
            if !p.size.iter().all(|v| v.is_finite() && *v > 0.0) || !(p.wall.is_finite() && p.wall >= 0.0) {
                return bad(field("size"), "size and wall must be finite and positive".into());
            }
            for (k, n) in p.nests.iter().enumerate() {
                if !(n.at.abs() <= 0.5 * p.size[0]) {
                    return bad(
                        field(&format!("nests[{k}].at")),
                        format!("{} m is off the pallet's {} m top face", n.at, p.size[0]),
                    );
                }
            }
        }
        Ok(())
    }
}
