//! The dynamic grasp (eqs 1–3), the arm torque (eq 20) and the torque that braking after
//! release needs.
//!
//! The part rests on the arm with its centre of mass at radius r along the arm and height d
//! above it, and moves with the arm. For an arm state (θ, θ̇, θ̈):
//!
//! - N   = m r θ̈ − m d θ̇² + m g cθ                                                   (1)
//! - M_A = (J − m l_A r + m d²) θ̈ + (m l_A d + m d r) θ̇² − m l_A g cθ − m d g sθ       (2)
//! - M_B = (J + m l_B r + m d²) θ̈ + (−m l_B d + m d r) θ̇² + m l_B g cθ − m d g sθ      (3)
//! - τ   = J_R θ̈ + h,  h = (J + m(r² + d²)) θ̈ + b θ̇ + m g (r cθ − d sθ) + m_R g e cθ  (20)
//!
//! where the part's own inertia about the pivot and the gravity torques of part and arm
//! (arm mass m_R, centre of mass at e along the arm) and viscous friction b make up h.
//! All functions are allocation-free and safe in a control loop.

use crate::cell::Cell;

/// The loads at one instant: the grasp's N, M_A, M_B and the arm's τ.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    /// N, normal force of the arm on the part, N (eq 1).
    pub n: f64,
    /// M_A, reaction moment about the outer vertex A, N·m (eq 2).
    pub m_a: f64,
    /// M_B, reaction moment about the inner vertex B, N·m (eq 3).
    pub m_b: f64,
    /// τ, joint torque, N·m (eq 20).
    pub tau: f64,
}

/// ∂(N, M_A, M_B, τ)/∂(θ, θ̇, θ̈, r): row per load, column per argument.
pub type LoadsJacobian = [[f64; 4]; 4];

/// Loads with the part on the arm at radius `r`, for the arm state (θ, θ̇, θ̈).
pub fn loads(cell: &Cell, theta: f64, theta_dot: f64, theta_ddot: f64, r: f64) -> Loads {
    loads_with_jacobian(cell, theta, theta_dot, theta_ddot, r).0
}

/// Loads and their analytic partial derivatives.
pub fn loads_with_jacobian(cell: &Cell, theta: f64, theta_dot: f64, theta_ddot: f64, r: f64) -> (Loads, LoadsJacobian) {
    let p = &cell.part;
    let a = &cell.arm;
    let (m, j, d, la, lb, g) = (p.mass, p.inertia, p.d, p.l_a, p.l_b, cell.gravity);
    let (s, c) = theta.sin_cos();
    let w2 = theta_dot * theta_dot;

    // (1)
    let n = m * r * theta_ddot - m * d * w2 + m * g * c;
    let dn = [-m * g * s, -2.0 * m * d * theta_dot, m * r, m * theta_ddot];

    // (2)
    let ia = j - m * la * r + m * d * d;
    let ka = m * la * d + m * d * r;
    let m_a = ia * theta_ddot + ka * w2 - m * la * g * c - m * d * g * s;
    let dma = [
        m * la * g * s - m * d * g * c,
        2.0 * ka * theta_dot,
        ia,
        -m * la * theta_ddot + m * d * w2,
    ];

    // (3)
    let ib = j + m * lb * r + m * d * d;
    let kb = -m * lb * d + m * d * r;
    let m_b = ib * theta_ddot + kb * w2 + m * lb * g * c - m * d * g * s;
    let dmb = [
        -m * lb * g * s - m * d * g * c,
        2.0 * kb * theta_dot,
        ib,
        m * lb * theta_ddot + m * d * w2,
    ];

    // (20)
    let inertia = a.inertia + j + m * (r * r + d * d);
    let arm_gravity = a.mass * g * a.com_offset;
    let tau = inertia * theta_ddot + a.viscous_friction * theta_dot + m * g * (r * c - d * s) + arm_gravity * c;
    let dtau = [
        m * g * (-r * s - d * c) - arm_gravity * s,
        a.viscous_friction,
        inertia,
        2.0 * m * r * theta_ddot + m * g * c,
    ];

    (Loads { n, m_a, m_b, tau }, [dn, dma, dmb, dtau])
}

/// Torque of the bare arm, after the part has left it (eq 20 with h of the arm alone).
pub fn arm_torque(cell: &Cell, theta: f64, theta_dot: f64, theta_ddot: f64) -> f64 {
    let a = &cell.arm;
    a.inertia * theta_ddot + a.viscous_friction * theta_dot + a.mass * cell.gravity * a.com_offset * theta.cos()
}

/// Normal force just after the arm switches to `theta_ddot` at release: the part separates
/// from the arm only where this is negative (eq 1 with the braking acceleration).
pub fn separation_force(cell: &Cell, theta: f64, theta_dot: f64, theta_ddot: f64, r: f64) -> f64 {
    let p = &cell.part;
    p.mass * (r * theta_ddot - p.d * theta_dot * theta_dot + cell.gravity * theta.cos())
}

/// Torque that braking at `deceleration` (rad/s²) after release needs in the worst case, N·m: the part still on the
/// arm at the plate's end, gravity of arm and part at their largest.
pub fn braking_torque_needed(cell: &Cell, deceleration: f64) -> f64 {
    let p = &cell.part;
    let r = cell.radius_max();
    let inertia = cell.arm.inertia + p.inertia + p.mass * (r * r + p.d * p.d);
    let gravity = (cell.arm.mass * cell.arm.com_offset.abs() + p.mass * r.hypot(p.d)) * cell.gravity;
    inertia * deceleration + gravity
}

/// The hardest braking within `fraction` of τ_max, rad/s².
pub fn hardest_braking(cell: &Cell, fraction: f64) -> f64 {
    let gravity = braking_torque_needed(cell, 0.0);
    (fraction * cell.arm.tau_max - gravity) / (braking_torque_needed(cell, 1.0) - gravity)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell() -> Cell {
        let mut c = Cell::paper();
        // Exercise every term of h.
        c.arm.com_offset = 0.02;
        c.arm.viscous_friction = 0.01;
        c
    }

    /// An independent derivation: Newton–Euler for the part as a free body in the world frame,
    /// with its centre-of-mass acceleration taken by finite differences of its position along
    /// θ(t) = θ + θ̇ t + ½ θ̈ t². The contact forces are whatever makes the part follow the arm.
    fn newton_euler(c: &Cell, th: f64, w: f64, al: f64, r: f64) -> (f64, f64, f64, f64) {
        let p = &c.part;
        let pos = |t: f64| {
            let a = th + w * t + 0.5 * al * t * t;
            let (s, co) = a.sin_cos();
            [r * co - p.d * s, r * s + p.d * co]
        };
        let h = 1e-4;
        let (pm, p0, pp) = (pos(-h), pos(0.0), pos(h));
        let acc = [
            (pp[0] - 2.0 * p0[0] + pm[0]) / (h * h),
            (pp[1] - 2.0 * p0[1] + pm[1]) / (h * h),
        ];
        // Net contact force F = m (a − g⃗); net moment about the centre of mass = J θ̈.
        let f = [p.mass * acc[0], p.mass * (acc[1] + c.gravity)];
        let (s, co) = th.sin_cos();
        let normal = [-s, co];
        let along = [co, s];
        let n = f[0] * normal[0] + f[1] * normal[1];
        // Moment about a point q of all contact forces = J θ̈ + (p_cm − q) × F.
        let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
        let vertex = |u: f64| [r * co + u * along[0], r * s + u * along[1]];
        let about = |q: [f64; 2]| p.inertia * al + cross([p0[0] - q[0], p0[1] - q[1]], f);
        let m_a = about(vertex(p.l_a));
        let m_b = about(vertex(-p.l_b));
        // Joint torque: the arm's own J_R θ̈, friction and gravity, plus the moment the part
        // exerts on the arm (the reaction to the contact forces' moment about the pivot).
        let part_moment = about([0.0, 0.0]);
        let tau = arm_torque(c, th, w, al) + part_moment;
        (n, m_a, m_b, tau)
    }

    #[test]
    fn eqs_1_to_3_and_20_agree_with_newton_euler() {
        let c = cell();
        for &(th, w, al, r) in &[
            (0.0, 0.0, 0.0, 0.2),
            (0.35, 9.3, -40.0, 0.278),
            (-0.6, 2.0, 120.0, 0.15),
            (1.2, 11.0, 300.0, 0.05),
        ] {
            let l = loads(&c, th, w, al, r);
            let (n, ma, mb, tau) = newton_euler(&c, th, w, al, r);
            assert!((l.n - n).abs() < 1e-5, "N {} vs {}", l.n, n);
            assert!((l.m_a - ma).abs() < 1e-6, "M_A {} vs {}", l.m_a, ma);
            assert!((l.m_b - mb).abs() < 1e-6, "M_B {} vs {}", l.m_b, mb);
            assert!((l.tau - tau).abs() < 1e-5, "tau {} vs {}", l.tau, tau);
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let c = cell();
        let x = [0.3, 7.0, 55.0, 0.21];
        let (_, jac) = loads_with_jacobian(&c, x[0], x[1], x[2], x[3]);
        for k in 0..4 {
            let h = 1e-6 * (1.0 + x[k].abs());
            let (mut xp, mut xm) = (x, x);
            xp[k] += h;
            xm[k] -= h;
            let lp = loads(&c, xp[0], xp[1], xp[2], xp[3]);
            let lm = loads(&c, xm[0], xm[1], xm[2], xm[3]);
            let fd = [
                (lp.n - lm.n) / (2.0 * h),
                (lp.m_a - lm.m_a) / (2.0 * h),
                (lp.m_b - lm.m_b) / (2.0 * h),
                (lp.tau - lm.tau) / (2.0 * h),
            ];
            for row in 0..4 {
                let tol = 1e-6 * (1.0 + fd[row].abs());
                assert!(
                    (jac[row][k] - fd[row]).abs() < tol,
                    "row {row} col {k}: {} vs {}",
                    jac[row][k],
                    fd[row]
                );
            }
        }
    }

    #[test]
    fn resting_part_is_held_by_its_weight() {
        let c = Cell::paper();
        let l = loads(&c, 0.0, 0.0, 0.0, 0.2);
        assert!((l.n - c.part.mass * c.gravity).abs() < 1e-12);
        // At rest on a level arm it leans on neither vertex: M_A < 0 < M_B.
        assert!(l.m_a < 0.0 && l.m_b > 0.0);
    }

    #[test]
    fn braking_beyond_about_28_rad_s2_separates_the_paper_block() {
        let c = Cell::paper();
        let (th, w, r) = (0.36, 9.32, 0.278);
        assert!(separation_force(&c, th, w, -25.0, r) > 0.0);
        assert!(separation_force(&c, th, w, -32.0, r) < 0.0);
    }
}
