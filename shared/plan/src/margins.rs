//! The six margins of eq (21), and the dense check of the constraints between knots.

use crate::bspline::BSpline;
use serde::Serialize;
use throwcell_model::{grasp, Cell};

/// d = (ΔN, ΔM_A, ΔM_B, Δθ, Δθ̇, Δτ) of eq (21): how far each constraint (4)–(9) is from its bound.
/// ΔM_A is ≤ 0 like M_A; the others are ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Margins {
    /// ΔN, N: N ≥ ΔN.
    #[serde(rename = "N")]
    pub n: f64,
    /// ΔM_A, N·m: M_A ≤ ΔM_A.
    #[serde(rename = "MA")]
    pub m_a: f64,
    /// ΔM_B, N·m: M_B ≥ ΔM_B.
    #[serde(rename = "MB")]
    pub m_b: f64,
    /// Δθ, rad: θ_min + Δθ ≤ θ ≤ θ_max − Δθ.
    pub theta: f64,
    /// Δθ̇, rad/s.
    pub theta_dot: f64,
    /// Δτ, N·m.
    pub tau: f64,
}

impl Margins {
    pub fn to_array(&self) -> [f64; 6] {
        [self.n, self.m_a, self.m_b, self.theta, self.theta_dot, self.tau]
    }

    pub fn from_array(d: [f64; 6]) -> Self {
        Margins {
            n: d[0],
            m_a: d[1],
            m_b: d[2],
            theta: d[3],
            theta_dot: d[4],
            tau: d[5],
        }
    }

    /// True where every constraint (4)–(9) holds strictly.
    pub fn all_hold(&self) -> bool {
        self.n > 0.0 && self.m_a < 0.0 && self.m_b > 0.0 && self.theta > 0.0 && self.theta_dot > 0.0 && self.tau > 0.0
    }
}

/// The worst value of each margin over `samples` points per segment of the whole motion,
/// knots included: min N, max M_A, min M_B and the least distance to the θ, θ̇, τ limits.
pub fn dense_margins(cell: &Cell, spline: &BSpline, radius: f64, samples: usize) -> Margins {
    let a = &cell.arm;
    let mut worst = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::INFINITY,
        f64::INFINITY,
        f64::INFINITY,
    ];
    let total = spline.segments() * samples.max(1);
    for k in 0..=total {
        let t = spline.duration() * k as f64 / total as f64;
        let (th, w, acc) = spline.eval(t);
        let l = grasp::loads(cell, th, w, acc, radius);
        worst[0] = worst[0].min(l.n);
        worst[1] = worst[1].max(l.m_a);
        worst[2] = worst[2].min(l.m_b);
        worst[3] = worst[3].min((th - a.theta_min).min(a.theta_max - th));
        worst[4] = worst[4].min(a.theta_dot_max - w.abs());
        worst[5] = worst[5].min(a.tau_max - l.tau.abs());
    }
    Margins::from_array(worst)
}
