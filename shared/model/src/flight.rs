//! Free flight after release: z = g(u) (eq 11).
//!
//! u = (θ_t, θ̇_t, l_t, t_f): the arm's angle and speed at release, the part's radius on the
//! arm (the radius r of its centre of mass when the arm is level, written l_t in the paper)
//! and the flight time. z = (x, y, φ, ẏ) at t_f, φ being the angle of the part's u axis.
//!
//! [`FlightModel`] is the one interface the planner sees. [`IdealFlight`] is the paper's
//! instantaneous release: the part leaves with the arm's velocity field and spin θ̇_t.

use nalgebra::{Matrix4, Vector4};

/// u of eq (11).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlightParams {
    /// θ_t, arm angle at release, rad.
    pub theta: f64,
    /// θ̇_t, arm speed at release, rad/s.
    pub theta_dot: f64,
    /// l_t, radius of the part's centre of mass along the arm, m.
    pub radius: f64,
    /// t_f, flight time from release to the goal, s.
    pub flight_time: f64,
}

impl FlightParams {
    pub fn to_vector(&self) -> Vector4<f64> {
        Vector4::new(self.theta, self.theta_dot, self.radius, self.flight_time)
    }

    pub fn from_vector(v: &Vector4<f64>) -> Self {
        FlightParams {
            theta: v[0],
            theta_dot: v[1],
            radius: v[2],
            flight_time: v[3],
        }
    }
}

/// A goal z_d = (x, y, φ, ẏ): where the part's centre of mass is, how it is turned and how
/// fast it rises (negative: falls) when it arrives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// φ, rad; matched modulo 2π.
    pub phi: f64,
    /// ẏ, m/s.
    pub y_dot: f64,
}

impl Goal {
    /// Where and how fast the goal is reached, without its orientation.
    pub fn landing_point(&self) -> crate::curve::LandingPoint {
        crate::curve::LandingPoint {
            x: self.x,
            y: self.y,
            y_dot: self.y_dot,
        }
    }

    pub fn to_vector(&self) -> Vector4<f64> {
        Vector4::new(self.x, self.y, self.phi, self.y_dot)
    }

    pub fn from_vector(v: &Vector4<f64>) -> Self {
        Goal {
            x: v[0],
            y: v[1],
            phi: v[2],
            y_dot: v[3],
        }
    }
}

/// z = g(u) and its Jacobian ∂z/∂u.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// z at t_f; φ is not wrapped.
    pub z: Vector4<f64>,
    /// ∂z/∂u, rows (x, y, φ, ẏ), columns (θ_t, θ̇_t, l_t, t_f).
    pub dz_du: Matrix4<f64>,
}

/// A model of what happens from release to the goal. The planner works with any of them.
pub trait FlightModel: Send + Sync {
    /// A short name for logs and plans.
    fn name(&self) -> &'static str;
    /// z = g(u) with its Jacobian.
    fn predict(&self, u: &FlightParams) -> Prediction;
    /// z = g(u) alone, for models whose Jacobian is costly.
    fn value(&self, u: &FlightParams) -> Vector4<f64> {
        self.predict(u).z
    }
    /// z = g(u) with t_f replaced by each of `times` (the flight's path after release), in
    /// their order. Models whose outcome at any time follows one costly computation (the
    /// release's contact phase) do that once.
    fn path(&self, u: &FlightParams, times: &[f64]) -> Vec<Vector4<f64>> {
        times
            .iter()
            .map(|&flight_time| self.value(&FlightParams { flight_time, ..*u }))
            .collect()
    }
    /// How closely g can be solved for: the residual (m, m, rad, m/s) below which its own
    /// numerical roughness dominates. Exact models keep the default.
    fn resolution(&self) -> Vector4<f64> {
        Vector4::repeat(1e-10)
    }
    /// A cheaper, rougher version of the model to trace landing curves with, if there is one:
    /// its crossings of a goal's φ are then solved again under this model.
    fn tracer(&self) -> Option<Box<dyn FlightModel>> {
        None
    }
    /// The braking deceleration after release the model assumes, rad/s², if it depends on one.
    fn braking(&self) -> Option<f64> {
        None
    }
    /// The same model braking at `deceleration` rad/s² instead, if it depends on the braking.
    fn with_braking(&self, _deceleration: f64) -> Option<Box<dyn FlightModel>> {
        None
    }
}

/// The paper's model: instantaneous release, then ballistic flight (eq 11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealFlight {
    /// d, height of the part's centre of mass above the arm surface, m.
    pub d: f64,
    /// g, m/s².
    pub gravity: f64,
}

impl IdealFlight {
    pub fn new(cell: &crate::Cell) -> Self {
        IdealFlight {
            d: cell.part.d,
            gravity: cell.gravity,
        }
    }
}

impl FlightModel for IdealFlight {
    fn name(&self) -> &'static str {
        "ideal"
    }

    fn predict(&self, u: &FlightParams) -> Prediction {
        let (d, g) = (self.d, self.gravity);
        let (th, w, r, t) = (u.theta, u.theta_dot, u.radius, u.flight_time);
        let (s, c) = th.sin_cos();
        // Release state: p0 = R(θ)(r, d), v0 = θ̇ R(θ)(−d, r), φ0 = θ, spin θ̇.
        let (px, py) = (r * c - d * s, r * s + d * c);
        let (ex, ey) = (-d * c - r * s, -d * s + r * c); // v0 / θ̇ = ∂p0/∂θ
        let (vx, vy) = (w * ex, w * ey);
        // (11): ballistic flight for t_f.
        let z = Vector4::new(px + vx * t, py + vy * t - 0.5 * g * t * t, th + w * t, vy - g * t);
        #[rustfmt::skip]
        let dz_du = Matrix4::new(
            ex - w * t * px,  ex * t, c - w * t * s, vx,
            ey + w * t * ex,  ey * t, s + w * t * c, vy - g * t,
            1.0,              t,      0.0,           w,
            w * ex,           ey,     w * c,         -g,
        );
        Prediction { z, dz_du }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        let m = IdealFlight {
            d: 0.015,
            gravity: 9.81,
        };
        for u in [[0.36, 9.32, 0.278, 0.24], [-0.4, 3.0, 0.1, 0.6], [1.2, 12.0, 0.2, 0.05]] {
            let u = Vector4::from(u);
            let p = m.predict(&FlightParams::from_vector(&u));
            for k in 0..4 {
                let h = 1e-6;
                let (mut up, mut um) = (u, u);
                up[k] += h;
                um[k] -= h;
                let fd = (m.predict(&FlightParams::from_vector(&up)).z - m.predict(&FlightParams::from_vector(&um)).z)
                    / (2.0 * h);
                for row in 0..4 {
                    assert!(
                        (p.dz_du[(row, k)] - fd[row]).abs() < 1e-6,
                        "({row},{k}) {} vs {}",
                        p.dz_du[(row, k)],
                        fd[row]
                    );
                }
            }
        }
    }

    #[test]
    fn level_release_is_a_vertical_throw() {
        // At θ = 0 with d = 0 the part moves straight up at θ̇ r and peaks after θ̇ r / g.
        let m = IdealFlight { d: 0.0, gravity: 9.81 };
        let (w, r) = (10.0, 0.2);
        let t = w * r / 9.81;
        let z = m
            .predict(&FlightParams {
                theta: 0.0,
                theta_dot: w,
                radius: r,
                flight_time: t,
            })
            .z;
        assert!((z[0] - r).abs() < 1e-12);
        assert!((z[1] - (w * r).powi(2) / (2.0 * 9.81)).abs() < 1e-12);
        assert!((z[2] - w * t).abs() < 1e-12);
        assert!(z[3].abs() < 1e-12);
    }
}
