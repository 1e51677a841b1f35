//! Samples for people: a sample as indented `key: value` lines (as `ros2 topic echo` prints
//! them) or as one line of JSON.

use serde::Serialize;
use serde_json::Value;

/// `sample` as indented `key: value` lines; arrays of numbers stay on one line.
pub fn to_text<T: Serialize>(sample: &T) -> String {
    let mut out = String::new();
    match serde_json::to_value(sample) {
        Ok(value) => write_value(&mut out, &value, 0),
        Err(e) => out.push_str(&format!("(cannot show the sample: {e})\n")),
    }
    out
}

/// `sample` as one line of JSON (non-finite numbers become `null`).
pub fn to_json<T: Serialize>(sample: &T) -> String {
    serde_json::to_string(sample).unwrap_or_else(|e| format!("{{\"error\":{:?}}}", e.to_string()))
}

fn write_value(out: &mut String, value: &Value, indent: usize) {
    let pad = "  ".repeat(indent);
    match value {
        Value::Object(map) => {
            for (key, v) in map {
                match v {
                    Value::Object(_) => {
                        out.push_str(&format!("{pad}{key}:\n"));
                        write_value(out, v, indent + 1);
                    }
                    _ => out.push_str(&format!("{pad}{key}: {}\n", inline(v))),
                }
            }
        }
        other => out.push_str(&format!("{pad}{}\n", inline(other))),
    }
}

fn inline(value: &Value) -> String {
    match value {
        Value::Array(items) => format!("[{}]", items.iter().map(inline).collect::<Vec<_>>().join(", ")),
        Value::Null => "NaN".into(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_bus::topics::{CameraMarkers, Header};

    #[test]
    fn samples_read_like_yaml_and_json() {
        let frame = CameraMarkers {
            header: Header::new(3, 2_000_000, 1),
            frame: 3,
            count: 2,
            _pad: 0,
            markers: [[0.1, 0.2], [0.3, f64::NAN], [0.0; 2], [0.0; 2]],
        };
        let text = to_text(&frame);
        assert!(
            text.starts_with("header:\n  seq: 3\n  time_ns: 2000000\n  throw_id: 1\nframe: 3\n"),
            "{text}"
        );
        assert!(
            text.contains("markers: [[0.1, 0.2], [0.3, NaN], [0.0, 0.0], [0.0, 0.0]]"),
            "{text}"
        );
        let json: Value = serde_json::from_str(&to_json(&frame)).unwrap();
        assert_eq!(json["header"]["seq"], 3);
        assert!(json["markers"][1][1].is_null());
    }
}
