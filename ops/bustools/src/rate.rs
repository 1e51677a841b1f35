//! Rate and period statistics of a topic's samples, as `ros2 topic hz` prints them.

use std::collections::VecDeque;

/// The arrival times of the last `window` samples.
#[derive(Debug, Clone)]
pub struct RateWindow {
    window: usize,
    arrivals: VecDeque<u64>,
    total: u64,
}

/// Statistics over a window of arrivals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateStats {
    /// Samples per second over the window.
    pub rate_hz: f64,
    /// Periods between samples, s.
    pub min_s: f64,
    pub max_s: f64,
    pub mean_s: f64,
    pub std_dev_s: f64,
    /// Samples the periods come from.
    pub window: usize,
    /// Samples seen since the start.
    pub total: u64,
}

impl RateWindow {
    /// Keeps the last `window` arrivals (at least 2).
    pub fn new(window: usize) -> RateWindow {
        RateWindow {
            window: window.max(2),
            arrivals: VecDeque::new(),
            total: 0,
        }
    }

    /// A sample arrived at `t_ns` (any monotonic clock, ns).
    pub fn push(&mut self, t_ns: u64) {
        if self.arrivals.len() == self.window {
            self.arrivals.pop_front();
        }
        self.arrivals.push_back(t_ns);
        self.total += 1;
    }

    /// The statistics, `None` before two samples arrived.
    pub fn stats(&self) -> Option<RateStats> {
        if self.arrivals.len() < 2 {
            return None;
        }
        let periods: Vec<f64> = self
            .arrivals
            .iter()
            .zip(self.arrivals.iter().skip(1))
            .map(|(a, b)| b.saturating_sub(*a) as f64 * 1e-9)
            .collect();
        let n = periods.len() as f64;
        let mean = periods.iter().sum::<f64>() / n;
        let var = periods.iter().map(|p| (p - mean) * (p - mean)).sum::<f64>() / n;
        Some(RateStats {
            rate_hz: if mean > 0.0 { 1.0 / mean } else { f64::INFINITY },
            min_s: periods.iter().copied().fold(f64::INFINITY, f64::min),
            max_s: periods.iter().copied().fold(0.0, f64::max),
            mean_s: mean,
            std_dev_s: var.sqrt(),
            window: self.arrivals.len(),
            total: self.total,
        })
    }
}

impl std::fmt::Display for RateStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "average rate: {:.1} Hz\n\tmin: {:.6} s max: {:.6} s std dev: {:.6} s window: {} (total {})",
            self.rate_hz, self.min_s, self.max_s, self.std_dev_s, self.window, self.total
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_kilohertz() {
        let mut w = RateWindow::new(100);
        assert!(w.stats().is_none());
        for k in 0..500u64 {
            w.push(k * 1_000_000);
        }
        let s = w.stats().unwrap();
        assert!((s.rate_hz - 1000.0).abs() < 1e-6);
        assert!(s.std_dev_s < 1e-12);
        assert_eq!((s.window, s.total), (100, 500));
        assert!(s.to_string().starts_with("average rate: 1000.0 Hz"));
    }

    #[test]
    fn jitter_shows_in_min_max_and_deviation() {
        let mut w = RateWindow::new(10);
        for t in [0u64, 1_000_000, 3_000_000, 4_000_000, 6_000_000] {
            w.push(t);
        }
        let s = w.stats().unwrap();
        assert_eq!((s.min_s, s.max_s), (0.001, 0.002));
        assert!((s.mean_s - 0.0015).abs() < 1e-12);
        assert!((s.std_dev_s - 0.0005).abs() < 1e-12);
    }
}
