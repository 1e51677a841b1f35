//! Reference motions: the planned throw with its braking, and the moves between throws: the
//! quickest from rest under the move's speed and acceleration limits, a minimum-jerk one when a
//! move is turned under way.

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

/// A minimum-jerk move from `from` to `to` (rad) in `duration` s: the quintic that starts with
/// rate `rate` (rad/s) and acceleration `accel` (rad/s²) and ends at rest. From rest, it is the
/// rest-to-rest minimum-jerk move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinJerk {
    pub from: f64,
    pub to: f64,
    pub duration: f64,
    pub rate: f64,
    pub accel: f64,
}

/// The shortest move [`MinJerk::within`] makes, s: a move of a few mrad still takes this long.
const MIN_MOVE: f64 = 0.05;
/// The longest, s.
const MAX_MOVE: f64 = 5.0;

impl MinJerk {
    /// The quickest such move from `from` (with `rate` and `accel`) to rest at `to` whose speed
    /// and acceleration stay within `speed` (rad/s) and `accel_max` (rad/s²), or within the
    /// initial rate and acceleration where those are larger. From rest the duration is the
    /// larger of √(10|h| / (√3 a)) and 15|h| / (8 v), the minimum-jerk move's peaks; in motion
    /// it is found by lengthening that in 2 % steps (at most 5 s).
    pub fn within(from: f64, to: f64, rate: f64, accel: f64, speed: f64, accel_max: f64) -> Self {
        let h = (to - from).abs();
        let rest = (10.0 * h / (3f64.sqrt() * accel_max))
            .sqrt()
            .max(15.0 * h / (8.0 * speed));
        let mut m = MinJerk {
            from,
            to,
            duration: rest.max(MIN_MOVE),
            rate,
            accel,
        };
        if rate == 0.0 && accel == 0.0 {
            return m;
        }
        let (v_max, a_max) = (speed.max(rate.abs()), accel_max.max(accel.abs()));
        while m.duration < MAX_MOVE {
            let within = (0..=50).all(|k| {
                let (_, v, a) = m.at(m.duration * k as f64 / 50.0);
                v.abs() <= v_max * 1.0001 && a.abs() <= a_max * 1.0001
            });
            if within {
                break;
            }
            m.duration *= 1.02;
        }
        m
    }

    /// (θ, θ̇, θ̈) at time s from its start.
    pub fn at(&self, s: f64) -> (f64, f64, f64) {
        let t = self.duration;
        if t.is_nan() || t <= 0.0 || s >= t {
            return (self.to, 0.0, 0.0);
        }
        let s = s.max(0.0);
        let (h, v0, a0) = (self.to - self.from, self.rate, self.accel);
        let c3 = (20.0 * h - 12.0 * v0 * t - 3.0 * a0 * t * t) / (2.0 * t.powi(3));
        let c4 = (-30.0 * h + 16.0 * v0 * t + 3.0 * a0 * t * t) / (2.0 * t.powi(4));
        let c5 = (12.0 * h - 6.0 * v0 * t - a0 * t * t) / (2.0 * t.powi(5));
        let p = self.from + s * (v0 + s * (0.5 * a0 + s * (c3 + s * (c4 + s * c5))));
        let v = v0 + s * (a0 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)));
        let acc = a0 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5));
        (p, v, acc)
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

/// The quickest rest-to-rest move from `from` to `to` (rad) within a speed and an
/// acceleration limit ([`quickest_time`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quickest {
    pub from: f64,
    pub to: f64,
    /// The peak speed, rad/s, and the acceleration, rad/s².
    pub peak: f64,
    pub accel: f64,
    pub duration: f64,
}

impl Quickest {
    pub fn new(from: f64, to: f64, speed: f64, accel: f64) -> Quickest {
        let h = (to - from).abs();
        Quickest {
            from,
            to,
            peak: (h * accel).sqrt().min(speed),
            accel,
            duration: quickest_time(h, speed, accel),
        }
    }

    /// (θ, θ̇, θ̈) at time s from its start.
    pub fn at(&self, s: f64) -> (f64, f64, f64) {
        if self.duration.is_nan() || self.duration <= 0.0 || s >= self.duration {
            return (self.to, 0.0, 0.0);
        }
        let (s, a, v, t) = (s.max(0.0), self.accel, self.peak, self.duration);
        let (h, dir) = ((self.to - self.from).abs(), (self.to - self.from).signum());
        let ramp = v / a;
        let (p, w, acc) = if s < ramp {
            (0.5 * a * s * s, a * s, a)
        } else if s < t - ramp {
            (0.5 * v * ramp + v * (s - ramp), v, 0.0)
        } else {
            let r = t - s;
            (h - 0.5 * a * r * r, a * r, -a)
        };
        (self.from + dir * p, dir * w, dir * acc)
    }
}

/// A move between throws: the quickest from rest, or a minimum-jerk move begun in motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Move {
    Quickest(Quickest),
    MinJerk(MinJerk),
}

impl Move {
    /// The quickest move within `speed` and `accel` from `from`, moving at `rate` with
    /// acceleration `rate_accel`, to rest at `to`: [`Quickest`] from rest, else
    /// [`MinJerk::within`].
    pub fn within(from: f64, to: f64, rate: f64, rate_accel: f64, speed: f64, accel: f64) -> Move {
        match rate == 0.0 && rate_accel == 0.0 {
            true => Move::Quickest(Quickest::new(from, to, speed, accel)),
            false => Move::MinJerk(MinJerk::within(from, to, rate, rate_accel, speed, accel)),
        }
    }

    /// (θ, θ̇, θ̈) at time s from its start.
    pub fn at(&self, s: f64) -> (f64, f64, f64) {
        match self {
            Move::Quickest(q) => q.at(s),
            Move::MinJerk(m) => m.at(s),
        }
    }

    pub fn duration(&self) -> f64 {
        match self {
            Move::Quickest(q) => q.duration,
            Move::MinJerk(m) => m.duration,
        }
    }

    /// Where it ends, at rest.
    pub fn to(&self) -> f64 {
        match self {
            Move::Quickest(q) => q.to,
            Move::MinJerk(m) => m.to,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_jerk_ends_at_rest_on_target() {
        let m = MinJerk {
            from: 0.5,
            to: -0.6,
            duration: 0.8,
            rate: 0.0,
            accel: 0.0,
        };
        assert_eq!(m.at(0.0), (0.5, 0.0, 0.0));
        let (th, w, a) = m.at(0.8);
        assert!((th + 0.6).abs() < 1e-12 && w.abs() < 1e-12 && a.abs() < 1e-9);
        // Continuous velocity: derivative of θ matches θ̇.
        let h = 1e-6;
        let fd = (m.at(0.3 + h).0 - m.at(0.3 - h).0) / (2.0 * h);
        assert!((fd - m.at(0.3).1).abs() < 1e-6);
    }

    #[test]
    fn a_move_within_limits_reaches_them_and_goes_no_further() {
        // From rest: 1.2 rad with 80 rad/s² and 8 rad/s is acceleration-bound.
        let m = MinJerk::within(0.6, -0.6, 0.0, 0.0, 8.0, 80.0);
        let peaks = |m: &MinJerk| {
            (0..=1000).fold((0f64, 0f64), |(v, a), k| {
                let (_, w, acc) = m.at(m.duration * k as f64 / 1000.0);
                (v.max(w.abs()), a.max(acc.abs()))
            })
        };
        let (v, a) = peaks(&m);
        assert!((a - 80.0).abs() < 0.5 && v < 8.0, "{v} {a} in {} s", m.duration);
        // A long move is speed-bound.
        let (v, a) = peaks(&MinJerk::within(-1.4, 1.4, 0.0, 0.0, 4.0, 80.0));
        assert!((v - 4.0).abs() < 0.01 && a < 80.0, "{v} {a}");
        // In motion, towards the other side: longer than from rest, still within the limits.
        let turned = MinJerk::within(0.0, -1.0, 3.0, -20.0, 8.0, 80.0);
        let (v, a) = peaks(&turned);
        assert!(v <= 8.001 && a <= 80.01, "{v} {a}");
        assert!(turned.duration > MinJerk::within(0.0, -1.0, 0.0, 0.0, 8.0, 80.0).duration);
        assert_eq!(MinJerk::within(0.3, 0.3, 0.0, 0.0, 8.0, 80.0).duration, MIN_MOVE);
    }

    #[test]
    fn a_move_begun_in_motion_starts_with_its_rate_and_acceleration_and_ends_at_rest() {
        let m = MinJerk {
            from: 0.2,
            to: -0.9,
            duration: 0.8,
            rate: -2.5,
            accel: 40.0,
        };
        let (th, w, a) = m.at(0.0);
        assert!((th - 0.2).abs() < 1e-12 && (w + 2.5).abs() < 1e-12 && (a - 40.0).abs() < 1e-9);
        let (th, w, a) = m.at(0.8 - 1e-9);
        assert!(
            (th + 0.9).abs() < 1e-9 && w.abs() < 1e-6 && a.abs() < 1e-4,
            "{th} {w} {a}"
        );
        let h = 1e-6;
        for s in [0.1, 0.4, 0.7] {
            let fd = (m.at(s + h).0 - m.at(s - h).0) / (2.0 * h);
            assert!((fd - m.at(s).1).abs() < 1e-6);
            let fa = (m.at(s + h).1 - m.at(s - h).1) / (2.0 * h);
            assert!((fa - m.at(s).2).abs() < 1e-4);
        }
    }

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
        assert_eq!(Quickest::new(0.0, 2.0, 4.0, 80.0).peak, 4.0);
        assert!(Quickest::new(0.0, 0.01, 11.0, 240.0).peak < 11.0);
        assert_eq!(Quickest::new(0.3, 0.3, 11.0, 240.0).duration, 0.0);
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
        // The minimum-jerk move of the same limits is slower.
        let m = MinJerk::within(0.6, -0.9, 0.0, 0.0, 11.0, 240.0);
        assert!(m.duration > quickest_time(1.5, 11.0, 240.0));
    }
}
