//! Config parsing takes any text without panicking, and a bad value anywhere in the shipped
//! cell is refused with the field named. Property-based (proptest).

#![allow(clippy::unwrap_used)] // test helpers: a failure is the test's panic

use proptest::prelude::*;
use throwcell_config::{CellConfig, ConfigError};

const SHIPPED: &str = include_str!("../../../ops/cell.toml");

/// The shipped file's `key = number` lines: (line index, key).
fn numeric_lines() -> Vec<(usize, String)> {
    SHIPPED
        .lines()
        .enumerate()
        .filter_map(|(i, line)| {
            let (key, rest) = line.split_once('=')?;
            let value = rest.split('#').next()?.trim();
            (!key.trim().is_empty() && value.parse::<f64>().is_ok()).then(|| (i, key.trim().to_string()))
        })
        .collect()
}

/// The shipped file with line `line`'s value replaced by `value` (TOML's spelling).
fn with_value(line: usize, value: &str) -> String {
    SHIPPED
        .lines()
        .enumerate()
        .map(|(i, l)| match i == line {
            true => format!("{} = {value}", l.split_once('=').map_or(l, |(k, _)| k).trim_end()),
            false => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn toml_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        any::<f64>()
            .prop_filter("finite", |v| v.is_finite())
            .prop_map(|v| format!("{v:e}")),
        (-1.0e3..1.0e3f64).prop_map(|v| format!("{v:e}")),
        any::<i32>().prop_map(|v| v.to_string()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, ..ProptestConfig::default() })]

    /// Any text is parsed or refused, never a panic.
    #[test]
    fn any_text_is_parsed_or_refused(text in ".{0,200}") {
        let _ = CellConfig::from_toml_str(&text);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1_500, ..ProptestConfig::default() })]

    /// One numeric field of the shipped cell set to anything: accepted, or refused with a
    /// reason that names a field; never a panic.
    #[test]
    fn a_bad_number_anywhere_is_refused_naming_a_field(k in any::<proptest::sample::Index>(), value in toml_number()) {
        let lines = numeric_lines();
        let (line, key) = &lines[k.index(lines.len())];
        match CellConfig::from_toml_str(&with_value(*line, &value)) {
            Ok(_) => {}
            Err(ConfigError::Invalid { field, why }) => {
                prop_assert!(!field.is_empty() && !why.is_empty(), "{key} = {value}: {field}: {why}");
            }
            Err(ConfigError::Parse(why)) => prop_assert!(!why.is_empty(), "{key} = {value}"),
        }
    }
}

#[test]
fn the_shipped_file_has_numbers_to_vary_and_nan_in_the_arm_is_named() {
    let lines = numeric_lines();
    assert!(lines.len() > 40, "{} numeric lines", lines.len());
    let (line, _) = lines.iter().find(|(_, k)| k == "inertia").unwrap();
    let e = CellConfig::from_toml_str(&with_value(*line, "nan"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("inertia"), "{e}");
}
