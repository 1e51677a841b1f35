//! The rapier world of the cell: the arm with its plate and stoppers, the part, the nests, the
//! pallets, the parts placed in nests, and the floor, and which of them the part touches.
//!
//! Arm frame: origin on the joint axis, first axis along the arm, second axis normal to the
//! plate's top surface, which passes through the joint. The arm is a dynamic body whose
//! translation is locked with its centre of mass on the joint axis, which makes it an exact
//! revolute joint. Every friction coefficient is that of the surface against the part: the
//! part itself has friction 0 and all colliders combine coefficients by their maximum.

use crate::dispatcher::FreshManifolds;
use crate::kinds::PartBody;
use crate::nest::NestParams;
use crate::outline::{Outline, Presentation};
use crate::params::PlantParams;
use rapier2d::dynamics::{CoefficientCombineRule, RigidBodyBuilder, RigidBodyHandle};
use rapier2d::geometry::{ColliderBuilder, ColliderHandle, NarrowPhase, SharedShape};
use rapier2d::math::{Pose, Vector};
use rapier2d::parry::mass_properties::MassProperties;
use rapier2d::parry::query::{DefaultQueryDispatcher, QueryDispatcher};
use rapier2d::pipeline::PhysicsWorld;

/// What a collider is. Nests are numbered flat ([`PlantParams::all_nests`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Role {
    Plate,
    Stopper,
    Nest(usize),
    Floor,
    Pallet(usize),
    Placed(usize),
}

/// Which surfaces pushed on the part during the last physics step (contact impulse > 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct PartContacts {
    pub plate: bool,
    /// The plate's contact impulse on the part, N·s.
    pub plate_impulse: f64,
    pub stopper: bool,
    pub nest: Option<usize>,
    pub floor: bool,
    /// A pallet's body or a placed part.
    pub obstacle: bool,
    /// The least contact distance (negative: penetration) of a touching pallet, placed part
    /// or nest other than the one given to [`Scene::part_contacts`], m.
    pub obstacle_gap: Option<f64>,
}

impl PartContacts {
    /// Does the arm (plate or a stopper) touch the part?
    pub(crate) fn arm(&self) -> bool {
        self.plate || self.stopper
    }
}

/// Where a part is put: on the arm, its centre of mass at `radius` along it, or free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Placement {
    /// On the plate against the outer stopper; `radius` of the centre of mass, m.
    Arm { radius: f64 },
    /// Free at `pose` with velocity (ẋ, ẏ), m/s, and spin, rad/s.
    Free { pose: Pose, velocity: Vector, spin: f64 },
}

/// A part that came to rest in a nest and stays there as a fixed obstacle.
#[derive(Debug, Clone)]
pub(crate) struct PlacedPart {
    /// The flat index of its nest.
    pub nest: usize,
    pub shape: SharedShape,
    pub pose: Pose,
}

/// The rapier world and the handles the plant needs.
pub(crate) struct Scene {
    pub world: PhysicsWorld,
    pub arm: RigidBodyHandle,
    pub part: Option<(RigidBodyHandle, ColliderHandle)>,
    /// The part's outline about its centre of mass (its corners for the stopper's edge).
    pub part_outline: Vec<[f64; 2]>,
    /// The bodies of the placed parts and their nests' flat indices.
    pub placed: Vec<(usize, RigidBodyHandle)>,
    pub(crate) roles: Vec<(ColliderHandle, Role)>,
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

/// Is the outline an axis-aligned rectangle about its centre (the default block)?
fn is_rectangle(outline: &Outline) -> bool {
    let [u0, u1, v0, v1] = outline.bounds();
    outline.vertices.len() == 4
        && outline.vertices.iter().all(|p| {
            ((p[0] - u0).abs() < 1e-12 || (p[0] - u1).abs() < 1e-12)
                && ((p[1] - v0).abs() < 1e-12 || (p[1] - v1).abs() < 1e-12)
        })
}

impl Scene {
    /// The cell with the arm at rest at `theta0`, rad, the placed parts, and, if given, the
    /// part `part` on the plate against the outer stopper or free.
    pub(crate) fn build(
        params: &PlantParams,
        theta0: f64,
        part: Option<(&PartBody, Placement)>,
        placed: &[PlacedPart],
    ) -> Scene {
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

        let mut scene_part = None;
        let mut part_outline = Vec::new();
        if let Some((body, placement)) = part {
            let (pose, velocity, spin) = match placement {
                Placement::Arm { radius } => {
                    let s = &params.stoppers;
                    let (lo, hi) = body.outline.resting_edge();
                    let outer = radius + hi + s.outer_clearance + 0.5 * s.width;
                    let inner = radius + lo - s.inner_clearance - 0.5 * s.width;
                    for centre in [outer, inner] {
                        let stopper = ColliderBuilder::cuboid(0.5 * s.width, 0.5 * s.height)
                            .translation(v(centre, 0.5 * s.height));
                        let h = world.insert_collider(surface(stopper, s.friction), Some(arm));
                        roles.push((h, Role::Stopper));
                    }
                    let (sn, cs) = theta0.sin_cos();
                    let (u, w) = (radius, body.com_height());
                    (
                        Pose::new(v(cs * u - sn * w, sn * u + cs * w), theta0),
                        Vector::ZERO,
                        0.0,
                    )
                }
                Placement::Free { pose, velocity, spin } => (pose, velocity, spin),
            };
            let rb = RigidBodyBuilder::dynamic()
                .pose(pose)
                .linvel(velocity)
                .angvel(spin)
                .can_sleep(false)
                .allow_fast_rotation(true);
            let rb = world.insert_body(rb);
            let shape = if is_rectangle(&body.outline) {
                let [_, hu, _, hv] = body.outline.bounds();
                SharedShape::cuboid(hu, hv)
            } else {
                body.outline.shape()
            };
            let collider = ColliderBuilder::new(shape)
                .mass(body.mass)
                .friction(0.0)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .restitution(body.restitution)
                .restitution_combine_rule(CoefficientCombineRule::Max);
            let collider = world.insert_collider(collider, Some(rb));
            scene_part = Some((rb, collider));
            part_outline = body.outline.vertices.clone();
        }

        for (k, nest) in params.all_nests().iter().enumerate() {
            for h in Self::insert_nest(&mut world, nest) {
                roles.push((h, Role::Nest(k)));
            }
        }
        for (k, pallet) in params.pallets.iter().enumerate() {
            if pallet.outline.is_empty() {
                continue;
            }
            let Ok(outline) = Outline::new(&pallet.outline, Presentation::Upright, "pallet") else {
                continue;
            };
            let body = ColliderBuilder::new(outline.shape()).translation(v(outline.centroid[0], outline.centroid[1]));
            let h = world.insert_collider(surface(body, params.floor_friction), None);
            roles.push((h, Role::Pallet(k)));
        }
        let mut scene = Scene {
            world,
            arm,
            part: scene_part,
            part_outline,
            placed: Vec::new(),
            roles,
        };
        for p in placed {
            scene.insert_placed(p);
        }
        let floor = ColliderBuilder::cuboid(100.0, 0.05).translation(v(0.0, params.floor_y - 0.05));
        let h = scene.world.insert_collider(surface(floor, params.floor_friction), None);
        scene.roles.push((h, Role::Floor));
        scene
    }

    /// Adds the placed part `p` as a fixed body.
    pub(crate) fn insert_placed(&mut self, p: &PlacedPart) {
        let rb = self.world.insert_body(RigidBodyBuilder::fixed().pose(p.pose));
        let c = ColliderBuilder::new(p.shape.clone())
            .friction(0.0)
            .friction_combine_rule(CoefficientCombineRule::Max)
            .restitution(0.0);
        let h = self.world.insert_collider(c, Some(rb));
        self.roles.push((h, Role::Placed(p.nest)));
        self.placed.push((p.nest, rb));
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

    /// The role of collider `h`.
    pub(crate) fn role(&self, h: ColliderHandle) -> Option<Role> {
        self.roles.iter().find(|(c, _)| *c == h).map(|(_, r)| *r)
    }

    /// Turns the part into a fixed obstacle placed in nest `nest` (flat index); the plant
    /// keeps it as its part until the next load.
    pub(crate) fn place_part(&mut self, nest: usize) {
        let Some((body, collider)) = self.part else {
            return;
        };
        let rb = &mut self.world.bodies[body];
        rb.set_linvel(Vector::ZERO, false);
        rb.set_angvel(0.0, false);
        rb.set_body_type(rapier2d::dynamics::RigidBodyType::Fixed, true);
        if let Some(r) = self.roles.iter_mut().find(|(c, _)| *c == collider) {
            r.1 = Role::Placed(nest);
        } else {
            self.roles.push((collider, Role::Placed(nest)));
        }
        self.placed.push((nest, body));
    }

    /// Removes the placed parts of the nests `nests` (flat indices); forgets the part if it is one.
    pub(crate) fn remove_placed(&mut self, nests: &std::ops::Range<usize>) {
        let (gone, kept): (Vec<_>, Vec<_>) = self.placed.iter().partition(|(k, _)| nests.contains(k));
        self.placed = kept;
        for (_, body) in gone {
            if self.part.is_some_and(|(b, _)| b == body) {
                self.part = None;
            }
            self.world.remove_body(body);
        }
    }

    /// Removes the part (the stoppers stay on the arm).
    pub(crate) fn remove_part(&mut self) {
        if let Some((body, _)) = self.part.take() {
            self.world.remove_body(body);
        }
    }

    /// The least distance between a vertex of the part and a top corner of a stopper, m, and
    /// the speed at which that vertex and corner close in, m/s (negative while they draw
    /// apart), or `None` without a part: the distance is small only while a corner of the part
    /// passes a stopper's edge.
    pub(crate) fn stopper_edge_approach(&self) -> Option<(f64, f64)> {
        let (body, part) = self.part?;
        let pose = *self.world.colliders[part].position();
        let rb = &self.world.bodies[body];
        let (vel, w, c) = (rb.linvel(), rb.angvel(), rb.center_of_mass());
        // The arm turns about the joint at the origin.
        let w_arm = self.world.bodies[self.arm].angvel();
        let stoppers = self.roles.iter().filter(|(_, r)| *r == Role::Stopper);
        let edges = stoppers.flat_map(|(h, _)| {
            let c = &self.world.colliders[*h];
            let e = c.shape().as_cuboid().map(|b| b.half_extents).unwrap_or(Vector::ZERO);
            let pose = *c.position();
            [-1.0, 1.0].map(|a| pose.transform_point(v(a * e.x, e.y)))
        });
        // Called every physics step while the part leaves the arm: no allocation.
        edges
            .flat_map(|edge| {
                self.part_outline.iter().map(move |p| {
                    let p = pose.transform_point(v(p[0], p[1]));
                    let d = p - edge;
                    let gap = d.length();
                    let r = p - c;
                    let relative = vel + Vector::new(-w * r.y, w * r.x) - Vector::new(-w_arm * edge.y, w_arm * edge.x);
                    let closing = match gap > 0.0 {
                        true => -d.dot(relative) / gap,
                        false => 0.0,
                    };
                    (gap, closing)
                })
            })
            .reduce(|a, b| if b.0 < a.0 { b } else { a })
    }

    /// The surfaces that pushed on the part in the last physics step; contacts with nest
    /// `target` (flat index) do not count in [`PartContacts::obstacle_gap`].
    pub(crate) fn part_contacts(&self, target: Option<usize>) -> PartContacts {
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
            let role = self.role(other);
            let obstacle = match role {
                Some(Role::Plate) => {
                    contacts.plate = true;
                    contacts.plate_impulse += pair.total_impulse_magnitude();
                    false
                }
                Some(Role::Stopper) => {
                    contacts.stopper = true;
                    false
                }
                Some(Role::Nest(k)) => {
                    contacts.nest = Some(k);
                    Some(k) != target
                }
                Some(Role::Floor) => {
                    contacts.floor = true;
                    false
                }
                Some(Role::Pallet(_) | Role::Placed(_)) => {
                    contacts.obstacle = true;
                    true
                }
                None => false,
            };
            if obstacle {
                let gap = pair
                    .manifolds()
                    .iter()
                    .flat_map(|m| m.points.iter().map(|p| p.dist))
                    .fold(0.0, f64::min);
                contacts.obstacle_gap = Some(contacts.obstacle_gap.map_or(gap, |g: f64| g.min(gap)));
            }
        }
        contacts
    }
}
