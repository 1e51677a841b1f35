//! How well the cell's 1 kHz loop kept its period: the wall time between tick starts, the wall
//! time the simulator's own work of a tick took once its command was in (the plant's physics,
//! the camera, the conveyor), the ticks that started over a period behind their slot because
//! that work ran long (an overrun: the plant's physics, not the servo), and how late the servo's
//! commands came for the ticks that went without one (a deadline miss: no command a period
//! after the tick's state was sent). A second answer to a tick that had its command in time (the
//! servo's safe stop after a long tick) is not late. The simulator runs the loop, as a drive's
//! clock would; in lock-step the period is the compute pace, and nothing overruns or is late
//! (each tick waits for its command).

use std::collections::VecDeque;
use std::time::{Duration, Instant};
pub use throwcell_telemetry::stats::Times;
use throwcell_telemetry::stats::{Micros, SimFigures};

/// Ticks whose deadline is kept, to time a command that comes after it.
const KEPT: usize = 1024;

pub struct LoopStats {
    period: Duration,
    /// Periods, µs.
    periods: Micros,
    /// The simulator's own work of each tick, µs.
    work: Micros,
    last_start: Option<Instant>,
    overruns: u64,
    /// The kept ticks' deadlines on the host's monotonic clock, ns, and whether each went
    /// without its command.
    deadlines: VecDeque<(u64, u64, bool)>,
    max_late_ns: u64,
}

impl LoopStats {
    /// A loop of period `period`.
    pub fn new(period: Duration) -> Self {
        LoopStats {
            period,
            periods: Micros::default(),
            work: Micros::default(),
            last_start: None,
            overruns: 0,
            deadlines: VecDeque::with_capacity(KEPT),
            max_late_ns: 0,
        }
    }

    /// A tick started at `now`, in its slot starting at `slot` (real time; `None` in lock-step).
    pub fn started(&mut self, now: Instant, slot: Option<Instant>) {
        if let Some(last) = self.last_start.replace(now) {
            self.periods.record(now.saturating_duration_since(last));
        }
        if slot.is_some_and(|s| now > s + self.period) {
            self.overruns += 1;
        }
    }

    /// Tick `tick`'s command is due by `deadline_ns` (the host's monotonic clock).
    pub fn due(&mut self, tick: u64, deadline_ns: u64) {
        if self.deadlines.len() == KEPT {
            self.deadlines.pop_front();
        }
        self.deadlines.push_back((tick, deadline_ns, false));
    }

    /// Tick `tick` went without its command.
    pub fn missed(&mut self, tick: u64) {
        if let Some(d) = self.deadlines.iter_mut().find(|(t, _, _)| *t == tick) {
            d.2 = true;
        }
    }

    /// The simulator's own work of a tick took `took`.
    pub fn worked(&mut self, took: Duration) {
        self.work.record(took);
    }

    /// The loop starts again at `now` after a wait that was not a period (the servo's first
    /// answer): the wait is not counted as one.
    pub fn restart(&mut self, now: Instant) {
        self.last_start = Some(now);
    }

    /// Ticks that started more than a period behind their slot.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// A command for the earlier tick `tick` was sent at `sent_ns` (the host's monotonic
    /// clock): late if its tick went without one.
    pub fn answered_late(&mut self, tick: u64, sent_ns: u64) {
        if let Some((_, deadline, _)) = self.deadlines.iter().find(|(t, _, missed)| *t == tick && *missed) {
            self.max_late_ns = self.max_late_ns.max(sent_ns.saturating_sub(*deadline));
        }
    }

    /// The periods so far; `None` before two ticks.
    pub fn period(&self) -> Option<Times> {
        self.periods.times()
    }

    /// The simulator's own work per tick so far; `None` before a tick.
    pub fn work(&self) -> Option<Times> {
        self.work.times()
    }

    /// The latest a command came after its tick's deadline, µs (0: none came late).
    pub fn max_late_us(&self) -> f64 {
        self.max_late_ns as f64 * 1e-3
    }

    /// The loop's figures so far, with the counts the simulator keeps itself.
    pub fn figures(&self, ticks: u64, deadline_misses: u64, watchdog_stops: u64, parts: u64) -> SimFigures {
        SimFigures {
            ticks,
            deadline_misses,
            overruns: self.overruns,
            period_us: self.periods.clone(),
            work_us: self.work.clone(),
            max_late_us: self.max_late_us(),
            watchdog_stops,
            parts,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods_and_lateness_are_measured_from_the_times_given() {
        let t0 = Instant::now();
        let ms = |n: u64| t0 + Duration::from_micros(n * 1000);
        // The host's monotonic clock, ns.
        let ns = |at: Instant| at.duration_since(t0).as_nanos() as u64;
        let mut s = LoopStats::new(Duration::from_millis(1));
        assert!(s.period().is_none());
        // Ticks at 0, 1, 2 ms and one 3.5 ms behind its slot (at 6.5 ms instead of 3 ms).
        for (tick, at) in [(1, ms(0)), (2, ms(1)), (3, ms(2))] {
            s.started(at, Some(at));
            s.due(tick, ns(at + Duration::from_millis(1)));
            s.worked(Duration::from_micros(300 * tick));
        }
        s.started(ms(6) + Duration::from_micros(500), Some(ms(3)));
        s.due(4, ns(ms(7) + Duration::from_micros(500)));
        assert_eq!(s.overruns(), 1);
        let p = s.period().unwrap();
        assert!((p.min - 1000.0).abs() <= 1.0, "{p:?}");
        assert!((p.max - 4500.0).abs() <= 5.0, "{p:?}");
        assert!((p.mean - 6500.0 / 3.0).abs() < 5.0, "{p:?}");
        assert!((p.p999 - 4500.0).abs() <= 5.0, "{p:?}");
        // Tick 2 had its command; a second answer to it at 4 ms is not late.
        s.answered_late(2, ns(ms(4)));
        assert_eq!(s.max_late_us(), 0.0);
        // Tick 3 went without; its command was sent at 4.2 ms: 1.2 ms after its deadline at 3 ms.
        s.missed(3);
        s.answered_late(3, ns(ms(4) + Duration::from_micros(200)));
        assert!((s.max_late_us() - 1200.0).abs() < 1.0, "{}", s.max_late_us());
        // A tick no longer kept is not timed.
        s.answered_late(99, ns(ms(50)));
        assert!((s.max_late_us() - 1200.0).abs() < 1.0);
        let w = s.work().unwrap();
        assert!((w.min - 300.0).abs() <= 1.0 && (w.max - 900.0).abs() <= 1.0, "{w:?}");
        // A restart is not a period: the next tick's period is from it.
        s.restart(ms(100));
        s.started(ms(101), Some(ms(101)));
        assert!((s.period().unwrap().max - 4500.0).abs() <= 5.0);
    }
}
