//! Two parts in the cell at once: a part in the air, or settling in its nest, goes on in a
//! plant of its own while the next one is on the arm (the simulator hands each flight over
//! 20 ms after release).
//!
//! [`Plant::load_part_as`] rebuilds the physics for the part on the arm, so a part still in
//! the air would be taken out of the cell. [`Plant::take_flight`] first moves it, with its
//! pose, velocity, events, trajectory and the camera filming it, into a second plant: the
//! same cell with the pallets and the parts placed so far, and the arm fixed where it was.
//! That plant is stepped until the part comes to rest, and
//! [`Plant::absorb`] then puts the part placed in its nest into this one as a fixed obstacle.
//! The two parts do not touch each other meanwhile: each plant holds only its own, so a
//! flight that would hit a part still settling passes through it (the scheduler keeps every
//! thrown part not yet seen at rest as an obstacle at its nest).

use crate::plant::Plant;
use crate::scene::{Placement, Scene};
use rapier2d::dynamics::RigidBodyType;
use rapier2d::math::{Pose, Vector};

impl Plant {
    /// Moves the part that left the arm and has not come to rest into a plant of its own, and
    /// takes it out of this one (as [`Plant::remove_part`]). `None`, and nothing changes,
    /// without such a part.
    pub fn take_flight(&mut self) -> Option<Plant> {
        let events = self
            .events
            .clone()
            .filter(|e| e.released_at.is_some() && e.landing.is_none())?;
        let state = self.part_state()?;
        let (body, symmetry) = self.kind.clone()?;
        // The ghost arm rests where this one is (the part is far from it by now).
        let theta0 = self
            .theta
            .clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
        let placement = Placement::Free {
            pose: Pose::new(Vector::new(state.pose.x, state.pose.y), state.pose.phi),
            velocity: Vector::new(state.velocity.x_dot, state.velocity.y_dot),
            spin: state.velocity.phi_dot,
        };
        let mut scene = Scene::build(&self.params, theta0, Some((&body, placement)), &self.placed);
        // The ghost arm stays where it rests: fixed, it costs the solver nothing.
        scene.world.bodies[scene.arm].set_body_type(RigidBodyType::Fixed, false);
        // The camera goes on filming this flight; the cell's films the next with noise of its own.
        let forked = self.camera.fork();
        let camera = std::mem::replace(&mut self.camera, forked);
        let mut flight = Plant::assemble(self.params.clone(), scene, camera);
        flight.ticks = self.ticks;
        flight.theta = theta0;
        flight.phi = self.phi;
        flight.events = Some(events);
        flight.trajectory = self.trajectory.clone();
        flight.last = self.last;
        flight.kind = Some((body, symmetry));
        flight.placed = self.placed.clone();
        self.remove_part();
        Some(flight)
    }

    /// Takes in the part of `flight` ([`Plant::take_flight`]) that came to rest in a pallet's
    /// nest: it stays in this plant as a fixed obstacle. Whether there was one.
    pub fn absorb(&mut self, flight: &Plant) -> bool {
        let Some(nest) = flight.landing().and_then(|l| l.nest()) else {
            return false;
        };
        let Some(p) = flight.placed.iter().rev().find(|p| p.nest == nest) else {
            return false;
        };
        if self.placed.iter().any(|q| q.nest == nest) {
            return false;
        }
        self.scene.insert_placed(p);
        self.placed.push(p.clone());
        true
    }
}

#[cfg(test)]
mod tests {
    use crate::params::PlantParams;
    use crate::plant::Plant;
    use crate::reading::{PartPose, PartVelocity};

    #[test]
    fn a_flight_taken_over_lands_as_it_would_have_and_stays_placed() {
        // Nothing in the default cell to land in: a free part falls to the floor either way.
        let params = PlantParams::default();
        let launch = |plant: &mut Plant| {
            let part = params.part.clone();
            let pose = PartPose {
                x: -0.2,
                y: 0.5,
                phi: 0.3,
            };
            let velocity = PartVelocity {
                x_dot: -1.0,
                y_dot: 0.5,
                phi_dot: 2.0,
            };
            plant
                .launch_free(&part, crate::Presentation::Upright, pose, velocity, None)
                .unwrap();
        };
        let mut alone = Plant::new(&params).unwrap();
        launch(&mut alone);
        let mut main = Plant::new(&params).unwrap();
        launch(&mut main);
        for _ in 0..50 {
            alone.step(0.0);
            main.step(0.0);
        }
        let mut flight = main.take_flight().expect("the part is in the air");
        assert!(main.part_state().is_none() && main.take_flight().is_none());
        for _ in 0..3000 {
            alone.step(0.0);
            flight.step(0.0);
            main.step(0.0);
        }
        // The ghost arm stays where it was.
        assert!(flight.arm().theta_dot == 0.0);
        let (a, b) = (
            alone.landing().expect("landed alone"),
            flight.landing().expect("landed after the handover"),
        );
        assert_eq!(a.site, b.site);
        // The rebuilt world loses the contact solver's warm start: nearly, not exactly, equal.
        assert!((a.pose.x - b.pose.x).abs() < 1e-3, "{:?} vs {:?}", a.pose, b.pose);
        assert_eq!(
            flight.trajectory().first().map(|s| s.time),
            alone.trajectory().first().map(|s| s.time)
        );
        // Not in a pallet's nest: nothing to take in.
        assert!(!main.absorb(&flight));
    }
}
