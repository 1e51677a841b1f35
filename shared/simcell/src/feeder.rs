//! The pallet feeder: once every nest of a pallet has had its part thrown at it (or was given
//! up by the scheduler, see `conveyor/route`) and no part is on its way to it, the pallet is
//! full and is replaced by an empty one `swap_time` later, while the cell goes on with the
//! other pallets. The conveyor brings the arm a part when some nest of its kind has not been
//! thrown at, or when no pallet being replaced has one: otherwise the part waits in the arm's
//! reach for the replacement while the parts behind it go past (`[sort] buffer`), and the arm
//! waits, a wait that counts in the cycle, only when every part in reach waits so.

use crate::Setup;
use std::collections::BTreeSet;

#[derive(Debug, Default)]
pub(crate) struct Feeder {
    /// Nest ids thrown at (or given up by the scheduler) since their pallet was last replaced.
    pub(crate) thrown_at: BTreeSet<u32>,
    /// Nest ids a part left the arm for and has not landed in yet.
    flying_to: BTreeSet<u32>,
    /// Full pallets (plant index, id) and the cell time their replacement is done, s.
    swaps: Vec<(usize, u32, f64)>,
    /// Parts that left the arm before their route named a nest.
    pub(crate) unrouted: BTreeSet<u64>,
}

/// The id of the nest of plant index `nest`.
fn nest_id(nest: usize, o: &Setup) -> Option<u32> {
    o.nests.iter().find(|(_, &i)| i == nest).map(|(&id, _)| id)
}

impl Feeder {
    /// A part left the arm for nest `nest` (plant index): the nest is taken.
    pub(crate) fn aimed(&mut self, nest: usize, o: &Setup) {
        if let Some(id) = nest_id(nest, o) {
            self.thrown_at.insert(id);
            self.flying_to.insert(id);
        }
    }

    /// The scheduler gave nest `id` up (no throw reaches it) at `now`: its pallet is full
    /// without it, and is replaced now if no part is on its way to it.
    pub(crate) fn given_up(&mut self, id: u32, now: f64, o: &Setup) {
        self.thrown_at.insert(id);
        self.replace_if_full(id, now, o);
    }

    /// The part aimed at nest `nest` (plant index) is done at `now`: its pallet is replaced once
    /// every nest of it was thrown at.
    pub(crate) fn landed(&mut self, nest: usize, now: f64, o: &Setup) {
        let Some(id) = nest_id(nest, o) else {
            return;
        };
        self.flying_to.remove(&id);
        self.replace_if_full(id, now, o);
    }

    /// Starts replacing the pallet of nest `id` if every nest of it was thrown at or given up
    /// and no part is on its way to one.
    pub(crate) fn replace_if_full(&mut self, id: u32, now: f64, o: &Setup) {
        let full = o.pallets.iter().enumerate().find(|(_, (_, nests))| {
            nests.contains(&id)
                && nests.iter().all(|n| self.thrown_at.contains(n))
                && !nests.iter().any(|n| self.flying_to.contains(n))
        });
        if let Some((index, (pallet, _))) = full.filter(|(i, _)| !self.swaps.iter().any(|s| s.0 == *i)) {
            tracing::info!(pallet, swap_s = o.swap_time, "pallet full: replacing it");
            self.swaps.push((index, *pallet, now + o.swap_time));
        }
    }

    /// Whether the conveyor may bring a part of kind `kind`: a nest of its kind is free, or no
    /// pallet with one is full (being replaced, or about to be once the part flying to it lands).
    pub(crate) fn may_feed(&self, kind: u32, o: &Setup) -> bool {
        let wants = |n: &u32| o.nest_kinds.get(n) == Some(&kind);
        let free = o.nests.keys().any(|n| wants(n) && !self.thrown_at.contains(n));
        let coming = o
            .pallets
            .iter()
            .any(|(_, nests)| nests.iter().any(wants) && nests.iter().all(|n| self.thrown_at.contains(n)));
        free || !coming
    }

    /// The next pallet whose replacement is done by `now`, as (plant index, id): its nests are
    /// free again.
    pub(crate) fn swap_due(&mut self, now: f64, o: &Setup) -> Option<(usize, u32)> {
        let k = self.swaps.iter().position(|&(_, _, due)| now >= due)?;
        let (index, pallet, _) = self.swaps.remove(k);
        if let Some((_, nests)) = o.pallets.get(index) {
            nests.iter().for_each(|n| {
                self.thrown_at.remove(n);
            });
        }
        Some((index, pallet))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::two_pallets;

    #[test]
    fn a_pallet_is_replaced_once_every_nest_was_thrown_at_and_its_parts_landed() {
        let o = two_pallets();
        let mut f = Feeder::default();
        // Pallet 1 holds nests 10 and 11 (plant 0 and 1), of kind 0.
        f.aimed(0, &o);
        assert!(f.may_feed(0, &o));
        f.aimed(1, &o);
        // No nest of kind 0 free, and pallet 1 is about to be full: the part waits.
        assert!(!f.may_feed(0, &o));
        f.landed(0, 1.0, &o);
        assert_eq!(f.swap_due(10.0, &o), None, "a part still flies to nest 11");
        f.landed(1, 2.0, &o);
        assert_eq!(f.swap_due(2.0 + o.swap_time - 1e-6, &o), None);
        assert_eq!(f.swap_due(2.0 + o.swap_time, &o), Some((0, 1)));
        assert!(f.thrown_at.is_empty() && f.may_feed(0, &o));
        assert_eq!(f.swap_due(100.0, &o), None);
    }

    #[test]
    fn a_nest_given_up_fills_its_pallet_without_a_throw() {
        let o = two_pallets();
        let mut f = Feeder::default();
        f.aimed(2, &o);
        f.landed(2, 0.5, &o);
        f.given_up(21, 1.0, &o);
        assert_eq!(f.swap_due(1.0 + o.swap_time, &o), Some((1, 2)));
        // A nest the cell does not have is not aimed at.
        f.aimed(99, &o);
        assert!(f.thrown_at.is_empty());
    }
}
