//! Each process incarnation's own figures, as typed JSON in the run directory
//! (`stats/<process>-<n>.json`, the path given with `--stats`). A [`StatsFile`] rewrites its file
//! whole (written beside it, then renamed) at most once a second of wall time and when the
//! process stops, so a reader never sees half a file and a killed incarnation leaves what it had
//! a second before. The launcher adds up every incarnation of a process and both halves of a
//! resumed run ([`Micros::merge`], [`SimFigures::merge`], [`ServoFigures::merge`]).

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How often a [`StatsFile`] is rewritten while the process runs.
pub const REWRITE_EVERY: Duration = Duration::from_secs(1);

/// What one incarnation of a process counted.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ProcessStats {
    /// Written as the process stopped (false: a rewrite while it ran; it may have died after).
    pub stopped: bool,
    /// The simulator's loop figures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sim: Option<SimFigures>,
    /// The servo's loop figures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo: Option<ServoFigures>,
}

/// The simulator's 1 kHz loop as it kept it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SimFigures {
    pub ticks: u64,
    /// Ticks that went without the servo's command (real time).
    pub deadline_misses: u64,
    /// Ticks that started over a period behind their slot (real time).
    pub overruns: u64,
    /// Wall time between tick starts.
    pub period_us: Micros,
    /// The simulator's own work per tick.
    pub work_us: Micros,
    /// The latest a command came after its tick's deadline, µs (0: none came late).
    pub max_late_us: f64,
    /// Times the simulated drive's watchdog stopped the arm.
    pub watchdog_stops: u64,
    /// Parts the conveyor brought.
    pub parts: u64,
}

impl SimFigures {
    /// Adds `other` (another incarnation, or the other half of a resumed run).
    pub fn merge(&mut self, other: &SimFigures) {
        self.ticks += other.ticks;
        self.deadline_misses += other.deadline_misses;
        self.overruns += other.overruns;
        self.period_us.merge(&other.period_us);
        self.work_us.merge(&other.work_us);
        self.max_late_us = self.max_late_us.max(other.max_late_us);
        self.watchdog_stops += other.watchdog_stops;
        self.parts += other.parts;
    }
}

/// The servo's loop as it counted it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ServoFigures {
    /// Ticks it answered.
    pub ticks: u64,
    /// Safe stops because `arm/state` was stale.
    pub stale_stops: u64,
    /// Throws it finished.
    pub throws: u64,
}

impl ServoFigures {
    /// Adds `other` (another incarnation, or the other half of a resumed run).
    pub fn merge(&mut self, other: &ServoFigures) {
        self.ticks += other.ticks;
        self.stale_stops += other.stale_stops;
        self.throws += other.throws;
    }
}

/// Statistics of a loop's times, µs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Times {
    pub min: f64,
    pub mean: f64,
    pub max: f64,
    pub p99: f64,
    pub p999: f64,
}

/// A histogram of times in µs (1 µs to 60 s, 3 significant digits), kept in JSON as its
/// non-empty buckets `[value, count]`, so that two of them add up exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct Micros(Histogram<u64>);

impl Default for Micros {
    fn default() -> Self {
        // Bounds 1..6e7 with 3 digits are valid, so creation cannot fail.
        Micros(Histogram::new_with_bounds(1, 60_000_000, 3).expect("valid histogram bounds"))
    }
}

impl Micros {
    /// Records `d` (at least 1 µs; beyond 60 s as 60 s).
    pub fn record(&mut self, d: Duration) {
        self.0
            .saturating_record(u64::try_from(d.as_micros().max(1)).unwrap_or(u64::MAX));
    }

    /// Adds every time of `other`.
    pub fn merge(&mut self, other: &Micros) {
        for v in other.0.iter_recorded() {
            self.0.saturating_record_n(v.value_iterated_to(), v.count_at_value());
        }
    }

    pub fn len(&self) -> u64 {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The statistics of the times recorded; `None` if none was.
    pub fn times(&self) -> Option<Times> {
        let h = &self.0;
        (!h.is_empty()).then(|| Times {
            min: h.min() as f64,
            mean: h.mean(),
            max: h.max() as f64,
            p99: h.value_at_quantile(0.99) as f64,
            p999: h.value_at_quantile(0.999) as f64,
        })
    }
}

impl Serialize for Micros {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let buckets: Vec<[u64; 2]> = self
            .0
            .iter_recorded()
            .map(|v| [v.value_iterated_to(), v.count_at_value()])
            .collect();
        buckets.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Micros {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let buckets = Vec::<[u64; 2]>::deserialize(d)?;
        let mut m = Micros::default();
        for [value, count] in buckets {
            m.0.saturating_record_n(value, count);
        }
        Ok(m)
    }
}

/// Why a stats file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum StatsError {
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: std::io::Error },
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("{}: {source}", path.display())]
    Parse { path: PathBuf, source: serde_json::Error },
}

/// One incarnation's stats file.
#[derive(Debug)]
pub struct StatsFile {
    path: PathBuf,
    written: Option<Instant>,
}

impl StatsFile {
    pub fn new(path: PathBuf) -> Self {
        StatsFile { path, written: None }
    }

    /// Rewrites the file with `stats` if [`REWRITE_EVERY`] has passed since it was last
    /// written (or it never was), at wall time `now`.
    pub fn maybe_write(&mut self, now: Instant, stats: &ProcessStats) -> Result<(), StatsError> {
        match self.due(now) {
            true => self.write(now, stats),
            false => Ok(()),
        }
    }

    /// Whether [`REWRITE_EVERY`] has passed at `now` since the file was last written (or it
    /// never was): a process whose figures are costly to gather asks before it gathers them.
    pub fn due(&self, now: Instant) -> bool {
        self.written
            .is_none_or(|at| now.saturating_duration_since(at) >= REWRITE_EVERY)
    }

    /// Rewrites the file with `stats` now: whole, beside it, then renamed over it.
    pub fn write(&mut self, now: Instant, stats: &ProcessStats) -> Result<(), StatsError> {
        let err = |source| StatsError::Write {
            path: self.path.clone(),
            source,
        };
        let text = serde_json::to_string(stats).map_err(|e| err(std::io::Error::other(e)))?;
        let mut partial = self.path.clone().into_os_string();
        partial.push(".partial");
        std::fs::write(&partial, text).map_err(err)?;
        std::fs::rename(&partial, &self.path).map_err(err)?;
        self.written = Some(now);
        Ok(())
    }
}

/// Reads one stats file.
pub fn read(path: &Path) -> Result<ProcessStats, StatsError> {
    let text = std::fs::read_to_string(path).map_err(|source| StatsError::Read {
        path: path.to_owned(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| StatsError::Parse {
        path: path.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn micros(us: &[u64]) -> Micros {
        let mut m = Micros::default();
        for &u in us {
            m.record(Duration::from_micros(u));
        }
        m
    }

    #[test]
    fn histograms_survive_json_and_add_up_exactly() {
        let a = micros(&[1000, 1000, 1001, 4500]);
        let json = serde_json::to_string(&a).unwrap();
        let back: Micros = serde_json::from_str(&json).unwrap();
        assert_eq!(back, a);
        let mut sum = back;
        sum.merge(&micros(&[2000, 90]));
        assert_eq!(sum.len(), 6);
        let t = sum.times().unwrap();
        assert_eq!(t.min, 90.0);
        assert!((t.max - 4500.0).abs() <= 5.0, "{t:?}");
        assert!(Micros::default().times().is_none());
    }

    #[test]
    fn incarnations_add_up() {
        let mut a = SimFigures {
            ticks: 10,
            deadline_misses: 1,
            max_late_us: 30.0,
            period_us: micros(&[1000; 9]),
            ..SimFigures::default()
        };
        let b = SimFigures {
            ticks: 5,
            max_late_us: 20.0,
            period_us: micros(&[1000; 4]),
            ..SimFigures::default()
        };
        a.merge(&b);
        assert_eq!((a.ticks, a.deadline_misses, a.max_late_us), (15, 1, 30.0));
        assert_eq!(a.period_us.len(), 13);
        let mut s = ServoFigures {
            ticks: 7,
            stale_stops: 1,
            throws: 2,
        };
        s.merge(&ServoFigures {
            ticks: 3,
            stale_stops: 0,
            throws: 1,
        });
        assert_eq!(
            s,
            ServoFigures {
                ticks: 10,
                stale_stops: 1,
                throws: 3
            }
        );
    }

    #[test]
    fn the_file_is_rewritten_at_most_once_a_second_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("servo-1.json");
        let mut f = StatsFile::new(path.clone());
        let t0 = Instant::now();
        let mut stats = ProcessStats {
            servo: Some(ServoFigures {
                ticks: 1,
                ..Default::default()
            }),
            ..Default::default()
        };
        f.maybe_write(t0, &stats).unwrap();
        stats.servo = Some(ServoFigures {
            ticks: 2,
            ..Default::default()
        });
        f.maybe_write(t0 + Duration::from_millis(500), &stats).unwrap();
        assert_eq!(read(&path).unwrap().servo.unwrap().ticks, 1);
        f.maybe_write(t0 + Duration::from_millis(1000), &stats).unwrap();
        assert_eq!(read(&path).unwrap().servo.unwrap().ticks, 2);
        stats.stopped = true;
        f.write(t0 + Duration::from_millis(1100), &stats).unwrap();
        assert!(read(&path).unwrap().stopped);
        assert!(matches!(
            read(&dir.path().join("none.json")),
            Err(StatsError::Read { .. })
        ));
        std::fs::write(dir.path().join("bad.json"), "{").unwrap();
        let e = read(&dir.path().join("bad.json")).unwrap_err().to_string();
        assert!(e.contains("bad.json"), "{e}");
    }
}
