//! A pallet: a fixed body in the cell holding nests, and the flat numbering of all nests.

use crate::nest::NestParams;
use crate::params::PlantParams;
use serde::{Deserialize, Serialize};

/// One pallet: a polygon body fixed in the cell (an obstacle for flying parts) and its nests.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct PalletParams {
    /// The pallet's body, vertices [x, y] in the cell frame, m, either sense; empty: no body.
    pub outline: Vec<[f64; 2]>,
    /// The pallet's nests, in the cell frame.
    pub nests: Vec<NestParams>,
}

impl PlantParams {
    /// Every nest in the flat numbering that [`crate::LandingSite::Nest`] uses: first
    /// [`PlantParams::nests`], then each pallet's nests, pallet by pallet.
    pub fn all_nests(&self) -> Vec<NestParams> {
        let pallets = self.pallets.iter().flat_map(|p| p.nests.iter());
        self.nests.iter().chain(pallets).cloned().collect()
    }

    /// The flat indices of pallet `pallet`'s nests (empty for an unknown pallet).
    pub fn pallet_nests(&self, pallet: usize) -> std::ops::Range<usize> {
        let Some(p) = self.pallets.get(pallet) else {
            return 0..0;
        };
        let start = self.nests.len() + self.pallets[..pallet].iter().map(|p| p.nests.len()).sum::<usize>();
        start..start + p.nests.len()
    }

    /// The pallet holding the nest of flat index `nest`, if any.
    pub fn pallet_of(&self, nest: usize) -> Option<usize> {
        (0..self.pallets.len()).find(|&p| self.pallet_nests(p).contains(&nest))
    }
}
