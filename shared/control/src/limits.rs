//! The guard every torque passes, whatever the reference asked for.

use throwcell_model::Cell;

/// The torque that may be applied at (θ, θ̇) when `tau` is wanted: clamped to ±τ_max, never
/// accelerating beyond θ̇_max, and braking at full torque as soon as the arm could otherwise
/// not stop before θ_max − `margin` (or θ_min + `margin`). A non-finite request gives 0.
pub fn guard(cell: &Cell, theta: f64, theta_dot: f64, tau: f64, margin: f64) -> f64 {
    let a = &cell.arm;
    let mut tau = if tau.is_finite() {
        tau.clamp(-a.tau_max, a.tau_max)
    } else {
        0.0
    };
    if theta_dot >= a.theta_dot_max && tau > 0.0 || theta_dot <= -a.theta_dot_max && tau < 0.0 {
        tau = 0.0;
    }
    // Deceleration the arm is sure of at full torque (gravity of arm and part against it).
    let inertia = a.inertia + cell.part.inertia + cell.part.mass * cell.radius_max().powi(2);
    let gravity = (a.mass * a.com_offset.abs() + cell.part.mass * cell.radius_max()) * cell.gravity;
    let decel = ((a.tau_max - gravity) / inertia).max(1.0);
    let stop = theta_dot * theta_dot.abs() / (2.0 * decel);
    if theta_dot > 0.0 && theta + stop >= a.theta_max - margin {
        tau = -a.tau_max;
    } else if theta_dot < 0.0 && theta + stop <= a.theta_min + margin {
        tau = a.tau_max;
    }
    tau
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamps_and_refuses_to_overspeed_or_overrun() {
        let c = Cell::paper();
        assert_eq!(guard(&c, 0.0, 0.0, 100.0, 0.05), c.arm.tau_max);
        assert_eq!(guard(&c, 0.0, 0.0, f64::NAN, 0.05), 0.0);
        assert_eq!(guard(&c, 0.0, c.arm.theta_dot_max + 0.1, 5.0, 0.05), 0.0);
        // Fast towards the upper limit: full braking.
        assert_eq!(guard(&c, 1.4, 10.0, 5.0, 0.05), -c.arm.tau_max);
        assert_eq!(guard(&c, -1.4, -10.0, -5.0, 0.05), c.arm.tau_max);
        // A throw's release state is far from the limit: untouched.
        assert_eq!(guard(&c, 0.36, 9.3, -15.0, 0.05), -15.0);
    }
}
