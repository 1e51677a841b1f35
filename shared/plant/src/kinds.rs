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

    /// An H standing on its two posts: 64 mm long, 30 mm high, 12 mm posts joined by a 10 mm
    /// bar at mid height, 30 g; symmetry 2.
    pub fn h_part() -> PartParams {
        let (a, p, b, h) = (0.032, 0.020, 0.005, 0.015);
        PartParams {
            mass: 0.030,
            length: 2.0 * a,
            height: 2.0 * h,
            outline: vec![
                [-a, -h],
                [-p, -h],
                [-p, -b],
                [p, -b],
                [p, -h],
                [a, -h],
                [a, h],
                [p, h],
                [p, b],
                [-p, b],
                [-p, h],
                [-a, h],
            ],
            symmetry: 2,
            ..PartParams::default()
        }
    }

    /// An upside-down T: a 66 × 10 mm bar on the plate with a 14 × 26 mm stem on its middle,
    /// 27 g; symmetry 1.
    pub fn t_part() -> PartParams {
        let (a, s, bar, top) = (0.033, 0.007, 0.010, 0.036);
        PartParams {
            mass: 0.027,
            length: 2.0 * a,
            height: top,
            outline: vec![
                [-a, 0.0],
                [a, 0.0],
                [a, bar],
                [s, bar],
                [s, top],
                [-s, top],
                [-s, bar],
                [-a, bar],
            ],
            symmetry: 1,
            ..PartParams::default()
        }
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
