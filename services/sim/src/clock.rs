//! How well the cell's 1 kHz loop kept its period: the wall time between tick starts, and how
//! late the servo's commands came for the ticks that went without one (a deadline miss). The
//! simulator runs the loop, as a drive's clock would; in lock-step the period is the compute
//! pace, and nothing is late (each tick waits for its command).

use hdrhistogram::Histogram;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Ticks whose deadline is kept, to time a command that comes after it.
const KEPT: usize = 1024;

/// Period statistics, µs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Period {
    pub min: f64,
    pub mean: f64,
    pub max: f64,
    pub p99: f64,
    pub p999: f64,
}

pub struct LoopStats {
    /// Periods, µs (1 µs to 60 s, 3 significant digits).
    periods: Histogram<u64>,
    last_start: Option<Instant>,
    deadlines: VecDeque<(u64, Instant)>,
    max_late: Duration,
}

impl Default for LoopStats {
    fn default() -> Self {
        LoopStats {
            // Bounds 1..6e7 with 3 digits are valid, so creation cannot fail.
            periods: Histogram::new_with_bounds(1, 60_000_000, 3).expect("valid histogram bounds"),
            last_start: None,
            deadlines: VecDeque::with_capacity(KEPT),
            max_late: Duration::ZERO,
        }
    }
}

impl LoopStats {
    /// Tick `tick` started at `now`; its command is due by `deadline`.
    pub fn started(&mut self, tick: u64, now: Instant, deadline: Instant) {
        if let Some(last) = self.last_start.replace(now) {
            let us = now.saturating_duration_since(last).as_micros().max(1);
            self.periods.saturating_record(u64::try_from(us).unwrap_or(u64::MAX));
        }
        if self.deadlines.len() == KEPT {
            self.deadlines.pop_front();
        }
        self.deadlines.push_back((tick, deadline));
    }

    /// The command for the earlier tick `tick` came at `now`, after its tick went without it.
    pub fn answered_late(&mut self, tick: u64, now: Instant) {
        if let Some((_, deadline)) = self.deadlines.iter().find(|(t, _)| *t == tick) {
            self.max_late = self.max_late.max(now.saturating_duration_since(*deadline));
        }
    }

    /// The periods so far; `None` before two ticks.
    pub fn period(&self) -> Option<Period> {
        let h = &self.periods;
        (!h.is_empty()).then(|| Period {
            min: h.min() as f64,
            mean: h.mean(),
            max: h.max() as f64,
            p99: h.value_at_quantile(0.99) as f64,
            p999: h.value_at_quantile(0.999) as f64,
        })
    }

    /// The latest a command came after its tick's deadline, µs (0: none came late).
    pub fn max_late_us(&self) -> f64 {
        self.max_late.as_secs_f64() * 1e6
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods_and_lateness_are_measured_from_the_times_given() {
        let t0 = Instant::now();
        let ms = |n: u64| t0 + Duration::from_micros(n * 1000);
        let mut s = LoopStats::default();
        assert!(s.period().is_none());
        // Ticks at 0, 1, 2 ms and one 3.5 ms late (at 6.5 ms instead of 3 ms).
        for (tick, at) in [(1, ms(0)), (2, ms(1)), (3, ms(2))] {
            s.started(tick, at, at + Duration::from_millis(1));
        }
        s.started(
            4,
            ms(6) + Duration::from_micros(500),
            ms(7) + Duration::from_micros(500),
        );
        let p = s.period().unwrap();
        assert!((p.min - 1000.0).abs() <= 1.0, "{p:?}");
        assert!((p.max - 4500.0).abs() <= 5.0, "{p:?}");
        assert!((p.mean - 6500.0 / 3.0).abs() < 5.0, "{p:?}");
        assert!((p.p999 - 4500.0).abs() <= 5.0, "{p:?}");
        // Tick 3's command came at 4.2 ms: 1.2 ms after its deadline at 3 ms.
        s.answered_late(3, ms(4) + Duration::from_micros(200));
        assert!((s.max_late_us() - 1200.0).abs() < 1.0, "{}", s.max_late_us());
        // A tick no longer kept is not timed.
        s.answered_late(99, ms(50));
        assert!((s.max_late_us() - 1200.0).abs() < 1.0);
    }
}
