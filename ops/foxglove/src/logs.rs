//! The processes' log lines (`RUN_DIR/logs/*.jsonl`) as `foxglove.Log`, and the cell time a
//! line belongs to: log lines carry the host's clock, the bus the cell's.

use crate::draw::stamp;
use foxglove::messages::log::Level as FoxLevel;
use foxglove::messages::Log;
use serde_json::Value;
use std::time::{SystemTime, UNIX_EPOCH};
use throwcell_rundir::logline::{Level, LogLine};

/// The line's time on the host's clock, ns since 1970; `None` when it cannot be read.
pub fn wall_ns(line: &LogLine) -> Option<u64> {
    let t = humantime::parse_rfc3339_weak(&line.timestamp).ok()?;
    u64::try_from(t.duration_since(UNIX_EPOCH).ok()?.as_nanos()).ok()
}

/// Now on the host's clock, ns since 1970.
pub fn wall_now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .ok()
        .and_then(|d| u64::try_from(d.as_nanos()).ok())
        .unwrap_or(0)
}

/// `line` as a Foxglove log message at cell time `cell_ns`: its level, its process as the
/// name, and a message that names the part (`[part N]`) and the line's fields.
pub fn to_log(line: &LogLine, cell_ns: u64) -> Log {
    let level = match line.level {
        Level::Trace | Level::Debug => FoxLevel::Debug,
        Level::Info => FoxLevel::Info,
        Level::Warn => FoxLevel::Warning,
        Level::Error => FoxLevel::Error,
    };
    let mut message = String::new();
    if let Some(part) = line.part() {
        message.push_str(&format!("[part {part}] "));
    }
    message.push_str(&line.message);
    for (k, v) in &line.fields {
        let v = match v {
            Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        message.push_str(&format!(" {k}={v}"));
    }
    Log {
        timestamp: Some(stamp(cell_ns)),
        level: level as i32,
        message,
        name: line.process.clone(),
        file: String::new(),
        line: 0,
    }
}

/// Host time to cell time, from pairs (host ns, cell ns) of samples as they were received,
/// in host order: a host time maps to the cell time of the newest sample received by then
/// (the first sample's before it).
#[derive(Debug, Default, Clone)]
pub struct CellClock {
    pairs: Vec<(u64, u64)>,
}

impl CellClock {
    /// From (host ns, cell ns) pairs in any order.
    pub fn new(mut pairs: Vec<(u64, u64)>) -> CellClock {
        pairs.sort_unstable();
        // The cell clock never goes back: the newest cell time received so far.
        let mut newest = 0;
        for p in &mut pairs {
            newest = newest.max(p.1);
            p.1 = newest;
        }
        CellClock { pairs }
    }

    /// The cell time at host time `wall_ns`; 0 when no sample is known.
    pub fn cell_ns(&self, wall_ns: u64) -> u64 {
        match self.pairs.partition_point(|p| p.0 <= wall_ns) {
            0 => self.pairs.first().map_or(0, |p| p.1),
            i => self.pairs[i - 1].1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RESULT: &str = r#"{"timestamp":"2026-12-14T11:05:05.123456Z","level":"WARN","fields":{"message":"throw result","event":"throw_result","part":3,"pos_mm":1.84},"target":"x"}"#;

    #[test]
    fn a_line_keeps_its_level_process_and_part() {
        let line = LogLine::parse("scheduler", RESULT).unwrap();
        let log = to_log(&line, 2_000_000_000);
        assert_eq!(log.level, FoxLevel::Warning as i32);
        assert_eq!(log.name, "scheduler");
        assert!(log.message.starts_with("[part 3] throw result"), "{}", log.message);
        assert!(log.message.contains("pos_mm=1.84"), "{}", log.message);
        assert_eq!(log.timestamp, Some(stamp(2_000_000_000)));
        let wall = wall_ns(&line).unwrap();
        assert_eq!(wall % 1_000_000_000, 123_456_000);
    }

    #[test]
    fn host_times_map_to_the_newest_cell_time_received() {
        let clock = CellClock::new(vec![(300, 20), (100, 10), (200, 5), (400, 40)]);
        assert_eq!(clock.cell_ns(50), 10);
        assert_eq!(clock.cell_ns(100), 10);
        assert_eq!(clock.cell_ns(250), 10, "the cell clock does not go back");
        assert_eq!(clock.cell_ns(350), 20);
        assert_eq!(clock.cell_ns(1000), 40);
        assert_eq!(CellClock::default().cell_ns(5), 0);
    }
}
