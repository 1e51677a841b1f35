//! Which nests are free: each holds at most one part, from its assignment until its pallet is
//! swapped for an empty one.

use crate::layout::{Layout, Nest};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What a nest holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NestState {
    Free,
    /// A part is on its way to it (assigned, planned or thrown).
    Reserved(u64),
    /// The camera saw the part seated in it.
    Filled(u64),
    /// A part was thrown to it and never seen: it may be there, so the nest is not used again
    /// until its pallet is swapped.
    Blocked(u64),
}

/// A nest that cannot change as asked.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NestError {
    #[error("there is no nest {0}")]
    UnknownNest(u32),
    #[error("there is no pallet {0}")]
    UnknownPallet(u32),
    #[error("nest {nest} is not free: {state:?}")]
    Taken { nest: u32, state: NestState },
    #[error("nest {nest} is not reserved for part {part}: {state:?}")]
    NotReserved { nest: u32, part: u64, state: NestState },
    #[error("pallet {pallet} cannot be swapped while part {part} is on its way to nest {nest}")]
    PalletBusy { pallet: u32, nest: u32, part: u64 },
}

/// The state of every nest of a layout.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Occupancy {
    nests: BTreeMap<u32, NestState>,
}

impl Occupancy {
    /// Every nest of `layout` free.
    pub fn new(layout: &Layout) -> Self {
        Occupancy {
            nests: layout.nests().map(|n| (n.id, NestState::Free)).collect(),
        }
    }

    pub fn state(&self, nest: u32) -> Option<NestState> {
        self.nests.get(&nest).copied()
    }

    /// The free nests for `kind`, lowest pallet id, then nest id, first: a nest that comes
    /// after another is free once that one holds its part.
    pub fn free_nests<'a>(&'a self, layout: &'a Layout, kind: &'a str) -> impl Iterator<Item = &'a Nest> + 'a {
        layout.nests().filter(move |n| {
            n.kind == kind
                && self.state(n.id) == Some(NestState::Free)
                && n.after
                    .is_none_or(|a| matches!(self.state(a), Some(NestState::Filled(_))))
        })
    }

    /// A free nest for `kind` that comes after a blocked one (which may hold its part but was
    /// never seen to): it cannot be used before its pallet is swapped.
    pub fn stuck<'a>(&self, layout: &'a Layout, kind: &str) -> Option<&'a Nest> {
        layout.nests().find(|n| {
            n.kind == kind
                && self.state(n.id) == Some(NestState::Free)
                && n.after
                    .is_some_and(|a| matches!(self.state(a), Some(NestState::Blocked(_))))
        })
    }

    /// `part` gives the free nest `nest` up: blocked by it until its pallet is swapped.
    pub fn give_up(&mut self, nest: u32, part: u64) -> Result<(), NestError> {
        self.change(nest, part, None, NestState::Blocked(part))
    }

    /// Reserves a free nest for `part`.
    pub fn reserve(&mut self, nest: u32, part: u64) -> Result<(), NestError> {
        self.change(nest, part, None, NestState::Reserved(part))
    }

    /// The part reserved for it is not coming: the nest is free again.
    pub fn release(&mut self, nest: u32, part: u64) -> Result<(), NestError> {
        self.change(nest, part, Some(part), NestState::Free)
    }

    /// The part reserved for it is seated in it.
    pub fn fill(&mut self, nest: u32, part: u64) -> Result<(), NestError> {
        self.change(nest, part, Some(part), NestState::Filled(part))
    }

    /// The part reserved for it was not seen after its throw.
    pub fn block(&mut self, nest: u32, part: u64) -> Result<(), NestError> {
        self.change(nest, part, Some(part), NestState::Blocked(part))
    }

    /// `from`: the part it must be reserved for, or `None` for a free nest.
    fn change(&mut self, nest: u32, part: u64, from: Option<u64>, to: NestState) -> Result<(), NestError> {
        let state = self.nests.get_mut(&nest).ok_or(NestError::UnknownNest(nest))?;
        match (from, *state) {
            (None, NestState::Free) => {}
            (None, s) => return Err(NestError::Taken { nest, state: s }),
            (Some(p), NestState::Reserved(q)) if p == q => {}
            (Some(_), s) => return Err(NestError::NotReserved { nest, part, state: s }),
        }
        *state = to;
        Ok(())
    }

    /// Every nest of the pallet holds a part, or may (filled or blocked).
    pub fn pallet_full(&self, layout: &Layout, pallet: u32) -> Result<bool, NestError> {
        let p = layout.pallet(pallet).ok_or(NestError::UnknownPallet(pallet))?;
        Ok(p.nests.iter().all(|n| {
            matches!(
                self.state(n.id),
                Some(NestState::Filled(_)) | Some(NestState::Blocked(_))
            )
        }))
    }

    /// An empty pallet replaced it: its nests are free again. Refused while a part is on its
    /// way to one of them.
    pub fn pallet_swapped(&mut self, layout: &Layout, pallet: u32) -> Result<(), NestError> {
        let p = layout.pallet(pallet).ok_or(NestError::UnknownPallet(pallet))?;
        for n in &p.nests {
            if let Some(NestState::Reserved(part)) = self.state(n.id) {
                return Err(NestError::PalletBusy {
                    pallet,
                    nest: n.id,
                    part,
                });
            }
        }
        for n in &p.nests {
            self.nests.insert(n.id, NestState::Free);
        }
        Ok(())
    }

    /// (nest, part) of every filled nest, by nest id.
    /// The nest that part `part` blocks, if any.
    pub fn blocked_by(&self, part: u64) -> Option<u32> {
        self.nests
            .iter()
            .find(|(_, s)| **s == NestState::Blocked(part))
            .map(|(&n, _)| n)
    }

    pub fn filled(&self) -> impl Iterator<Item = (u32, u64)> + '_ {
        self.nests.iter().filter_map(|(&n, s)| match s {
            NestState::Filled(p) => Some((n, *p)),
            _ => None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::tests::{block, nest, rect};
    use crate::layout::Pallet;

    fn layout() -> Layout {
        // Pallet 2 is listed first; its nests still come after pallet 1's.
        Layout {
            kinds: vec![block()],
            pallets: vec![
                Pallet {
                    id: 2,
                    outline: rect(0.8, 0.0, 1.0, 0.05),
                    nests: vec![nest(5, 2, [0.9, 0.07, 0.0], "block")],
                },
                Pallet {
                    id: 1,
                    outline: rect(0.4, 0.0, 0.6, 0.05),
                    nests: vec![
                        nest(9, 1, [0.55, 0.07, 0.0], "block"),
                        nest(7, 1, [0.45, 0.07, 0.0], "block"),
                    ],
                },
            ],
        }
    }

    #[test]
    fn nests_are_taken_in_pallet_then_nest_order_and_skipped_once_used() {
        let l = layout();
        let mut o = Occupancy::new(&l);
        let order: Vec<u32> = (0..3)
            .map(|part| {
                let n = o.free_nests(&l, "block").next().unwrap().id;
                o.reserve(n, part).unwrap();
                n
            })
            .collect();
        assert_eq!(order, vec![7, 9, 5]);
        assert!(o.free_nests(&l, "block").next().is_none());
        assert!(o.free_nests(&l, "t").next().is_none());
        assert_eq!(
            o.reserve(7, 9),
            Err(NestError::Taken {
                nest: 7,
                state: NestState::Reserved(0)
            })
        );
        // A miss frees its nest; a fill or a throw never seen does not.
        o.release(9, 1).unwrap();
        assert_eq!(o.free_nests(&l, "block").next().unwrap().id, 9);
        assert!(matches!(o.fill(5, 1), Err(NestError::NotReserved { .. })));
        o.fill(7, 0).unwrap();
        o.block(5, 2).unwrap();
        assert_eq!(o.filled().collect::<Vec<_>>(), vec![(7, 0)]);
    }

    #[test]
    fn a_full_pallet_is_free_again_once_swapped() {
        let l = layout();
        let mut o = Occupancy::new(&l);
        o.reserve(7, 1).unwrap();
        o.fill(7, 1).unwrap();
        assert_eq!(o.pallet_full(&l, 1), Ok(false));
        o.reserve(9, 2).unwrap();
        assert_eq!(
            o.pallet_swapped(&l, 1),
            Err(NestError::PalletBusy {
                pallet: 1,
                nest: 9,
                part: 2
            })
        );
        o.block(9, 2).unwrap();
        assert_eq!(o.pallet_full(&l, 1), Ok(true));
        assert_eq!(o.pallet_full(&l, 2), Ok(false));
        o.pallet_swapped(&l, 1).unwrap();
        assert_eq!((o.state(7), o.state(9)), (Some(NestState::Free), Some(NestState::Free)));
        assert_eq!(o.filled().count(), 0);
        assert_eq!(o.pallet_full(&l, 3), Err(NestError::UnknownPallet(3)));
    }
}
