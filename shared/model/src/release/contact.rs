//! The contact phase: the part between plate and stoppers while the arm brakes.
//!
//! Arm frame: origin on the joint, u along the arm, w normal to the plate's top surface.
//! The part is a rigid convex polygon (the convex hull of its outline). Contacts are stiff
//! springs with a depth-faded damper, f_n = k δ − c v_n min(1, δ/δ_0) ≥ 0, and Coulomb friction
//! regularised below 1 mm/s of slip:
//! - every vertex of the part below the plate (w < 0);
//! - every vertex inside a stopper below its rounded edge, pushed straight out of its face;
//! - each stopper's rounded top edge (a disk of radius ρ) against the nearest point of the part.
//!
//! The arm is driven, not simulated: it follows θ̈ = −β from (θ_t, θ̇_t) until it stops,
//! which is what the servo commands. The part's state is integrated in the cell frame by
//! semi-implicit Euler with a fixed step, split into finer parts while a corner of the part is
//! at a stopper's rounded edge: the corner rolls off that edge within a step or two, and on
//! the plain step grid the impulse of that last contact jumps with where the grid falls (a
//! sawtooth of about 0.3° of φ, repeating every 0.02 rad/s of θ̇_t); split, it stays a
//! hundredth of that.

use super::{ReleaseError, ReleaseParams, Separation};
use crate::cell::Cell;

/// Slip speed below which friction is proportional to slip, m/s.
const SLIP_REGULARISATION: f64 = 1e-3;
/// Steps in which a vertex of the part comes within this distance of a stopper's rounded edge
/// are integrated in [`SUBSTEPS`] parts, m: a corner rolls off the edge within a step or two.
const EDGE_MARGIN: f64 = 5e-5;
/// Parts of such a step.
pub const SUBSTEPS: usize = 16;
/// Depth over which a contact's damping fades in, m.
const DAMPING_DEPTH: f64 = 1e-6;

/// The part's state in the cell frame: centre of mass, orientation of its u axis and their rates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PartBody {
    pub x: f64,
    pub y: f64,
    pub phi: f64,
    pub vx: f64,
    pub vy: f64,
    pub omega: f64,
}

/// Everything the contact phase needs, fixed for one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactPhase {
    mass: f64,
    inertia: f64,
    d: f64,
    l_a: f64,
    l_b: f64,
    pub(super) gravity: f64,
    /// The part's convex hull about its centre of mass, counter-clockwise, part frame.
    hull: Vec<[f64; 2]>,
    params: ReleaseParams,
    /// β, rad/s².
    pub(super) braking: f64,
    /// Parts of a step near a stopper's edge: [`SUBSTEPS`], or 1 for the plain step grid.
    pub(super) substeps: usize,
    stiffness: f64,
    damping: f64,
}

/// Most vertices of a part's convex hull.
pub const MAX_VERTICES: usize = 16;

/// An angle with its sine and cosine, turned by small steps without evaluating them anew.
#[derive(Debug, Clone, Copy)]
struct Angle {
    value: f64,
    sin: f64,
    cos: f64,
}

impl Angle {
    fn new(value: f64) -> Self {
        let (sin, cos) = value.sin_cos();
        Angle { value, sin, cos }
    }

    /// Turns to `value`, at most a few 1e-4 rad on: a rotation whose sine and cosine are their
    /// series to the fifth power of the step, exact to rounding for such steps.
    fn turn_to(&mut self, value: f64) {
        let d = value - self.value;
        let d2 = d * d;
        let (s, c) = (
            d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0)),
            1.0 - d2 / 2.0 * (1.0 - d2 / 12.0),
        );
        (self.sin, self.cos) = (self.sin * c + self.cos * s, self.cos * c - self.sin * s);
        self.value = value;
    }
}

/// The arm at one instant.
#[derive(Debug, Clone, Copy)]
struct ArmNow {
    theta_dot: f64,
    sin: f64,
    cos: f64,
}

/// The part seen from the arm at one instant.
struct Relative {
    /// Centre of mass, arm frame.
    com: [f64; 2],
    /// Its velocity relative to the arm frame.
    com_vel: [f64; 2],
    /// α̇ = ω − θ̇.
    alpha_dot: f64,
}

/// One stopper, arm frame.
struct Stopper {
    /// u of the face that holds the part.
    face: f64,
    /// Direction the face pushes the part along u: −1 for the outer stopper, +1 for the inner.
    outward: f64,
    /// Centre of the rounded top edge on the part's side.
    edge: [f64; 2],
}

/// Sums of the contact forces of one step.
#[derive(Clone, Copy, Default)]
struct Wrench {
    force: [f64; 2],
    torque: f64,
    touching: bool,
    outer_stopper: f64,
    /// Is a vertex within [`EDGE_MARGIN`] of a stopper's rounded edge?
    near_edge: bool,
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

impl ContactPhase {
    pub(super) fn new(
        cell: &Cell,
        outline: &[[f64; 2]],
        params: &ReleaseParams,
        braking: f64,
    ) -> Result<Self, ReleaseError> {
        let hull = convex_hull(outline);
        if hull.len() > MAX_VERTICES {
            return Err(ReleaseError::TooManyVertices(hull.len()));
        }
        let m = cell.part.mass;
        let omega = 2.0 * std::f64::consts::PI * params.contact_frequency;
        let stiffness = m * omega * omega;
        Ok(ContactPhase {
            mass: m,
            inertia: cell.part.inertia,
            d: cell.part.d,
            l_a: cell.part.l_a,
            l_b: cell.part.l_b,
            gravity: cell.gravity,
            hull,
            params: params.clone(),
            braking,
            substeps: SUBSTEPS,
            stiffness,
            damping: 2.0 * (stiffness * m).sqrt(),
        })
    }

    /// The arm's angle and speed `t` s after release from (θ_t, θ̇_t): braking at β until it stops.
    fn arm(&self, theta_t: f64, theta_dot_t: f64, t: f64) -> (f64, f64) {
        let a = -self.braking * theta_dot_t.signum();
        let t = t.min(theta_dot_t.abs() / self.braking);
        (theta_t + theta_dot_t * t + 0.5 * a * t * t, theta_dot_t + a * t)
    }

    /// The part in the grasp at release: at rest on the plate at `radius`, moving with the arm.
    pub(super) fn grasped(&self, theta: f64, theta_dot: f64, radius: f64) -> PartBody {
        let (s, c) = theta.sin_cos();
        let (x, y) = (c * radius - s * self.d, s * radius + c * self.d);
        PartBody {
            x,
            y,
            phi: theta,
            vx: -theta_dot * y,
            vy: theta_dot * x,
            omega: theta_dot,
        }
    }

    /// Integrates from the grasp at release until the part has been free for the quiet time.
    pub(super) fn run(&self, theta_t: f64, theta_dot_t: f64, radius: f64) -> Separation {
        // One loop for each, so that the plain grid's carries no test for split steps.
        if self.substeps > 1 {
            self.integrate::<true>(theta_t, theta_dot_t, radius)
        } else {
            self.integrate::<false>(theta_t, theta_dot_t, radius)
        }
    }

    /// [`Self::run`], splitting steps near a stopper's edge if `SPLIT`.
    fn integrate<const SPLIT: bool>(&self, theta_t: f64, theta_dot_t: f64, radius: f64) -> Separation {
        let p = &self.params;
        let dt = p.step;
        let mut body = self.grasped(theta_t, theta_dot_t, radius);
        // The arm's θ and the part's φ, with their sines and cosines.
        let mut angles = [Angle::new(theta_t), Angle::new(body.phi)];
        let (mut t, mut last_contact, mut stopper_impulse) = (0.0, 0.0, 0.0);
        let max_steps = (p.max_contact_time / dt).ceil() as usize;
        let quiet_steps = (p.quiet_time / dt).ceil() as usize;
        let mut quiet = 0;
        for _ in 0..max_steps {
            let w = self.advance::<SPLIT>(&mut body, &mut angles, radius, theta_t, theta_dot_t, t, dt);
            t += dt;
            stopper_impulse += w.outer_stopper * dt;
            if w.touching {
                last_contact = t;
                quiet = 0;
            } else {
                quiet += 1;
                if quiet >= quiet_steps {
                    return Separation {
                        time: last_contact,
                        separated: true,
                        body,
                        body_time: t,
                        stopper_impulse,
                    };
                }
            }
        }
        Separation {
            time: last_contact,
            separated: false,
            body,
            body_time: t,
            stopper_impulse,
        }
    }

    /// Advances `body` by one step of `dt` from time `t`, in [`SUBSTEPS`] equal parts if
    /// `SPLIT` while a vertex of the part is near a stopper's rounded edge; returns the contact
    /// forces averaged over the step. `angles` are the arm's θ and the part's φ, kept up.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn advance<const SPLIT: bool>(
        &self,
        body: &mut PartBody,
        angles: &mut [Angle; 2],
        radius: f64,
        theta_t: f64,
        theta_dot_t: f64,
        t: f64,
        dt: f64,
    ) -> Wrench {
        let first = self.wrench_at::<SPLIT>(body, angles, radius, theta_t, theta_dot_t, t);
        if SPLIT && first.near_edge {
            return self.split_step(body, angles, radius, theta_t, theta_dot_t, t, dt, first);
        }
        self.euler(body, angles, &first, dt);
        first
    }

    /// [`Self::advance`]'s step in [`SUBSTEPS`] parts, the first's wrench already known.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn split_step(
        &self,
        body: &mut PartBody,
        angles: &mut [Angle; 2],
        radius: f64,
        theta_t: f64,
        theta_dot_t: f64,
        t: f64,
        dt: f64,
        first: Wrench,
    ) -> Wrench {
        let n = self.substeps;
        let h = dt / n as f64;
        let mut step = Wrench::default();
        for k in 0..n {
            let w = if k == 0 {
                first
            } else {
                self.wrench_at::<true>(body, angles, radius, theta_t, theta_dot_t, t + h * k as f64)
            };
            self.euler(body, angles, &w, h);
            step.touching |= w.touching;
            step.outer_stopper += w.outer_stopper / n as f64;
        }
        step
    }

    /// The contact forces on the part at time `t`, the arm's angle in `angles` turned to then.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn wrench_at<const WATCH: bool>(
        &self,
        body: &PartBody,
        angles: &mut [Angle; 2],
        radius: f64,
        theta_t: f64,
        theta_dot_t: f64,
        t: f64,
    ) -> Wrench {
        let (theta, theta_dot) = self.arm(theta_t, theta_dot_t, t);
        angles[0].turn_to(theta);
        let arm = ArmNow {
            theta_dot,
            sin: angles[0].sin,
            cos: angles[0].cos,
        };
        self.wrench::<WATCH>(body, &angles[1], radius, arm)
    }

    /// One semi-implicit Euler step of `dt` under gravity and the arm-frame wrench `w`, the
    /// arm at `angles[0]`; turns `angles[1]` with φ.
    #[inline]
    fn euler(&self, body: &mut PartBody, angles: &mut [Angle; 2], w: &Wrench, dt: f64) {
        let (sin, cos) = (angles[0].sin, angles[0].cos);
        let (fx, fy) = (cos * w.force[0] - sin * w.force[1], sin * w.force[0] + cos * w.force[1]);
        body.vx += fx / self.mass * dt;
        body.vy += (fy / self.mass - self.gravity) * dt;
        body.omega += w.torque / self.inertia * dt;
        body.x += body.vx * dt;
        body.y += body.vy * dt;
        body.phi += body.omega * dt;
        angles[1].turn_to(body.phi);
    }

    /// The part relative to the arm.
    fn relative(&self, body: &PartBody, arm: ArmNow) -> Relative {
        let (s, c) = (arm.sin, arm.cos);
        let com = [c * body.x + s * body.y, -s * body.x + c * body.y];
        // Velocity relative to the arm's material point under the centre of mass: v − θ̇ ẑ × X.
        let (rx, ry) = (body.vx + arm.theta_dot * body.y, body.vy - arm.theta_dot * body.x);
        Relative {
            com,
            com_vel: [c * rx + s * ry, -s * rx + c * ry],
            alpha_dot: body.omega - arm.theta_dot,
        }
    }

    /// The sum of every contact force on the part, arm frame, and its moment about the centre of mass.
    fn wrench<const WATCH: bool>(&self, body: &PartBody, phi: &Angle, radius: f64, arm: ArmNow) -> Wrench {
        let p = &self.params;
        let rel = self.relative(body, arm);
        // The part's orientation relative to the arm, α = φ − θ.
        let (sa, ca) = (
            phi.sin * arm.cos - phi.cos * arm.sin,
            phi.cos * arm.cos + phi.sin * arm.sin,
        );
        let mut vertices = [[0.0; 2]; MAX_VERTICES];
        let n = self.hull.len();
        for (q, h) in vertices.iter_mut().zip(&self.hull) {
            *q = [rel.com[0] + ca * h[0] - sa * h[1], rel.com[1] + sa * h[0] + ca * h[1]];
        }
        let vertices = &vertices[..n];
        let mut w = Wrench::default();
        for &q in vertices {
            if q[1] < 0.0 {
                self.push(&mut w, &rel, q, [0.0, 1.0], -q[1], p.plate_friction);
            }
        }
        if p.stopper_height <= 0.0 {
            return w;
        }
        for stopper in self.stoppers(radius) {
            let (f_vertices, touched) = self.stopper_vertices::<WATCH>(&mut w, &rel, vertices, &stopper);
            let f_edges = if touched || self.near(vertices, &stopper) {
                self.stopper_edge(&mut w, &rel, vertices, &stopper)
            } else {
                0.0
            };
            if stopper.outward < 0.0 {
                w.outer_stopper += f_vertices + f_edges;
            }
        }
        w
    }

    /// The outer and the inner stopper of a part at `radius`.
    fn stoppers(&self, radius: f64) -> [Stopper; 2] {
        let p = &self.params;
        let (h, rho) = (p.stopper_height, p.stopper_edge_radius);
        let outer = radius + self.l_a + p.outer_clearance;
        let inner = radius - self.l_b - p.inner_clearance;
        [
            Stopper {
                face: outer,
                outward: -1.0,
                edge: [outer + rho, h - rho],
            },
            Stopper {
                face: inner,
                outward: 1.0,
                edge: [inner - rho, h - rho],
            },
        ]
    }

    /// Is any vertex within the stopper's reach (its width, and a margin above its top)?
    fn near(&self, vertices: &[[f64; 2]], s: &Stopper) -> bool {
        let p = &self.params;
        let reach = p.stopper_width + p.stopper_edge_radius;
        vertices
            .iter()
            .any(|q| (q[0] - s.face).abs() < reach && q[1] < p.stopper_height + reach)
    }

    /// Vertices of the part inside a stopper: below its rounded edge pushed out of its face,
    /// beside the edge pushed away from the edge's centre. Returns the normal force and
    /// whether any vertex touched; marks the wrench if a vertex is near the edge.
    fn stopper_vertices<const WATCH: bool>(
        &self,
        w: &mut Wrench,
        rel: &Relative,
        vertices: &[[f64; 2]],
        s: &Stopper,
    ) -> (f64, bool) {
        let p = &self.params;
        let rho = p.stopper_edge_radius;
        let (mut force, mut touched) = (0.0, false);
        let near = rho + EDGE_MARGIN;
        // Only a phase that splits steps (`WATCH`) needs to know.
        let mut watch = WATCH;
        for &q in vertices {
            if watch {
                let d = sub(q, s.edge);
                w.near_edge |= dot(d, d) < near * near;
                watch = !w.near_edge;
            }
            let depth = (q[0] - s.face) * -s.outward;
            if depth <= 0.0 || depth >= p.stopper_width {
                continue;
            }
            if q[1] < s.edge[1] {
                force += self.push(w, rel, q, [s.outward, 0.0], depth, p.stopper_friction);
                touched = true;
            } else {
                let d = sub(q, s.edge);
                let dist = dot(d, d).sqrt();
                if dist < rho && dist > 0.0 {
                    force += self.push(w, rel, q, [d[0] / dist, d[1] / dist], rho - dist, p.stopper_friction);
                    touched = true;
                }
            }
        }
        (force, touched)
    }

    /// The stopper's rounded edge against the inside of the part's sides (their ends are
    /// vertices, handled by [`Self::stopper_vertices`]). Returns the normal force.
    #[inline(always)]
    fn stopper_edge(&self, w: &mut Wrench, rel: &Relative, vertices: &[[f64; 2]], s: &Stopper) -> f64 {
        let p = &self.params;
        let rho = p.stopper_edge_radius;
        let c = s.edge;
        let n = vertices.len();
        let (mut inside, mut least_in, mut in_normal) = (true, f64::INFINITY, [0.0; 2]);
        let mut force = 0.0;
        for k in 0..n {
            let (a, b) = (vertices[k], vertices[(k + 1) % n]);
            let e = sub(b, a);
            let len2 = dot(e, e);
            let ac = sub(c, a);
            let side = cross(e, ac); // < 0: c on the outer side of a counter-clockwise edge
            if side < 0.0 {
                inside = false;
            } else {
                let len = len2.sqrt();
                if side / len < least_in {
                    least_in = side / len;
                    in_normal = [-e[1] / len, e[0] / len];
                }
            }
            let t = dot(ac, e) / len2;
            if side < 0.0 && t > 0.0 && t < 1.0 {
                let q = [a[0] + t * e[0], a[1] + t * e[1]];
                let d = sub(q, c);
                let dist2 = dot(d, d);
                if dist2 < rho * rho {
                    let dist = dist2.sqrt();
                    force += self.push(w, rel, q, [d[0] / dist, d[1] / dist], rho - dist, p.stopper_friction);
                }
            }
        }
        if inside {
            // The edge's centre is inside the part: push it out through the nearest side.
            force += self.push(
                w,
                rel,
                c,
                [-in_normal[0], -in_normal[1]],
                rho + least_in,
                p.stopper_friction,
            );
        }
        force
    }

    /// Adds the force of one contact at `q` (arm frame) pushing the part along `normal` with
    /// penetration `depth`; returns the normal force.
    fn push(&self, w: &mut Wrench, rel: &Relative, q: [f64; 2], normal: [f64; 2], depth: f64, mu: f64) -> f64 {
        let r = sub(q, rel.com);
        // Slip velocity of the part's point at q relative to the arm.
        let v = [
            rel.com_vel[0] - rel.alpha_dot * r[1],
            rel.com_vel[1] + rel.alpha_dot * r[0],
        ];
        let v_n = dot(v, normal);
        let f_n = (self.stiffness * depth - self.damping * v_n * (depth / DAMPING_DEPTH).min(1.0)).max(0.0);
        if f_n == 0.0 {
            return 0.0;
        }
        let tangent = [-normal[1], normal[0]];
        let f_t = -mu * f_n * (dot(v, tangent) / SLIP_REGULARISATION).clamp(-1.0, 1.0);
        let f = [f_n * normal[0] + f_t * tangent[0], f_n * normal[1] + f_t * tangent[1]];
        w.force[0] += f[0];
        w.force[1] += f[1];
        w.torque += cross(r, f);
        w.touching = true;
        f_n
    }
}

/// Convex hull, counter-clockwise (Andrew's monotone chain).
fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        for &q in &p {
            while hull.len() >= start + 2
                && cross(
                    sub(hull[hull.len() - 1], hull[hull.len() - 2]),
                    sub(q, hull[hull.len() - 2]),
                ) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
        if pass == 0 {
            p.reverse();
        }
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_t_is_its_outer_trapezoid() {
        let t = [
            [-0.03, 0.0],
            [0.03, 0.0],
            [0.03, 0.01],
            [0.005, 0.01],
            [0.005, 0.05],
            [-0.005, 0.05],
            [-0.005, 0.01],
            [-0.03, 0.01],
        ];
        let hull = convex_hull(&t);
        assert_eq!(hull.len(), 6, "{hull:?}");
        let area: f64 = (0..hull.len())
            .map(|k| cross(hull[k], hull[(k + 1) % hull.len()]))
            .sum();
        assert!(area > 0.0, "counter-clockwise");
    }

    #[test]
    fn an_angle_turned_in_small_steps_keeps_its_sine_and_cosine() {
        let mut a = Angle::new(0.3);
        for k in 1..=20_000 {
            a.turn_to(0.3 + 2.5e-4 * k as f64 - 1e-9 * (k * k) as f64);
        }
        let (s, c) = a.value.sin_cos();
        assert!(
            (a.sin - s).abs() < 1e-12 && (a.cos - c).abs() < 1e-12,
            "{a:?} vs {s} {c}"
        );
    }

    /// The arm level and still.
    const STILL: ArmNow = ArmNow {
        theta_dot: 0.0,
        sin: 0.0,
        cos: 1.0,
    };

    /// A frictionless stopper whose flat face covers the part's whole outer side pushes it
    /// through the height of its centre of mass: no torque.
    #[test]
    fn frictionless_stopper_centred_on_the_com_gives_no_torque() {
        let cell = Cell::paper();
        let params = ReleaseParams {
            stopper_height: 0.0302,
            stopper_friction: 0.0,
            plate_friction: 0.0,
            ..ReleaseParams::default()
        };
        let block = [[-0.03, -0.015], [0.03, -0.015], [0.03, 0.015], [-0.03, 0.015]];
        let phase = ContactPhase::new(&cell, &block, &params, 250.0).unwrap();
        let radius = 0.25;
        // The part lifted 0.1 mm off the plate and pressed 1 µm into the outer stopper, arm level and still.
        let body = PartBody {
            x: radius + 1e-6,
            y: 0.015 + 1e-4,
            ..PartBody::default()
        };
        let w = phase.wrench::<false>(&body, &Angle::new(body.phi), radius, STILL);
        assert!(w.touching && w.force[0] < 0.0, "{:?}", w.force);
        assert!(w.force[1].abs() < 1e-12 * w.force[0].abs());
        assert!(w.torque.abs() < 1e-12 * w.force[0].abs(), "torque {}", w.torque);
        // A short stopper pushes only low on the part: the torque turns it clockwise.
        let low = ContactPhase::new(
            &cell,
            &block,
            &ReleaseParams {
                stopper_height: 0.002,
                ..params
            },
            250.0,
        )
        .unwrap();
        let w = low.wrench::<false>(&body, &Angle::new(body.phi), radius, STILL);
        assert!(w.torque < 0.0, "torque {}", w.torque);
    }
}
