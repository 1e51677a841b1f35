//! The [`Lying`]s of a cell's configured kinds.

use crate::{CellConfig, ConfigError, PartConfig};
use throwcell_model::Lying;

impl CellConfig {
    /// Every kind lying every way it may come, kind by kind.
    pub fn lyings(&self) -> Vec<Lying> {
        (0..self.parts().count())
            .flat_map(|k| (0..self.presentations(k)).map(move |p| Lying::new(k as u32, p as u32)))
            .collect()
    }

    /// The kind lying as `lying` says, and its turn: see [`CellConfig::presented`].
    pub fn lying_as(&self, lying: Lying) -> Result<(PartConfig, f64), ConfigError> {
        self.presented(lying.kind as usize, lying.presentation as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_lies_every_way_it_may_come() {
        let config = CellConfig::default();
        let all = config.lyings();
        let expected: usize = (0..config.parts().count()).map(|k| config.presentations(k)).sum();
        assert_eq!(all.len(), expected);
        assert_eq!(all[0], Lying::new(0, 0));
        assert!(all.windows(2).all(|w| w[0] < w[1]));
        for l in &all {
            assert!(config.lying_as(*l).is_ok(), "{l:?}");
        }
        assert!(config.lying_as(Lying::new(99, 0)).is_err());
    }
}
