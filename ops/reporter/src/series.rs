//! Time series of one throw, measured against planned (the paper's Figs. 4 and 5): θ, θ̇, τ
//! and the grasp's N, M_A, M_B, with the limits and the margins to them.

use throwcell_control::ThrowReference;
use throwcell_model::{grasp, Cell};
use throwcell_plan::Margins;

/// One arm state, as the simulator reported it: cell time (s), θ, θ̇, the torque acting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSample {
    pub t: f64,
    pub theta: f64,
    pub theta_dot: f64,
    pub tau: f64,
}

/// Series over time t (s from the start of the planned motion). Loads are NaN where the part
/// is not on the arm (after release).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ArmSeries {
    pub t: Vec<f64>,
    pub theta: Vec<f64>,
    pub theta_dot: Vec<f64>,
    pub tau: Vec<f64>,
    pub n: Vec<f64>,
    pub m_a: Vec<f64>,
    pub m_b: Vec<f64>,
}

impl ArmSeries {
    fn push(&mut self, t: f64, theta: f64, theta_dot: f64, tau: f64, loads: Option<grasp::Loads>) {
        self.t.push(t);
        self.theta.push(theta);
        self.theta_dot.push(theta_dot);
        self.tau.push(tau);
        self.n.push(loads.map_or(f64::NAN, |l| l.n));
        self.m_a.push(loads.map_or(f64::NAN, |l| l.m_a));
        self.m_b.push(loads.map_or(f64::NAN, |l| l.m_b));
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// The limits of eqs (4)–(9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub theta_min: f64,
    pub theta_max: f64,
    pub theta_dot_max: f64,
    pub tau_max: f64,
}

impl Limits {
    pub fn of(cell: &Cell) -> Limits {
        Limits {
            theta_min: cell.arm.theta_min,
            theta_max: cell.arm.theta_max,
            theta_dot_max: cell.arm.theta_dot_max,
            tau_max: cell.arm.tau_max,
        }
    }
}

/// The planned series, sampled every `step` s from 0 to the arm's rest after braking.
pub fn planned_series(cell: &Cell, plan: &ThrowReference, step: f64) -> ArmSeries {
    let t_t = plan.release_time();
    let a = plan.braking_deceleration;
    let braking = if a > 0.0 { plan.braking_time().max(0.0) } else { 0.0 };
    let mut s = ArmSeries::default();
    let steps = ((t_t + braking) / step).ceil() as usize;
    for k in 0..=steps {
        let t = (k as f64 * step).min(t_t + braking);
        let (th, thd, thdd, on_arm) = plan.at(t);
        if on_arm {
            let loads = grasp::loads(cell, th, thd, thdd, plan.radius);
            s.push(t, th, thd, loads.tau, Some(loads));
        } else {
            s.push(t, th, thd, grasp::arm_torque(cell, th, thd, -a), None);
        }
    }
    s
}

/// The measured series between `from` and `to` (s from the motion's start `start`, cell time
/// s): θ̈ by central differences over ±2 samples; loads while t ≤ `release` (s from start).
pub fn measured_series(
    cell: &Cell,
    states: &[StateSample],
    start: f64,
    window: (f64, f64),
    release: f64,
    radius: f64,
) -> ArmSeries {
    let mut s = ArmSeries::default();
    for (i, st) in states.iter().enumerate() {
        let t = st.t - start;
        if t < window.0 || t > window.1 {
            continue;
        }
        // Neighbours from the same phase only (on the arm, or not), so that θ̈ does not smear
        // the jumps at the motion's start and at release.
        let on_arm = |s: &StateSample| (0.0..=release).contains(&(s.t - start));
        let phase = on_arm(st);
        let lo = (i.saturating_sub(2)..i)
            .find(|&j| on_arm(&states[j]) == phase)
            .unwrap_or(i);
        let hi = (i + 1..=(i + 2).min(states.len() - 1))
            .rev()
            .find(|&j| on_arm(&states[j]) == phase)
            .unwrap_or(i);
        let (a, b) = (&states[lo], &states[hi]);
        let theta_ddot = match b.t - a.t {
            dt if dt > 0.0 => (b.theta_dot - a.theta_dot) / dt,
            _ => 0.0,
        };
        let loads = (t >= 0.0 && t <= release).then(|| grasp::loads(cell, st.theta, st.theta_dot, theta_ddot, radius));
        s.push(t, st.theta, st.theta_dot, st.tau, loads);
    }
    s
}

/// The margins of eq (21) series `s` kept against `limits`: min N, max M_A, min M_B while the
/// part is on the arm, and the least distance to the θ, θ̇, τ limits over the whole series.
pub fn margins(s: &ArmSeries, limits: &Limits) -> Margins {
    let finite = |v: &[f64]| v.iter().copied().filter(|x| x.is_finite()).collect::<Vec<_>>();
    let min = |v: Vec<f64>| v.into_iter().fold(f64::INFINITY, f64::min);
    let max = |v: Vec<f64>| v.into_iter().fold(f64::NEG_INFINITY, f64::max);
    Margins {
        n: min(finite(&s.n)),
        m_a: max(finite(&s.m_a)),
        m_b: min(finite(&s.m_b)),
        theta: min(s
            .theta
            .iter()
            .map(|th| (th - limits.theta_min).min(limits.theta_max - th))
            .collect()),
        theta_dot: min(s.theta_dot.iter().map(|w| limits.theta_dot_max - w.abs()).collect()),
        tau: min(s.tau.iter().map(|t| limits.tau_max - t.abs()).collect()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_plan::BSpline;

    fn plan() -> ThrowReference {
        // A spline that accelerates from rest: θ̂ = a quadratic ramp.
        let control: Vec<f64> = (0..13)
            .map(|j| -0.5 + 0.01 * (j as f64 - 1.0).max(0.0).powi(2))
            .collect();
        ThrowReference {
            control,
            dt: 0.02,
            braking_deceleration: 250.0,
            radius: 0.25,
        }
    }

    #[test]
    fn planned_series_runs_to_rest_and_carries_loads_until_release() {
        let cell = Cell::paper();
        let p = plan();
        let s = planned_series(&cell, &p, 0.001);
        let spline = BSpline::new(&p.control, p.dt);
        let (th0, _, _) = spline.eval(0.0);
        assert!((s.theta[0] - th0).abs() < 1e-12);
        assert!(s.theta_dot.last().unwrap().abs() < 1e-9, "at rest after braking");
        let release = s.t.iter().position(|&t| t > spline.duration()).unwrap();
        assert!(s.n[release - 1].is_finite() && s.n[release].is_nan());
        // τ of eq (20) where the part is on the arm.
        let (th, thd, thdd) = spline.eval(s.t[5]);
        assert_eq!(s.tau[5], grasp::loads(&cell, th, thd, thdd, p.radius).tau);
    }

    #[test]
    fn measured_series_differentiates_and_windows() {
        let cell = Cell::paper();
        // θ̇ = 2 t: θ̈ = 2 everywhere; samples at 1 kHz from cell time 10 s, motion starting at 10.1 s.
        let states: Vec<StateSample> = (0..400)
            .map(|k| {
                let t = 10.0 + k as f64 * 1e-3;
                StateSample {
                    t,
                    theta: (t - 10.0).powi(2),
                    theta_dot: 2.0 * (t - 10.0),
                    tau: 1.0,
                }
            })
            .collect();
        let s = measured_series(&cell, &states, 10.1, (-0.05, 0.2), 0.1, 0.25);
        assert!(s.t[0] >= -0.05 && s.t[0] < -0.048, "{}", s.t[0]);
        assert!(*s.t.last().unwrap() <= 0.2 && *s.t.last().unwrap() > 0.198);
        let i = s.t.iter().position(|t| (t - 0.05).abs() < 1e-6).unwrap();
        let expect = grasp::loads(&cell, states[150].theta, states[150].theta_dot, 2.0, 0.25);
        assert!((s.n[i] - expect.n).abs() < 1e-9);
        assert!(
            s.n[0].is_nan() && s.n.last().unwrap().is_nan(),
            "no loads before start and after release"
        );
    }

    #[test]
    fn margins_are_the_worst_values() {
        let limits = Limits {
            theta_min: -1.0,
            theta_max: 1.0,
            theta_dot_max: 10.0,
            tau_max: 5.0,
        };
        let s = ArmSeries {
            t: vec![0.0, 1.0],
            theta: vec![0.5, -0.8],
            theta_dot: vec![-9.0, 1.0],
            tau: vec![4.0, 0.0],
            n: vec![0.3, f64::NAN],
            m_a: vec![-0.1, f64::NAN],
            m_b: vec![0.2, f64::NAN],
        };
        let m = margins(&s, &limits);
        assert_eq!((m.n, m.m_a, m.m_b), (0.3, -0.1, 0.2));
        assert!((m.theta - 0.2).abs() < 1e-12 && (m.theta_dot - 1.0).abs() < 1e-12 && (m.tau - 1.0).abs() < 1e-12);
    }
}
