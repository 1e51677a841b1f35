//! What the scene draws of the cell that the bus does not carry: the arm and its limits, the
//! stoppers, each kind's outline and markers (as it lies on the arm and in its own frame), the
//! pallets with their nests and backstops, all from the cell configuration.

use std::collections::BTreeMap;
use throwcell_config::CellConfig;
use throwcell_model::Cell;
use throwcell_schedule::Pallet;

/// Why the cell's geometry cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    #[error("the cell configuration: {0}")]
    Config(#[from] throwcell_config::ConfigError),
    #[error("kind {kind}: {why}")]
    Kind { kind: usize, why: String },
}

/// One way a kind lies on the arm.
#[derive(Debug, Clone)]
pub struct Presented {
    /// The outline about the centre of mass, resting edge at v = −d, arm frame, m.
    pub outline: Vec<[f64; 2]>,
    /// The markers about the centre of mass, as the camera sees them on the part, m.
    pub markers: Vec<[f64; 2]>,
    /// The cell throwing it: arm, part (d, l_A, l_B) and gravity.
    pub cell: Cell,
}

/// One kind of part.
#[derive(Debug, Clone)]
pub struct Kind {
    pub name: String,
    /// The outline about the centre of mass in the kind's own frame (as nests and rest poses
    /// give φ), m.
    pub outline: Vec<[f64; 2]>,
    /// Its presentations, in the order of their index (at least one).
    pub presented: Vec<Presented>,
}

/// The cell as the scene draws it.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// The cell of kind 0 as it is given: the arm's limits come from it.
    pub cell: Cell,
    /// Height and width of the stoppers on the plate, m.
    pub stopper: [f64; 2],
    pub kinds: Vec<Kind>,
    /// The `[sort]` pallets (none when the configuration has no usable layout).
    pub pallets: Vec<Pallet>,
    /// Each nest's pallet.
    pub nest_pallet: BTreeMap<u32, u32>,
}

impl Geometry {
    /// The geometry of the cell `config` describes.
    pub fn from_config(config: &CellConfig) -> Result<Geometry, GeometryError> {
        let cell = config.cell()?;
        let mut kinds = Vec::new();
        for (k, part) in config.parts().enumerate() {
            let why = |e: throwcell_model::ShapeError| GeometryError::Kind {
                kind: k,
                why: e.to_string(),
            };
            let mut presented = Vec::new();
            for p in 0..config.presentations(k).max(1) {
                let (lying, _) = config.presented(k, p)?;
                presented.push(Presented {
                    outline: lying.shape.outline_about_com().map_err(why)?,
                    markers: lying.markers.clone(),
                    cell: config.cell_presented(k, p)?,
                });
            }
            kinds.push(Kind {
                name: part.name.clone(),
                outline: part.shape.outline_about_com().map_err(why)?,
                presented,
            });
        }
        let pallets = config.layout().map(|l| l.pallets).unwrap_or_default();
        let nest_pallet = pallets
            .iter()
            .flat_map(|p| p.nests.iter().map(|n| (n.id, p.id)))
            .collect();
        Ok(Geometry {
            cell,
            stopper: [config.release.stopper_height, config.release.stopper_width],
            kinds,
            pallets,
            nest_pallet,
        })
    }

    /// Kind `kind` lying as `presentation`; kind 0's first when either is unknown.
    pub fn presented(&self, kind: u32, presentation: u32) -> Option<&Presented> {
        let k = self.kinds.get(kind as usize).or(self.kinds.first())?;
        k.presented.get(presentation as usize).or(k.presented.first())
    }

    /// Kind `kind`; kind 0 when it is unknown.
    pub fn kind(&self, kind: u32) -> Option<&Kind> {
        self.kinds.get(kind as usize).or(self.kinds.first())
    }
}

/// `points` turned by `phi` and moved to `at`.
pub fn placed(points: &[[f64; 2]], [x, y, phi]: [f64; 3]) -> Vec<[f64; 2]> {
    let (s, c) = phi.sin_cos();
    points
        .iter()
        .map(|&[u, v]| [x + c * u - s * v, y + s * u + c * v])
        .collect()
}

/// The pose (x, y, φ) that carries the model points `model` onto the observed `seen` best
/// in the least-squares sense (both in the same order); `None` for fewer than 2 points, or
/// lists of different lengths.
pub fn fit_pose(model: &[[f64; 2]], seen: &[[f64; 2]]) -> Option<[f64; 3]> {
    if model.len() != seen.len() || model.len() < 2 {
        return None;
    }
    let n = model.len() as f64;
    let mean = |p: &[[f64; 2]]| {
        let (sx, sy) = p.iter().fold((0.0, 0.0), |(a, b), q| (a + q[0], b + q[1]));
        [sx / n, sy / n]
    };
    let (m0, s0) = (mean(model), mean(seen));
    let (mut dot, mut cross) = (0.0, 0.0);
    for (m, s) in model.iter().zip(seen) {
        let (a, b) = ([m[0] - m0[0], m[1] - m0[1]], [s[0] - s0[0], s[1] - s0[1]]);
        dot += a[0] * b[0] + a[1] * b[1];
        cross += a[0] * b[1] - a[1] * b[0];
    }
    let phi = cross.atan2(dot);
    let (sn, c) = phi.sin_cos();
    let pose = [s0[0] - (c * m0[0] - sn * m0[1]), s0[1] - (sn * m0[0] + c * m0[1]), phi];
    pose.iter().all(|v| v.is_finite()).then_some(pose)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_cell_has_kinds_and_pallets() {
        let g = Geometry::from_config(&CellConfig::default()).unwrap();
        assert!(g.cell.arm.reach > 0.0);
        assert!(!g.kinds.is_empty() && g.kinds.iter().all(|k| !k.presented.is_empty()));
        assert_eq!(g.pallets.len(), CellConfig::default().sort.pallets.len());
        assert_eq!(
            g.nest_pallet.len(),
            g.pallets.iter().map(|p| p.nests.len()).sum::<usize>()
        );
        assert!(g.presented(99, 99).is_some(), "unknown kinds fall back to the first");
    }

    #[test]
    fn a_pose_is_fitted_from_the_markers_it_carries() {
        let model = [[-0.029, -0.014], [0.029, -0.014], [0.029, 0.014], [-0.029, 0.014]];
        let pose = [0.3, -0.2, 0.7];
        let seen = placed(&model, pose);
        let fit = fit_pose(&model, &seen).unwrap();
        for k in 0..3 {
            assert!((fit[k] - pose[k]).abs() < 1e-12, "{fit:?}");
        }
        assert_eq!(fit_pose(&model[..1], &seen[..1]), None);
        assert_eq!(fit_pose(&model, &seen[..3]), None);
    }
}
