//! Intervals of arrival orientation φ: the band a landing point can be reached with, its
//! union and its description.

use std::f64::consts::{PI, TAU};

/// An interval of arrival orientation, rad; `min` in [−π, π), `max` ≥ `min`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhiInterval {
    pub min: f64,
    pub max: f64,
}

impl PhiInterval {
    /// The intervals of (min, max) pairs, as a plan's reachable band carries them.
    pub fn from_pairs(pairs: &[[f64; 2]]) -> Vec<PhiInterval> {
        pairs.iter().map(|&[min, max]| PhiInterval { min, max }).collect()
    }

    /// Does it contain `phi` (modulo 2π)?
    pub fn contains(&self, phi: f64) -> bool {
        let k = ((self.min - phi) / TAU).ceil();
        phi + k * TAU <= self.max
    }
}

/// "31°–86°" or "31°–86° and 120°–130°"; "no orientation" when empty.
pub fn describe(intervals: &[PhiInterval]) -> String {
    if intervals.is_empty() {
        return "no orientation".into();
    }
    intervals
        .iter()
        .map(|i| format!("{:.0}°–{:.0}°", i.min.to_degrees(), i.max.to_degrees()))
        .collect::<Vec<_>>()
        .join(" and ")
}

/// The interval from `lo` to `hi` (unwrapped), shifted so that `min` is in [−π, π); all of
/// [−π, π] if it spans a full turn.
pub(crate) fn normalise(lo: f64, hi: f64) -> PhiInterval {
    if hi - lo >= TAU {
        return PhiInterval { min: -PI, max: PI };
    }
    let shift = TAU * ((lo + PI) / TAU).floor();
    PhiInterval {
        min: lo - shift,
        max: hi - shift,
    }
}

/// The union of intervals, sorted and merged where they overlap.
pub fn merge(mut v: Vec<PhiInterval>) -> Vec<PhiInterval> {
    v.sort_by(|a, b| a.min.total_cmp(&b.min));
    let mut out: Vec<PhiInterval> = Vec::new();
    for i in v {
        match out.last_mut() {
            Some(last) if i.min <= last.max => last.max = last.max.max(i.max),
            _ => out.push(i),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_merge_and_wrap() {
        let m = merge(vec![
            normalise(0.1, 0.5),
            normalise(0.4, 0.9),
            normalise(TAU + 2.0, TAU + 2.5),
        ]);
        assert_eq!(m.len(), 2);
        assert!((m[0].min - 0.1).abs() < 1e-12 && (m[0].max - 0.9).abs() < 1e-12);
        assert!((m[1].min - 2.0).abs() < 1e-12);
        assert!(m[1].contains(2.2 - TAU) && !m[1].contains(1.0));
        assert_eq!(normalise(0.0, 7.0), PhiInterval { min: -PI, max: PI });
        assert_eq!(describe(&m[..1]), "6°–52°");
    }
}
