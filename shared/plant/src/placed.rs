//! Parts that stay: a part at rest in a pallet's nest becomes a fixed obstacle until its
//! pallet is swapped; and free launches of a part, for trying nests without the arm.

use crate::error::PlantError;
use crate::flight::FlightEvents;
use crate::outline::Presentation;
use crate::params::PartParams;
use crate::plant::Plant;
use crate::reading::{PartPose, PartVelocity};
use crate::scene::{PlacedPart, Placement};
use rapier2d::math::{Pose, Vector};

impl Plant {
    /// Turns the part, at rest in nest `nest` (flat index), into a fixed obstacle if that nest
    /// belongs to a pallet.
    pub(crate) fn place(&mut self, nest: usize) {
        if self.params.pallet_of(nest).is_none() {
            return;
        }
        let Some((_, collider)) = self.scene.part else {
            return;
        };
        let c = &self.scene.world.colliders[collider];
        self.placed.push(PlacedPart {
            nest,
            shape: c.shared_shape().clone(),
            pose: *c.position(),
        });
        self.scene.place_part(nest);
    }

    /// Puts the arm at rest at its angle (0 if beyond ±π/2) and releases `part`, presented as
    /// `presentation`, free at `pose` (its centre of mass and φ) with `velocity` (ẋ, ẏ, φ̇),
    /// thrown at nest `target_nest` (flat index) if given. The part is in flight at once: its
    /// release time is now. Fails for a bad part, target or non-finite state.
    pub fn launch_free(
        &mut self,
        part: &PartParams,
        presentation: Presentation,
        pose: PartPose,
        velocity: PartVelocity,
        target_nest: Option<usize>,
    ) -> Result<(), PlantError> {
        let body = self.checked_part(part, presentation, target_nest)?;
        let state = [
            pose.x,
            pose.y,
            pose.phi,
            velocity.x_dot,
            velocity.y_dot,
            velocity.phi_dot,
        ];
        if let Some(k) = state.iter().position(|s| !s.is_finite()) {
            return Err(PlantError::param("launch state", state[k], "must be finite numbers"));
        }
        let theta0 = match self.theta.abs() <= std::f64::consts::FRAC_PI_2 {
            true => self.theta,
            false => 0.0,
        };
        let placement = Placement::Free {
            pose: Pose::new(Vector::new(pose.x, pose.y), pose.phi),
            velocity: Vector::new(velocity.x_dot, velocity.y_dot),
            spin: velocity.phi_dot,
        };
        self.rebuild(theta0, Some((body, part.symmetry, placement)))?;
        self.phi = pose.phi;
        let mut events = FlightEvents::new(self.time(), target_nest);
        events.released_at = Some(self.time());
        self.events = Some(events);
        if let Some(state) = self.part_state() {
            self.trajectory.push(state);
        }
        Ok(())
    }

    /// Replaces pallet `index` by an empty one: the parts resting in its nests leave the cell
    /// (the part in play too, if it rests there).
    pub fn swap_pallet(&mut self, index: usize) -> Result<(), PlantError> {
        if index >= self.params.pallets.len() {
            let why = format!("there are {} pallets", self.params.pallets.len());
            return Err(PlantError::param("pallet", index as f64, why));
        }
        let nests = self.params.pallet_nests(index);
        self.placed.retain(|p| !nests.contains(&p.nest));
        self.scene.remove_placed(&nests);
        Ok(())
    }

    /// The parts resting in pallet nests: each one's nest (flat index) and pose (φ within ±π).
    pub fn placed_parts(&self) -> Vec<(usize, PartPose)> {
        self.placed
            .iter()
            .map(|p| {
                let (x, y) = (p.pose.translation.x, p.pose.translation.y);
                (
                    p.nest,
                    PartPose {
                        x,
                        y,
                        phi: p.pose.rotation.angle(),
                    },
                )
            })
            .collect()
    }

    /// The least clearance of the current flight, m: the least signed distance between the part
    /// and every obstacle other than its target nest (pallet bodies, other nests, placed
    /// parts), from release until it enters the target's mouth (without a target: until it
    /// first touches anything). Zero or negative: it touched one. `None` before release or
    /// without obstacles.
    pub fn clearance(&self) -> Option<f64> {
        self.events.as_ref()?.clearance
    }

    /// The part's mass, kg, and inertia about its centre of mass, kg·m², as rapier has them.
    pub fn part_mass_properties(&self) -> Option<(f64, f64)> {
        let (_, collider) = self.scene.part?;
        let m = self.scene.world.colliders[collider].mass_properties();
        Some((m.mass(), m.principal_inertia()))
    }
}
