//! The rapier world of the cell: the arm with its plate and stoppers, the part, the nests and
//! the floor, and which of them the part touches.
//!
//! Arm frame: origin on the joint axis, first axis along the arm, second axis normal to the
//! plate's top surface, which passes through the joint. The arm is a dynamic body whose
//! translation is locked with its centre of mass on the joint axis, which makes it an exact
//! revolute joint. Every friction coefficient is that of the surface against the part: the
//! part itself has friction 0 and all colliders combine coefficients by their maximum.

use crate::dispatcher::FreshManifolds;
use crate::nest::NestParams;
use crate::params::PlantParams;
use rapier2d::dynamics::{CoefficientCombineRule, RigidBodyBuilder, RigidBodyHandle};
use rapier2d::geometry::{ColliderBuilder, ColliderHandle, NarrowPhase};
use rapier2d::math::{Pose, Vector};
use rapier2d::parry::mass_properties::MassProperties;
use rapier2d::parry::query::{DefaultQueryDispatcher, QueryDispatcher};
use rapier2d::pipeline::PhysicsWorld;

/// What a collider is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Plate,
    Stopper,
    Nest(usize),
    Floor,
}

/// Which surfaces pushed on the part during the last physics step (contact impulse > 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct PartContacts {
    pub plate: bool,
    pub stopper: bool,
    pub nest: Option<usize>,
    pub floor: bool,
}

impl PartContacts {
    /// Does the arm (plate or a stopper) touch the part?
    pub(crate) fn arm(&self) -> bool {
        self.plate || self.stopper
    }
}

/// Where a part is placed on the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Placement {
    /// Radius of the part's centre of mass along the arm, m.
    pub radius: f64,
}

/// The rapier world and the handles the plant needs.
pub(crate) struct Scene {
    pub world: PhysicsWorld,
    pub arm: RigidBodyHandle,
    pub part: Option<(RigidBodyHandle, ColliderHandle)>,
    roles: Vec<(ColliderHandle, Role)>,
}

fn surface(builder: ColliderBuilder, friction: f64) -> ColliderBuilder {
    builder
        .density(0.0)
        .friction(friction)
        .friction_combine_rule(CoefficientCombineRule::Max)
        .restitution(0.0)
        .restitution_combine_rule(CoefficientCombineRule::Max)
}

fn v(x: f64, y: f64) -> Vector {
    Vector::new(x, y)
}

impl Scene {
    /// The cell with the arm at rest at `theta0`, rad, and, if `placement` is given, the part
    /// at rest on the plate against the outer stopper.
    pub(crate) fn build(params: &PlantParams, theta0: f64, placement: Option<Placement>) -> Scene {
        let mut world = PhysicsWorld {
            gravity: v(0.0, -params.gravity),
            integration_parameters: params.solver.integration_parameters(),
            narrow_phase: NarrowPhase::with_query_dispatcher(FreshManifolds.chain(DefaultQueryDispatcher)),
            ..PhysicsWorld::default()
        };
        let mut roles = Vec::new();

        let a = &params.arm;
        let mass = MassProperties::new(Vector::ZERO, a.plate_mass(), a.inertia());
        let arm_body = RigidBodyBuilder::dynamic()
            .rotation(theta0)
            .lock_translations()
            .additional_mass_properties(mass)
            .can_sleep(false)
            .allow_fast_rotation(true);
        let arm = world.insert_body(arm_body);
        let plate = ColliderBuilder::cuboid(0.5 * a.length, 0.5 * a.thickness).translation(v(0.0, -0.5 * a.thickness));
        let h = world.insert_collider(surface(plate, a.plate_friction), Some(arm));
        roles.push((h, Role::Plate));

        let mut part = None;
        if let Some(Placement { radius }) = placement {
            let p = &params.part;
            let s = &params.stoppers;
            let outer = radius + 0.5 * p.length + s.outer_clearance + 0.5 * s.width;
            let inner = radius - 0.5 * p.length - s.inner_clearance - 0.5 * s.width;
            for centre in [outer, inner] {
                let stopper =
                    ColliderBuilder::cuboid(0.5 * s.width, 0.5 * s.height).translation(v(centre, 0.5 * s.height));
                let h = world.insert_collider(surface(stopper, s.friction), Some(arm));
                roles.push((h, Role::Stopper));
            }
            let (sn, cs) = theta0.sin_cos();
            let (u, w) = (radius, 0.5 * p.height);
            let body = RigidBodyBuilder::dynamic()
                .translation(v(cs * u - sn * w, sn * u + cs * w))
                .rotation(theta0)
                .can_sleep(false)
                .allow_fast_rotation(true);
            let body = world.insert_body(body);
            let block = ColliderBuilder::cuboid(0.5 * p.length, 0.5 * p.height)
                .mass(p.mass)
                .friction(0.0)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .restitution(p.restitution)
                .restitution_combine_rule(CoefficientCombineRule::Max);
            let collider = world.insert_collider(block, Some(body));
            part = Some((body, collider));
        }

        for (k, nest) in params.nests.iter().enumerate() {
            for h in Self::insert_nest(&mut world, nest) {
                roles.push((h, Role::Nest(k)));
            }
        }
        let floor = ColliderBuilder::cuboid(100.0, 0.05).translation(v(0.0, params.floor_y - 0.05));
        let h = world.insert_collider(surface(floor, params.floor_friction), None);
        roles.push((h, Role::Floor));

        Scene {
            world,
            arm,
            part,
            roles,
        }
    }

    fn insert_nest(world: &mut PhysicsWorld, nest: &NestParams) -> Vec<ColliderHandle> {
        let mut handles = Vec::new();
        for b in nest.boxes() {
            let [x, y] = nest.to_cell(b.centre[0], b.centre[1]);
            let shape = ColliderBuilder::cuboid(b.half[0], b.half[1]).position(Pose::new(v(x, y), nest.angle));
            handles.push(world.insert_collider(surface(shape, nest.friction), None));
        }
        handles
    }

    /// Removes the part (the stoppers stay on the arm).
    pub(crate) fn remove_part(&mut self) {
        if let Some((body, _)) = self.part.take() {
            self.world.remove_body(body);
        }
    }

    /// The least distance between a corner of the part and a top corner of a stopper, m, or
    /// `None` without a part: small only while a corner of the part passes a stopper's edge.
    pub(crate) fn stopper_edge_gap(&self) -> Option<f64> {
        let (_, part) = self.part?;
        let corners = |h: ColliderHandle, top_only: bool| {
            let c = &self.world.colliders[h];
            let e = c.shape().as_cuboid().map(|b| b.half_extents).unwrap_or(Vector::ZERO);
            let pose = *c.position();
            let signs: &[(f64, f64)] = match top_only {
                true => &[(-1.0, 1.0), (1.0, 1.0)],
                false => &[(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)],
            };
            signs
                .iter()
                .map(move |&(a, b)| pose.transform_point(v(a * e.x, b * e.y)))
        };
        let stoppers = self.roles.iter().filter(|(_, r)| *r == Role::Stopper);
        stoppers
            .flat_map(|(h, _)| corners(*h, true))
            .flat_map(|edge| corners(part, false).map(move |corner| (corner - edge).length()))
            .reduce(f64::min)
    }

    /// The surfaces that pushed on the part in the last physics step.
    pub(crate) fn part_contacts(&self) -> PartContacts {
        let mut contacts = PartContacts::default();
        let Some((_, collider)) = self.part else {
            return contacts;
        };
        for pair in self.world.narrow_phase.contact_pairs_with(collider) {
            if pair.total_impulse_magnitude() <= 0.0 {
                continue;
            }
            let other = if pair.collider1 == collider {
                pair.collider2
            } else {
                pair.collider1
            };
            match self.roles.iter().find(|(h, _)| *h == other).map(|(_, r)| *r) {
                Some(Role::Plate) => contacts.plate = true,
                Some(Role::Stopper) => contacts.stopper = true,
                Some(Role::Nest(k)) => contacts.nest = Some(k),
                Some(Role::Floor) => contacts.floor = true,
                None => {}
            }
        }
        contacts
    }
}
