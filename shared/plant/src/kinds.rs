//! The cell's part kinds (the block, an H and a T) and the geometry of a part as loaded.

use crate::error::PlantError;
use crate::outline::{Outline, Presentation};
use crate::params::PartParams;

/// A part as it goes into the world: its checked outline about the centre of mass, as
/// presented, and its material.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PartBody {
    pub outline: Outline,
    pub mass: f64,
    pub restitution: f64,
}

impl PartBody {
    /// d, height of the centre of mass above the resting edge, m.
    pub(crate) fn com_height(&self) -> f64 {
        -self.outline.bounds()[2]
    }
}

impl PartParams {
    /// The nominal 60 × 30 mm block, 29.58 g (the default part); symmetry 2.
    pub fn block() -> PartParams {
        PartParams::default()
    }

    /// A part of `mass` kg with the polygon `outline` ([u, v], m) and rotational `symmetry`, of
    /// the default part's material.
    pub fn polygon(mass: f64, outline: Vec<[f64; 2]>, symmetry: u32) -> PartParams {
        let extent = |i: usize| {
            let (lo, hi) = outline.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v[i]), hi.max(v[i]))
            });
            hi - lo
        };
        let (length, height) = (extent(0), extent(1));
        PartParams {
            mass,
            length,
            height,
            outline,
            symmetry,
            ..PartParams::default()
        }
    }

    /// The part's outline about its centre of mass as presented, checked.
    pub(crate) fn body(&self, presentation: Presentation) -> Result<PartBody, PlantError> {
        let outline = match self.outline.is_empty() {
            true => Outline::rectangle(self.length, self.height),
            false => Outline::new(&self.outline, presentation, "part.outline")?,
        };
        Ok(PartBody {
            outline,
            mass: self.mass,
            restitution: self.restitution,
        })
    }

    /// Inertia about the centre of mass, kg·m² (of the outline's uniform polygon).
    pub fn inertia(&self) -> f64 {
        match self.body(Presentation::Upright) {
            Ok(b) => self.mass * b.outline.gyration2,
            Err(_) => self.mass * (self.length * self.length + self.height * self.height) / 12.0,
        }
    }

    /// d, height of the centre of mass above the resting edge, m.
    pub fn com_height(&self) -> f64 {
        self.body(Presentation::Upright)
            .map_or(0.5 * self.height, |b| b.com_height())
    }
}
