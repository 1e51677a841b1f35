//! What the sortation cell sorts into: the kinds of parts, the pallets and their nests, all in
//! the cell frame (x right, y up, the arm's joint at the origin).

use crate::geometry::{self, Pieces, PolygonError};
use serde::{Deserialize, Serialize};
use throwcell_model::{LandingPoint, PartShape, ShapeError};

/// A kind of part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartKind {
    pub name: String,
    pub shape: PartShape,
    /// kg.
    pub mass: f64,
    /// Rotational symmetry order: the part looks the same turned by 2π/`symmetry` (block and
    /// H-part 2, T-part 1).
    pub symmetry: u32,
}

impl PartKind {
    /// The outline about the centre of mass, part frame.
    pub fn outline(&self) -> Result<Vec<[f64; 2]>, ShapeError> {
        self.shape.outline_about_com()
    }
}

/// A pocket on a pallet that holds one part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Nest {
    /// Unique across the layout.
    pub id: u32,
    pub pallet: u32,
    /// [x, y, φ] of the part seated in it, cell frame: the goal's x, y and φ.
    pub pose: [f64; 3],
    /// The name of the [`PartKind`] it holds.
    pub kind: String,
    /// How far (rad) a seated part's φ may be from the nest's, modulo its symmetry.
    pub tolerance_phi: f64,
    /// The tilt of the floor the part comes down onto, rad: a flight must come down at least
    /// `[sort] approach` more steeply than this.
    #[serde(default)]
    pub floor_tilt: f64,
    /// A nest that must hold its part (as the camera saw it) before this one is free: the
    /// part below in an assembly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub after: Option<u32>,
}

impl Nest {
    /// Its goal's landing point at each of `y_dots`, m/s.
    pub fn landing_points<'a>(&self, y_dots: &'a [f64]) -> impl Iterator<Item = LandingPoint> + 'a {
        let [x, y, _] = self.pose;
        y_dots.iter().map(move |&y_dot| LandingPoint { x, y, y_dot })
    }
}

/// A pallet: its body and its nests.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pallet {
    pub id: u32,
    /// The body as a simple polygon, cell frame, without its nests' pockets.
    pub outline: Vec<[f64; 2]>,
    pub nests: Vec<Nest>,
}

/// The kinds and the pallets of one sortation cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    pub kinds: Vec<PartKind>,
    pub pallets: Vec<Pallet>,
}

/// What is wrong with a layout, naming the kind, pallet or nest.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LayoutError {
    #[error("kind {kind:?}: {field} is not a finite positive number")]
    KindNumber { kind: String, field: &'static str },
    #[error("kind {kind:?}: symmetry order must be at least 1")]
    Symmetry { kind: String },
    #[error("kind {kind:?}: {source}")]
    Shape { kind: String, source: ShapeError },
    #[error("kind {kind:?}: its outline {source}")]
    KindPolygon { kind: String, source: PolygonError },
    #[error("two kinds are named {0:?}")]
    DuplicateKind(String),
    #[error("pallet {pallet}: its outline {source}")]
    PalletPolygon { pallet: u32, source: PolygonError },
    #[error("two pallets have id {0}")]
    DuplicatePallet(u32),
    #[error("pallets {a} and {b} overlap")]
    PalletsOverlap { a: u32, b: u32 },
    #[error("pallet {pallet} comes within {distance:.3} m of the arm's joint, inside the arm's sweep ({sweep:.3} m: the plate's reach, the tallest part on it and the margin)")]
    InArmSweep { pallet: u32, distance: f64, sweep: f64 },
    #[error("nest {nest} of pallet {pallet}: its pose or tolerance is not a finite number (tolerance ≥ 0)")]
    NestNumber { pallet: u32, nest: u32 },
    #[error("nest {nest} is listed under pallet {listed_under} but names pallet {names}")]
    NestPallet { nest: u32, listed_under: u32, names: u32 },
    #[error("two nests have id {0}")]
    DuplicateNest(u32),
    #[error("nest {nest} comes after nest {after}, which is not a nest listed before it")]
    NestAfter { nest: u32, after: u32 },
    #[error("nest {nest} of pallet {pallet} wants kind {kind:?}, which is not defined")]
    UnknownKind { pallet: u32, nest: u32, kind: String },
}

impl Layout {
    /// Checks every kind, pallet and nest; the error names the first bad one.
    pub fn validate(&self) -> Result<(), LayoutError> {
        for (i, k) in self.kinds.iter().enumerate() {
            if self.kinds[..i].iter().any(|o| o.name == k.name) {
                return Err(LayoutError::DuplicateKind(k.name.clone()));
            }
            if !(k.mass.is_finite() && k.mass > 0.0) {
                return Err(LayoutError::KindNumber {
                    kind: k.name.clone(),
                    field: "mass",
                });
            }
            if k.symmetry == 0 {
                return Err(LayoutError::Symmetry { kind: k.name.clone() });
            }
            let raw = k.shape.vertices();
            geometry::check_simple(&raw).map_err(|source| LayoutError::KindPolygon {
                kind: k.name.clone(),
                source,
            })?;
            k.outline().map_err(|source| LayoutError::Shape {
                kind: k.name.clone(),
                source,
            })?;
        }
        let mut bodies = Vec::with_capacity(self.pallets.len());
        for (i, p) in self.pallets.iter().enumerate() {
            if self.pallets[..i].iter().any(|o| o.id == p.id) {
                return Err(LayoutError::DuplicatePallet(p.id));
            }
            let body = Pieces::new(&p.outline).map_err(|source| LayoutError::PalletPolygon { pallet: p.id, source })?;
            for n in &p.nests {
                if n.pallet != p.id {
                    return Err(LayoutError::NestPallet {
                        nest: n.id,
                        listed_under: p.id,
                        names: n.pallet,
                    });
                }
                if !(n.pose.iter().all(|v| v.is_finite()) && n.tolerance_phi.is_finite() && n.tolerance_phi >= 0.0) {
                    return Err(LayoutError::NestNumber {
                        pallet: p.id,
                        nest: n.id,
                    });
                }
                if self.nests().filter(|o| o.id == n.id).count() > 1 {
                    return Err(LayoutError::DuplicateNest(n.id));
                }
                if self.kind(&n.kind).is_none() {
                    return Err(LayoutError::UnknownKind {
                        pallet: p.id,
                        nest: n.id,
                        kind: n.kind.clone(),
                    });
                }
                // A nest after another comes after one listed before it, so none waits for itself.
                if let Some(after) = n
                    .after
                    .filter(|a| !self.nests().take_while(|o| o.id != n.id).any(|o| o.id == *a))
                {
                    return Err(LayoutError::NestAfter { nest: n.id, after });
                }
            }
            bodies.push((p.id, body));
        }
        let at = geometry::pose(0.0, 0.0, 0.0);
        for (i, (a, pa)) in bodies.iter().enumerate() {
            for (b, pb) in &bodies[i + 1..] {
                if geometry::intersect(pa, &at, pb, &at) {
                    return Err(LayoutError::PalletsOverlap { a: *a, b: *b });
                }
            }
        }
        Ok(())
    }

    /// Checks that no pallet comes within `margin`, m, of the disc the arm sweeps about its
    /// joint: radius √(reach² + h²), with `reach` the plate's half length, m, and h the tallest
    /// kind's height. A pallet there would stop the arm.
    pub fn check_sweep(&self, reach: f64, margin: f64) -> Result<(), LayoutError> {
        let height = |k: &PartKind| {
            k.outline().map_or(0.0, |o| {
                let (lo, hi) = o.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p[1]), hi.max(p[1]))
                });
                hi - lo
            })
        };
        let tallest = self.kinds.iter().map(height).fold(0.0, f64::max);
        let sweep = reach.hypot(tallest) + margin;
        for p in &self.pallets {
            let body = Pieces::new(&p.outline).map_err(|source| LayoutError::PalletPolygon { pallet: p.id, source })?;
            let distance = geometry::distance_to_point(&body, [0.0, 0.0]);
            if distance < sweep {
                return Err(LayoutError::InArmSweep {
                    pallet: p.id,
                    distance,
                    sweep,
                });
            }
        }
        Ok(())
    }

    pub fn kind(&self, name: &str) -> Option<&PartKind> {
        self.kinds.iter().find(|k| k.name == name)
    }

    pub fn pallet(&self, id: u32) -> Option<&Pallet> {
        self.pallets.iter().find(|p| p.id == id)
    }

    /// Every nest, in the order of the pallets' and nests' ids.
    pub fn nests(&self) -> impl Iterator<Item = &Nest> {
        let mut v: Vec<&Nest> = self.pallets.iter().flat_map(|p| p.nests.iter()).collect();
        v.sort_by_key(|n| (n.pallet, n.id));
        v.into_iter()
    }

    pub fn nest(&self, id: u32) -> Option<&Nest> {
        self.pallets.iter().flat_map(|p| p.nests.iter()).find(|n| n.id == id)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A 6 × 3 cm block.
    pub fn block() -> PartKind {
        PartKind {
            name: "block".into(),
            shape: PartShape::Rectangle {
                width: 0.06,
                height: 0.03,
            },
            mass: 0.029,
            symmetry: 2,
        }
    }

    /// A T standing on its 6 cm bar.
    pub fn t_part() -> PartKind {
        PartKind {
            name: "t".into(),
            shape: PartShape::Polygon {
                vertices: vec![
                    [-0.03, 0.0],
                    [0.03, 0.0],
                    [0.03, 0.01],
                    [0.005, 0.01],
                    [0.005, 0.05],
                    [-0.005, 0.05],
                    [-0.005, 0.01],
                    [-0.03, 0.01],
                ],
            },
            mass: 0.02,
            symmetry: 1,
        }
    }

    pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<[f64; 2]> {
        vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }

    pub fn nest(id: u32, pallet: u32, pose: [f64; 3], kind: &str) -> Nest {
        Nest {
            id,
            pallet,
            pose,
            kind: kind.into(),
            tolerance_phi: 0.1,
            floor_tilt: pose[2],
            after: None,
        }
    }

    fn two_pallets() -> Layout {
        Layout {
            kinds: vec![block(), t_part()],
            pallets: vec![
                Pallet {
                    id: 1,
                    outline: rect(0.4, 0.0, 0.6, 0.05),
                    nests: vec![nest(10, 1, [0.45, 0.07, 0.0], "block")],
                },
                Pallet {
                    id: 2,
                    outline: rect(0.7, 0.0, 0.9, 0.05),
                    nests: vec![nest(20, 2, [0.8, 0.07, 0.0], "t")],
                },
            ],
        }
    }

    #[test]
    fn a_good_layout_passes() {
        assert_eq!(two_pallets().validate(), Ok(()));
    }

    #[test]
    fn overlapping_pallets_are_named() {
        let mut l = two_pallets();
        l.pallets[1].outline = rect(0.55, 0.0, 0.9, 0.05);
        assert_eq!(l.validate(), Err(LayoutError::PalletsOverlap { a: 1, b: 2 }));
        // An L-shaped pallet whose notch holds the other one clear.
        l.pallets[0].outline = vec![[0.4, 0.0], [0.5, 0.0], [0.5, 0.1], [1.0, 0.1], [1.0, 0.2], [0.4, 0.2]];
        l.pallets[1].outline = rect(0.55, 0.0, 0.9, 0.05);
        assert_eq!(l.validate(), Ok(()));
    }

    #[test]
    fn a_pallet_in_the_arms_sweep_is_named() {
        let mut l = two_pallets();
        // Pallet 1 begins 0.4 m out.
        assert_eq!(l.check_sweep(0.31, 0.005), Ok(()));
        let Err(LayoutError::InArmSweep {
            pallet: 1,
            distance,
            sweep,
        }) = l.check_sweep(0.4, 0.005)
        else {
            panic!("{:?}", l.check_sweep(0.4, 0.005));
        };
        assert!((distance - 0.4).abs() < 1e-12 && sweep > 0.4, "{distance} {sweep}");
        // One around the joint is at distance 0.
        l.pallets[0].outline = rect(-0.1, -0.1, 0.1, 0.1);
        let e = l.check_sweep(0.31, 0.0);
        assert!(
            matches!(e, Err(LayoutError::InArmSweep { pallet: 1, distance, .. }) if distance == 0.0),
            "{e:?}"
        );
    }

    #[test]
    fn a_nest_wanting_an_unknown_kind_is_named() {
        let mut l = two_pallets();
        l.pallets[1].nests[0].kind = "h".into();
        assert_eq!(
            l.validate(),
            Err(LayoutError::UnknownKind {
                pallet: 2,
                nest: 20,
                kind: "h".into()
            })
        );
    }

    #[test]
    fn bad_polygons_and_numbers_are_named() {
        let mut l = two_pallets();
        l.kinds[1].shape = PartShape::Polygon {
            vertices: vec![[0.0, 0.0], [0.02, 0.02], [0.02, 0.0], [0.0, 0.02]],
        };
        assert_eq!(
            l.validate(),
            Err(LayoutError::KindPolygon {
                kind: "t".into(),
                source: PolygonError::SelfIntersecting(0, 2)
            })
        );
        let mut l = two_pallets();
        l.pallets[0].nests[0].pose[2] = f64::NAN;
        assert_eq!(l.validate(), Err(LayoutError::NestNumber { pallet: 1, nest: 10 }));
        let mut l = two_pallets();
        l.pallets[1].outline[2][0] = f64::INFINITY;
        assert_eq!(
            l.validate(),
            Err(LayoutError::PalletPolygon {
                pallet: 2,
                source: PolygonError::NonFinite(2)
            })
        );
        let mut l = two_pallets();
        l.kinds[0].mass = 0.0;
        assert!(matches!(
            l.validate(),
            Err(LayoutError::KindNumber { field: "mass", .. })
        ));
        let mut l = two_pallets();
        l.pallets[1].nests[0].id = 10;
        assert_eq!(l.validate(), Err(LayoutError::DuplicateNest(10)));
    }
}
