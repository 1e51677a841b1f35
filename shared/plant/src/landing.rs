//! Where and when a thrown part ended up.

use crate::reading::PartPose;

/// Where the part ended up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LandingSite {
    /// At rest in the nest of this flat index ([`crate::PlantParams::all_nests`]: the cell's
    /// `nests`, then each pallet's nests, pallet by pallet).
    Nest(usize),
    /// Not in any nest.
    Lost(LostReason),
}

/// Why a part is lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LostReason {
    /// It touched the cell's floor.
    Floor,
    /// It came to rest outside every nest (on a nest's rim, on the arm, …).
    RestedOutside,
    /// It had not come to rest 10 s after leaving the arm.
    Timeout,
}

/// The end of a throw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    /// Where the part ended up.
    pub site: LandingSite,
    /// The part's true pose then.
    pub pose: PartPose,
    /// When, s: the time it came to rest, touched the floor, or timed out.
    pub time: f64,
    /// At rest in a nest with a goal: the angle from the goal's φ to the part's, modulo
    /// 2π / symmetry of the part's kind, within ±π / symmetry, rad.
    pub orientation_error: Option<f64>,
    /// At rest in a nest with a goal: the distance of the centre of mass from the goal's, m.
    pub position_error: Option<f64>,
    /// The least clearance of the flight ([`crate::Plant::clearance`]), m.
    pub clearance: Option<f64>,
}

impl Landing {
    /// The nest the part rests in, if any.
    pub fn nest(&self) -> Option<usize> {
        match self.site {
            LandingSite::Nest(k) => Some(k),
            LandingSite::Lost(_) => None,
        }
    }

    /// Is the part lost?
    pub fn is_lost(&self) -> bool {
        matches!(self.site, LandingSite::Lost(_))
    }
}
