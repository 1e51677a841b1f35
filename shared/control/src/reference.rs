//! Reference motions: the planned throw with its braking, and the moves between throws, the
//! quickest within the move's speed and acceleration limits.

use throwcell_model::{BSpline, Cell};

/// A plan as the servo executes it: the B-spline before release (eq 12), then braking at a
/// constant deceleration until the arm is at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct ThrowReference {
    /// θ̂_{−1} … θ̂_{n+1}, rad.
    pub control: Vec<f64>,
    /// Δt, s.
    pub dt: f64,
    /// a_b, rad/s².
    pub braking_deceleration: f64,
    /// Radius of the part's centre of mass on the arm, m.
    pub radius: f64,
}

impl ThrowReference {
    /// t_t, s.
    pub fn release_time(&self) -> f64 {
        (self.control.len().saturating_sub(3)) as f64 * self.dt
    }

    /// (θ, θ̇) at release.
    pub fn release_state(&self) -> (f64, f64) {
        let (th, w, _) = BSpline::new(&self.control, self.dt).eval(self.release_time());
        (th, w)
    }

    /// (θ_r, θ̇_r, θ̈_r) as the braking starts, just after t_t.
    pub fn braking_start(&self) -> (f64, f64, f64) {
        let (th_t, w_t) = self.release_state();
        let acc = if self.braking_time() > 0.0 {
            -self.braking_deceleration
        } else {
            0.0
        };
        (th_t, w_t, acc)
    }

    /// Duration of the braking, s.
    pub fn braking_time(&self) -> f64 {
        self.release_state().1.max(0.0) / self.braking_deceleration
    }

    /// (θ_r, θ̇_r, θ̈_r, part on the arm) at time s from the start of the throw.
    pub fn at(&self, s: f64) -> (f64, f64, f64, bool) {
        let t_t = self.release_time();
        if s <= t_t {
            let (th, w, a) = BSpline::new(&self.control, self.dt).eval(s.max(0.0));
            return (th, w, a, true);
        }
        let (th_t, w_t) = self.release_state();
        let b = (s - t_t).min(self.braking_time());
        let a = self.braking_deceleration;
        let w = w_t - a * b;
        let acc = if s - t_t < self.braking_time() { -a } else { 0.0 };
        (th_t + w_t * b - 0.5 * a * b * b, w, acc, false)
    }

    /// Checks that the reference stays inside the cell's limits (densely) and is well formed.
    pub fn check(&self, cell: &Cell) -> Result<(), String> {
        let n = self.control.len();
        if !(4..=64).contains(&n) {
            return Err(format!("{n} control points (needs 4 to 64)"));
        }
        if self.control.iter().any(|v| !v.is_finite()) {
            return Err("a control point is not finite".into());
        }
        for (name, v, lo, hi) in [
            ("dt", self.dt, 1e-4, 1.0),
            ("braking_deceleration", self.braking_deceleration, 1.0, 1e4),
            ("radius", self.radius, cell.radius_min(), cell.radius_max()),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(format!("{name} = {v} outside [{lo}, {hi}]"));
            }
        }
        let a = &cell.arm;
        let total = self.release_time() + self.braking_time();
        for k in 0..=400 {
            let (th, w, _, _) = self.at(total * k as f64 / 400.0);
            if !(a.theta_min..=a.theta_max).contains(&th) || w.abs() > a.theta_dot_max {
                return Err(format!(
                    "the reference leaves the arm's limits (θ {th:.3} rad, θ̇ {w:.3} rad/s)"
                ));
            }
        }
        Ok(())
    }
}

/// The time of the quickest rest-to-rest move over `h` rad (either way) whose speed stays
/// within `speed` (rad/s) and acceleration within `accel` (rad/s²): full acceleration, a cruise
/// at `speed` once it is reached, full deceleration. Bang-bang when `h · accel ≤ speed²`
/// (2 √(h / a)), else a trapezoid (h / v + v / a). No move within those limits is quicker.
pub fn quickest_time(h: f64, speed: f64, accel: f64) -> f64 {
    let h = h.abs();
    if h * accel <= speed * speed {
        2.0 * (h / accel).sqrt()
    } else {
        h / speed + speed / accel
    }
}

/// The least time from rest at `from` to rest at `to` (rad) that the arm's limits allow, s:
/// the quickest move within θ̇_max and the acceleration τ_max gives the bare arm (J_R, the part
/// gone), with its gravity torque at its most helpful.
pub fn least_move_time(cell: &Cell, from: f64, to: f64) -> f64 {
    let a = &cell.arm;
    let gravity = a.mass * a.com_offset.abs() * cell.gravity;
    quickest_time(to - from, a.theta_dot_max, (a.tau_max + gravity) / a.inertia)
}

/// The quickest move from `from`, moving at `rate`, to rest at `to` (rad), whose speed stays
/// within a limit and whose acceleration is at its limit but while it cruises: segments of
/// constant acceleration. Moving away from `to`, or too fast to stop short of it, it brakes to
/// rest first and goes on from there; from rest it is the move of [`quickest_time`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quickest {
    pub from: f64,
    pub to: f64,
    pub rate: f64,
    /// (duration s, acceleration rad/s²) of each segment in turn; those unused are (0, 0).
    segments: [(f64, f64); 4],
    pub duration: f64,
}

impl Quickest {
    /// From rest at `from`.
    pub fn new(from: f64, to: f64, speed: f64, accel: f64) -> Quickest {
        Quickest::from_motion(from, 0.0, to, speed, accel)
    }

    pub fn from_motion(from: f64, rate: f64, to: f64, speed: f64, accel: f64) -> Quickest {
        let mut segments = [(0.0, 0.0); 4];
        let mut n = 0;
        let (mut x, mut v) = (from, rate);
        // Where braking now at full deceleration brings the arm to rest.
        let stop = v * v.abs() / (2.0 * accel);
        if v != 0.0 && (v.signum() != (to - x).signum() || stop.abs() > (to - x).abs()) {
            segments[n] = (v.abs() / accel, -v.signum() * accel);
            n += 1;
            (x, v) = (x + stop, 0.0);
        }
        // At rest, or moving towards `to` and able to stop short of it.
        let (d, dir) = ((to - x).abs(), (to - x).signum());
        if d > 0.0 {
            let w = v * dir;
            let peak = (accel * d + 0.5 * w * w).sqrt().min(speed).max(w);
            let cruise = d - (2.0 * peak * peak - w * w) / (2.0 * accel);
            segments[n] = ((peak - w) / accel, dir * accel);
            segments[n + 1] = ((cruise / peak).max(0.0), 0.0);
            segments[n + 2] = (peak / accel, -dir * accel);
        }
        Quickest {
            from,
            to,
            rate,
            segments,
            duration: segments.iter().map(|s| s.0).sum(),
        }
    }

    /// (θ, θ̇, θ̈) at time s from its start.
    pub fn at(&self, s: f64) -> (f64, f64, f64) {
        if self.duration.is_nan() || s >= self.duration {
            return (self.to, 0.0, 0.0);
        }
        let (mut x, mut v, mut t) = (self.from, self.rate, s.max(0.0));
        for (d, a) in self.segments {
            if t < d {
                return (x + v * t + 0.5 * a * t * t, v + a * t, a);
            }
            (x, v, t) = (x + v * d + 0.5 * a * d * d, v + a * d, t - d);
        }
        (self.to, 0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quickest_move_keeps_its_limits_and_ends_at_rest_on_target() {
        for (from, to, v, a) in [
            (0.6, -0.9, 11.0, 240.0),
            (-0.2, -0.25, 11.0, 240.0),
            (1.2, -1.3, 4.0, 80.0),
        ] {
            let q = Quickest::new(from, to, v, a);
            assert_eq!(q.at(q.duration), (to, 0.0, 0.0));
            let (mut last, steps) = (q.at(0.0), 10_000);
            assert_eq!(last.0, from);
            for k in 1..=steps {
                let s = q.duration * k as f64 / steps as f64;
                let (th, w, acc) = q.at(s);
                assert!(w.abs() <= v + 1e-9 && acc.abs() <= a + 1e-9, "{w} {acc}");
                // θ̇ is θ's rate: the path is continuous and so is its speed.
                let dt = q.duration / steps as f64;
                assert!((th - last.0 - 0.5 * (w + last.1) * dt).abs() < 1e-6, "at {s}");
                assert!((w - last.1).abs() <= a * dt * 1.0001 + 1e-12, "at {s}");
                last = (th, w, acc);
            }
        }
        // Long moves cruise at the speed limit, short ones never reach it.
        assert!((peak(&Quickest::new(0.0, 2.0, 4.0, 80.0)) - 4.0).abs() < 1e-9);
        assert!(peak(&Quickest::new(0.0, 0.01, 11.0, 240.0)) < 11.0);
        assert_eq!(Quickest::new(0.3, 0.3, 11.0, 240.0).duration, 0.0);
    }

    /// The highest speed `q` reaches, rad/s.
    fn peak(q: &Quickest) -> f64 {
        (0..=1000)
            .map(|k| q.at(q.duration * k as f64 / 1000.0).1.abs())
            .fold(0.0, f64::max)
    }

    /// A seeded xorshift in [0, 1).
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn no_feasible_move_beats_the_quickest() {
        // Random rest-to-rest moves within the limits: random accelerations held 1–50 ms each
        // (the speed held at its limit), then full braking to rest. Each covers some distance
        // in some time; none does so quicker than the quickest move over that distance.
        let (v, a, dt) = (11.0, 240.0, 1e-4);
        let mut rng = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..2_000 {
            let (mut x, mut w, mut t) = (0.0f64, 0.0f64, 0.0f64);
            for _ in 0..(1 + (uniform(&mut rng) * 6.0) as usize) {
                let acc = a * (2.0 * uniform(&mut rng) - 1.0);
                for _ in 0..(10 + (uniform(&mut rng) * 490.0) as usize) {
                    let next = (w + acc * dt).clamp(-v, v);
                    x += 0.5 * (w + next) * dt;
                    (w, t) = (next, t + dt);
                }
            }
            // Braking at full deceleration: exactly, to rest.
            let stop = w.abs() / a;
            x += w * stop - 0.5 * w.signum() * a * stop * stop;
            t += stop;
            assert!(t >= quickest_time(x, v, a) - 1e-9, "{x} rad in {t} s");
        }
        // The paper arm's own limits: 12.6 rad/s and 300 rad/s².
        let paper = Cell::paper();
        assert!(
            (least_move_time(&paper, 0.6, -0.9) - quickest_time(1.5, 4.0 * std::f64::consts::PI, 300.0)).abs() < 1e-12
        );
    }

    #[test]
    fn a_move_turned_under_way_keeps_its_limits_and_ends_at_rest_on_target() {
        let (v, a) = (11.0, 240.0);
        // Towards the target and able to stop, towards it too fast to stop, away from it.
        for (from, rate, to) in [(0.0, 5.0, 1.0), (0.0, 10.0, 0.1), (0.0, -6.0, 0.8), (0.2, 3.0, 0.2)] {
            let q = Quickest::from_motion(from, rate, to, v, a);
            let (th, w, _) = q.at(0.0);
            assert_eq!((th, w), (from, rate));
            assert!((q.at(q.duration - 1e-9).0 - to).abs() < 1e-6, "{q:?}");
            assert_eq!(q.at(q.duration), (to, 0.0, 0.0));
            let steps = 10_000;
            let dt = q.duration / steps as f64;
            let mut last = q.at(0.0);
            for k in 1..steps {
                let (th, w, acc) = q.at(dt * k as f64);
                assert!(w.abs() <= v + 1e-9 && acc.abs() <= a + 1e-9, "{w} {acc}");
                assert!((th - last.0 - 0.5 * (w + last.1) * dt).abs() < 1e-6, "{q:?} at {k}");
                last = (th, w, acc);
            }
            // No slower than braking to rest and then the quickest move from there.
            let stop = rate * rate.abs() / (2.0 * a);
            let bound = rate.abs() / a + quickest_time(to - from - stop, v, a);
            assert!(q.duration <= bound + 1e-9, "{} > {bound}", q.duration);
        }
        // From rest it is the quickest move.
        let q = Quickest::from_motion(0.6, 0.0, -0.9, v, a);
        assert!((q.duration - quickest_time(1.5, v, a)).abs() < 1e-12);
    }
}
