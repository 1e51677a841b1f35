//! The clearance of the flying part: its least signed distance to the cell's obstacles.

use crate::scene::{Role, Scene};
use rapier2d::parry::query;

impl Scene {
    /// The least signed distance between the part and every obstacle other than nest `target`
    /// (flat index): the pallets' bodies, the other nests' colliders and the placed parts, m;
    /// negative: the depth by which they overlap. `None` without a part or obstacles.
    pub(crate) fn clearance(&self, target: Option<usize>) -> Option<f64> {
        let (_, part) = self.part?;
        let c1 = &self.world.colliders[part];
        let obstacles = self.roles.iter().filter(|(h, role)| {
            *h != part
                && match role {
                    Role::Pallet(_) | Role::Placed(_) => true,
                    Role::Nest(k) => Some(*k) != target,
                    _ => false,
                }
        });
        obstacles
            .filter_map(|(h, _)| self.world.colliders.get(*h))
            .filter_map(|c2| {
                let (p1, p2) = (c1.position(), c2.position());
                let d = query::distance(p1, c1.shape(), p2, c2.shape()).ok()?.distance;
                if d > 0.0 {
                    return Some(d);
                }
                // Touching or overlapping: the penetration depth, as a negative distance.
                let contact = query::contact(p1, c1.shape(), p2, c2.shape(), 0.0).ok().flatten();
                Some(contact.map_or(0.0, |c| c.dist.min(0.0)))
            })
            .reduce(f64::min)
    }
}
