//! One log line of a throwcell process, as written by `throwcell-telemetry`, and how the log
//! tail shows it.

use owo_colors::OwoColorize;
use serde_json::Value;

/// Severity, ordered from least to most severe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Trace,
    Debug,
    Info,
    Warn,
    Error,
}

impl Level {
    pub fn parse(s: &str) -> Option<Level> {
        match s.to_ascii_lowercase().as_str() {
            "trace" => Some(Level::Trace),
            "debug" => Some(Level::Debug),
            "info" => Some(Level::Info),
            "warn" | "warning" => Some(Level::Warn),
            "error" => Some(Level::Error),
            _ => None,
        }
    }

    fn label(self) -> &'static str {
        match self {
            Level::Trace => "TRACE",
            Level::Debug => "DEBUG",
            Level::Info => "INFO ",
            Level::Warn => "WARN ",
            Level::Error => "ERROR",
        }
    }
}

/// A parsed log line.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// RFC 3339 timestamp as written (sorts in time order).
    pub timestamp: String,
    pub level: Level,
    /// The process that wrote it (the log file's name).
    pub process: String,
    pub message: String,
    /// The event's other fields, in the order written.
    pub fields: Vec<(String, Value)>,
}

impl LogLine {
    /// Parses one JSON line; `None` for anything else (a partial line, a panic message).
    pub fn parse(process: &str, line: &str) -> Option<LogLine> {
        let v: Value = serde_json::from_str(line).ok()?;
        let timestamp = v.get("timestamp")?.as_str()?.to_string();
        let level = Level::parse(v.get("level")?.as_str()?)?;
        let mut message = String::new();
        let mut fields = Vec::new();
        if let Some(map) = v.get("fields").and_then(Value::as_object) {
            for (k, val) in map {
                if k == "message" {
                    message = val.as_str().map(str::to_string).unwrap_or_else(|| val.to_string());
                } else {
                    fields.push((k.clone(), val.clone()));
                }
            }
        }
        Some(LogLine {
            timestamp,
            level,
            process: process.to_string(),
            message,
            fields,
        })
    }

    pub fn field(&self, name: &str) -> Option<&Value> {
        self.fields.iter().find(|(k, _)| k == name).map(|(_, v)| v)
    }

    /// The part (or throw) this line is about, if any.
    pub fn part(&self) -> Option<u64> {
        self.field("part")
            .or_else(|| self.field("part_id"))
            .and_then(Value::as_u64)
    }

    /// True for the one-line result of a throw.
    pub fn is_throw_result(&self) -> bool {
        self.field("event").and_then(Value::as_str) == Some("throw_result")
    }

    /// The line for a person: time, level, process, message and fields; a throw's result as
    /// one sentence with its errors in mm, ° and m/s.
    pub fn render(&self, color: bool) -> String {
        let time = self.timestamp.get(11..23).unwrap_or(&self.timestamp);
        let process = format!("{:<10}", self.process);
        if self.is_throw_result() {
            let num = |k: &str| self.field(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
            let text = format!(
                "part {} → nest {}: {:.2} mm, {:.2}°, {:.4} m/s",
                self.part().map_or("?".to_string(), |p| p.to_string()),
                self.field("nest").map_or("?".to_string(), |n| n.to_string()),
                num("pos_mm"),
                num("phi_deg"),
                num("vy_mps"),
            );
            return if color {
                format!(
                    "{} {} {} {}",
                    time.dimmed(),
                    "RESULT".green().bold(),
                    process.cyan(),
                    text.bold()
                )
            } else {
                format!("{time} RESULT {process} {text}")
            };
        }
        let fields: Vec<String> = self
            .fields
            .iter()
            .filter(|(k, _)| k != "event")
            .map(|(k, v)| match v.as_str() {
                Some(s) => format!("{k}={s}"),
                None => format!("{k}={v}"),
            })
            .collect();
        let tail = if fields.is_empty() {
            String::new()
        } else {
            format!(" {}", fields.join(" "))
        };
        if color {
            let level = match self.level {
                Level::Error => self.level.label().red().bold().to_string(),
                Level::Warn => self.level.label().yellow().bold().to_string(),
                Level::Info => self.level.label().green().to_string(),
                _ => self.level.label().dimmed().to_string(),
            };
            format!(
                "{} {} {} {}{}",
                time.dimmed(),
                level,
                process.cyan(),
                self.message,
                tail.dimmed()
            )
        } else {
            format!("{time} {} {process} {}{tail}", self.level.label(), self.message)
        }
    }
}

/// Which lines to show.
#[derive(Debug, Clone, Default)]
pub struct Filter {
    pub service: Option<String>,
    pub level: Option<Level>,
    pub part: Option<u64>,
}

impl Filter {
    pub fn accepts(&self, line: &LogLine) -> bool {
        self.service
            .as_ref()
            .is_none_or(|s| line.process == *s || line.process == format!("throwcell-{s}"))
            && self.level.is_none_or(|l| line.level >= l)
            && self.part.is_none_or(|p| line.part() == Some(p))
    }
}

/// Follows a run's log files (`logs/*.jsonl`): each poll gives the complete lines written to
/// any of them since the last, each parsed with its process's name (the file's stem). A line
/// still being written is read on the next poll.
#[derive(Debug, Default)]
pub struct LogTail {
    offsets: std::collections::BTreeMap<std::path::PathBuf, u64>,
}

impl LogTail {
    /// The new complete lines of every log file in `dir`, in the order of their timestamps;
    /// lines that are not log records are passed over.
    pub fn poll(&mut self, dir: &std::path::Path) -> std::io::Result<Vec<LogLine>> {
        use std::io::{BufRead, Seek};
        let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(dir)?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "jsonl"))
            .collect();
        files.sort();
        let mut out = Vec::new();
        for path in files {
            let process = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let offset = self.offsets.entry(path.clone()).or_insert(0);
            let mut file = std::fs::File::open(&path)?;
            file.seek(std::io::SeekFrom::Start(*offset))?;
            let mut reader = std::io::BufReader::new(file);
            let mut line = String::new();
            while reader.read_line(&mut line)? > 0 && line.ends_with('\n') {
                *offset += line.len() as u64;
                out.extend(LogLine::parse(&process, line.trim_end()));
                line.clear();
            }
        }
        out.sort_by(|a, b| a.timestamp.cmp(&b.timestamp));
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RESULT: &str = r#"{"timestamp":"2026-12-14T11:05:05.123456Z","level":"INFO","fields":{"message":"throw result","event":"throw_result","part":3,"nest":0,"pos_mm":1.84,"phi_deg":0.42,"vy_mps":0.0041},"target":"throwcell_launch"}"#;

    #[test]
    fn parses_and_renders_a_throw_result() {
        let l = LogLine::parse("launch", RESULT).unwrap();
        assert!(l.is_throw_result());
        assert_eq!(l.part(), Some(3));
        let text = l.render(false);
        assert!(text.contains("part 3 → nest 0: 1.84 mm, 0.42°, 0.0041 m/s"), "{text}");
        assert!(text.starts_with("11:05:05.123"), "{text}");
    }

    #[test]
    fn renders_ordinary_lines_with_fields() {
        let line = r#"{"timestamp":"2026-12-14T11:05:05.000001Z","level":"WARN","fields":{"message":"stale arm state","ticks":5},"target":"x"}"#;
        let l = LogLine::parse("servo", line).unwrap();
        assert_eq!(l.render(false), "11:05:05.000 WARN  servo      stale arm state ticks=5");
    }

    #[test]
    fn filters_by_service_level_and_part() {
        let l = LogLine::parse("throwcell-sim", RESULT).unwrap();
        assert!(Filter {
            service: Some("sim".into()),
            ..Default::default()
        }
        .accepts(&l));
        assert!(!Filter {
            service: Some("servo".into()),
            ..Default::default()
        }
        .accepts(&l));
        assert!(!Filter {
            level: Some(Level::Warn),
            ..Default::default()
        }
        .accepts(&l));
        assert!(Filter {
            part: Some(3),
            ..Default::default()
        }
        .accepts(&l));
        assert!(!Filter {
            part: Some(4),
            ..Default::default()
        }
        .accepts(&l));
    }

    #[test]
    fn ignores_what_is_not_a_log_line() {
        assert!(LogLine::parse("x", "thread 'main' panicked").is_none());
        assert!(LogLine::parse("x", r#"{"timestamp":"t","level":"NOPE"}"#).is_none());
    }

    #[test]
    fn a_tail_gives_each_complete_line_once() {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("vision.jsonl");
        std::fs::write(&log, format!("{RESULT}\nnot a record\n{}", &RESULT[..20])).unwrap();
        std::fs::write(dir.path().join("vision.out"), "stdout, not a log\n").unwrap();
        let mut tail = LogTail::default();
        let first = tail.poll(dir.path()).unwrap();
        assert_eq!(first.len(), 1);
        assert_eq!(first[0].process, "vision");
        assert!(tail.poll(dir.path()).unwrap().is_empty(), "nothing new");
        // The line being written is read once it is whole.
        let mut text = std::fs::read_to_string(&log).unwrap();
        text.push_str(&RESULT[20..]);
        text.push('\n');
        std::fs::write(&log, text).unwrap();
        assert_eq!(tail.poll(dir.path()).unwrap().len(), 1);
        assert!(LogTail::default().poll(&dir.path().join("none")).is_err());
    }
}
