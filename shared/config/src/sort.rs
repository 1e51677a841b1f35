//! `[sort]`: the sortation cell's pallets and how the scheduler places parts in their nests.
//!
//! Each pallet is a slab in the vertical plane, placed by the pose of the middle of its top
//! face (x, y and its tilt); its nests are pockets on that face. A nest's goal is the pose of
//! the part seated in it: its centre of mass the part's d above the face, its φ the pallet's
//! tilt plus the nest's `turn`.

use crate::ConfigError;
use serde::{Deserialize, Serialize};
use throwcell_schedule::{ClearanceOptions, Layout, Nest, Pallet, PartKind, Preference, SortSettings, YDotCandidates};

/// The largest coordinate, length or height of a pallet, m: a cell is a few metres across.
const MAX_EXTENT: f64 = 10.0;

/// The most parts `[sort] buffer` may hold in the arm's reach.
pub const MAX_BUFFER: usize = 10;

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
    /// How much more steeply than its nest's floor a part must come down at its goal, rad: a
    /// pocket catches a part that comes down into its floor.
    pub approach: f64,
    /// How long replacing a full pallet by an empty one takes, s.
    pub swap_time: f64,
    /// The kinds of part the conveyor brings (`[part]` and `[[kinds]]` names): each part's is
    /// drawn at random among them with the simulator's seed.
    pub mix: Vec<String>,
    /// When parts come onto the conveyor; those that come faster than the arm throws wait on
    /// it in order.
    pub arrivals: Arrivals,
    /// Parts the conveyor holds in the arm's reach, in the order they came: it brings the arm
    /// the first of them whose kind has a free nest, so that a part whose pallets are being
    /// replaced waits while later ones go past it (1: strictly in order).
    pub buffer: usize,
    /// The pallets, in the order their nests are numbered.
    pub pallets: Vec<PalletConfig>,
}

/// When parts come onto the conveyor.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Arrivals {
    /// The next part as soon as the arm is free for it (`"on_demand"`).
    #[default]
    OnDemand,
    /// One part every so many seconds (`{ every = 0.9 }`).
    Every(f64),
    /// A Poisson stream: the times between parts drawn from an exponential distribution with
    /// this mean, s, with the simulator's seed (`{ poisson = 0.9 }`).
    Poisson(f64),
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
    /// Height of the nests' backstops above the top face, m: the pallet's outline reaches that
    /// high.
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

/// How far below its top face (where the nests' floors are) a pallet's slab begins, m: the
/// nests stand on it.
const SLAB_GAP: f64 = 0.01;

impl PalletConfig {
    /// The point `u` along the top face from its middle and `v` above it, cell frame.
    fn at(&self, u: f64, v: f64) -> [f64; 2] {
        let [x, y, tilt] = self.pose;
        let (s, c) = tilt.sin_cos();
        [x + c * u - s * v, y + s * u + c * v]
    }

    /// The slab the nests stand on: `size` long and thick, its top 1 cm below the top face.
    pub fn slab(&self) -> Vec<[f64; 2]> {
        let [l, t] = [0.5 * self.size[0], self.size[1]];
        let top = -SLAB_GAP;
        vec![
            self.at(-l, top - t),
            self.at(l, top - t),
            self.at(l, top),
            self.at(-l, top),
        ]
    }
}

fn default_wall() -> f64 {
    0.025
}

fn default_kind() -> String {
    "block".into()
}

fn default_tolerance() -> f64 {
    5f64.to_radians()
}

impl Default for SortConfig {
    /// Fig. 10 of the paper's layout grown to three single-nest pallets a kind, each replaced on
    /// its own: high ones (a block far left, two H's near), low ones (two blocks and a T along
    /// the floor) and, between them, a T and an H far left and a T in the middle, whose flights
    /// pass between the others. Their floors tilt up to the right (12°–33°), so that a part
    /// thrown to the left comes down into them, each at the tilt that puts its nest's φ well
    /// inside the band the cell reaches there. The conveyor brings the three kinds mixed and
    /// holds three parts in the arm's reach.
    fn default() -> Self {
        let pallet = |id: u32, [x, y]: [f64; 2], tilt_deg: f64, kind: &str, at: f64| PalletConfig {
            id,
            pose: [x, y, tilt_deg.to_radians()],
            size: [0.14, 0.02],
            wall: default_wall(),
            nests: vec![NestConfig {
                id,
                at,
                kind: kind.into(),
                turn: 0.0,
                tolerance_phi: default_tolerance(),
            }],
        };
        SortConfig {
            y_dot: YDotCandidates::Range {
                from: -2.5,
                to: -0.5,
                step: 0.5,
            },
            margin: 0.005,
            preference: Preference::LargestClearance,
            clearance_step: 0.002,
            mouth: 0.05,
            position_tolerance: 0.01,
            flight_samples: 24,
            approach: 10f64.to_radians(),
            swap_time: 2.0,
            mix: vec![default_kind(), "h".into(), "t".into()],
            arrivals: Arrivals::OnDemand,
            buffer: 3,
            pallets: vec![
                pallet(1, [-0.775, 0.30], 24.0, "block", -0.03),
                pallet(2, [-0.625, -0.02], 33.0, "block", -0.03),
                pallet(3, [-0.40, -0.06], 33.0, "block", -0.03),
                pallet(4, [-0.825, 0.14], 21.0, "h", -0.027),
                pallet(5, [-0.575, 0.38], 12.0, "h", -0.027),
                pallet(6, [-0.40, 0.42], 15.0, "h", -0.027),
                pallet(7, [-0.78, -0.05], 30.0, "t", -0.03),
                pallet(8, [-0.575, 0.22], 18.0, "t", -0.03),
                pallet(9, [-0.45, 0.10], 33.0, "t", -0.03),
            ],
        }
    }
}

impl SortConfig {
    /// The layout of pallets and nests for the cell's `kinds` of part, each with its centre of
    /// mass `d` above its resting edge and `back` from its inner end. A pallet's outline is
    /// its slab (see [`PalletConfig::slab`]) with each nest's backstop: a wall of the nest's
    /// thickness (5 mm) and `wall` high, against which the inner end of the nest's kind is
    /// seated. The nests' floors, on the top face, are not in it: they are what a part lands
    /// on. A nest of a kind not in `kinds` is placed as for the first kind (and refused by the
    /// layout's check).
    pub fn layout(&self, kinds: Vec<(PartKind, f64, f64)>) -> Layout {
        let size = |kind: &str| {
            kinds
                .iter()
                .find(|(k, ..)| k.name == kind)
                .or(kinds.first())
                .map_or((0.0, 0.0), |&(_, d, back)| (d, back))
        };
        const BACKSTOP: f64 = 0.005;
        let pallets = self
            .pallets
            .iter()
            .map(|p| {
                let [l, t] = [0.5 * p.size[0], p.size[1]];
                let top = -SLAB_GAP;
                // Counter-clockwise: the slab's underside, then its top from right to left
                // with a tooth for each nest's backstop.
                let mut outline = vec![p.at(-l, top - t), p.at(l, top - t), p.at(l, top)];
                let mut stops: Vec<f64> = p.nests.iter().map(|n| n.at - size(&n.kind).1).collect();
                stops.sort_by(|a, b| b.total_cmp(a));
                for u in stops {
                    let u0 = (u - BACKSTOP).max(-l);
                    outline.extend([p.at(u, top), p.at(u, p.wall), p.at(u0, p.wall), p.at(u0, top)]);
                }
                outline.push(p.at(-l, top));
                outline.dedup();
                let tilt = p.pose[2];
                Pallet {
                    id: p.id,
                    outline,
                    nests: p
                        .nests
                        .iter()
                        .map(|n| {
                            let [nx, ny] = p.at(n.at, size(&n.kind).0);
                            Nest {
                                id: n.id,
                                pallet: p.id,
                                pose: [nx, ny, tilt + n.turn],
                                kind: n.kind.clone(),
                                tolerance_phi: n.tolerance_phi,
                                floor_tilt: tilt,
                                after: None,
                            }
                        })
                        .collect(),
                }
            })
            .collect();
        Layout {
            kinds: kinds.into_iter().map(|(k, ..)| k).collect(),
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
            ("swap_time", self.swap_time, 0.0, 600.0),
            ("approach", self.approach, 0.0, 1.5),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return bad(format!("sort.{name}"), format!("{v} is outside [{lo}, {hi}]"));
            }
        }
        if let Arrivals::Every(t) | Arrivals::Poisson(t) = self.arrivals {
            if !(t.is_finite() && (1e-3..=3600.0).contains(&t)) {
                return bad(
                    "sort.arrivals".into(),
                    format!("{t} s between parts is outside [0.001, 3600] s"),
                );
            }
        }
        if !(1..=MAX_BUFFER).contains(&self.buffer) {
            return bad(
                "sort.buffer".into(),
                format!("{} parts is outside [1, {MAX_BUFFER}]", self.buffer),
            );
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
            if p.pose.iter().any(|v| !(v.is_finite() && v.abs() <= MAX_EXTENT)) {
                return bad(
                    field("pose"),
                    format!("must be three numbers within ±{MAX_EXTENT} (m, m, rad)"),
                );
            }
            if !p.size.iter().all(|v| v.is_finite() && *v > 0.0 && *v <= MAX_EXTENT) {
                return bad(field("size"), format!("must be two lengths in (0, {MAX_EXTENT}] m"));
            }
            if !(p.wall.is_finite() && (0.0..=MAX_EXTENT).contains(&p.wall)) {
                return bad(field("wall"), format!("{} m is outside [0, {MAX_EXTENT}] m", p.wall));
            }
            for (k, n) in p.nests.iter().enumerate() {
                if n.at.is_nan() || n.at.abs() >= 0.5 * p.size[0] {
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
