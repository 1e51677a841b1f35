//! Where and when a thrown part ended up.

use crate::reading::PartPose;

/// Where the part ended up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LandingSite {
    /// At rest in the nest of this index into [`crate::PlantParams::nests`].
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
