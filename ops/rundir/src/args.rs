//! The numbers on the tools' command lines, checked as clap parses them: a NaN, an infinity, a
//! number out of its range ends the tool with exit code 2 and a message naming the argument
//! (clap's `invalid value '…' for '--duration <S>'`), before anything runs.

/// The longest time any tool waits or runs for, s (a year).
pub const MAX_SECONDS: f64 = 365.0 * 86_400.0;

/// A number a tool cannot take.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BadNumber {
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// NaN, an infinity, or outside the argument's range; `what` says what it should be.
    #[error("`{text}` is not {what}")]
    OutOfRange { text: String, what: &'static str },
}

/// A finite number within `[min, max]`; `what` says what it should be.
pub fn within(s: &str, min: f64, max: f64, what: &'static str) -> Result<f64, BadNumber> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (min..=max).contains(&v) => Ok(v),
        Ok(_) => Err(BadNumber::OutOfRange { text: s.into(), what }),
        Err(_) => Err(BadNumber::NotANumber(s.into())),
    }
}

/// A time in seconds above 0 and at most [`MAX_SECONDS`].
pub fn seconds(s: &str) -> Result<f64, BadNumber> {
    const WHAT: &str = "a number of seconds above 0, at most a year (31536000)";
    match within(s, 0.0, MAX_SECONDS, WHAT)? {
        v if v > 0.0 => Ok(v),
        _ => Err(BadNumber::OutOfRange {
            text: s.into(),
            what: WHAT,
        }),
    }
}

/// A time in seconds from 0 to [`MAX_SECONDS`].
pub fn seconds_or_zero(s: &str) -> Result<f64, BadNumber> {
    within(s, 0.0, MAX_SECONDS, "a number of seconds from 0 to a year (31536000)")
}

/// A pace factor: from 0.001 to 1000.
pub fn speed(s: &str) -> Result<f64, BadNumber> {
    within(s, 1e-3, 1e3, "a pace factor from 0.001 to 1000")
}

/// A coordinate of a goal (x m, y m, φ degrees, ẏ m/s): within ±1000.
pub fn goal_value(s: &str) -> Result<f64, BadNumber> {
    within(s, -1e3, 1e3, "a goal coordinate within ±1000")
}

/// `seconds` as a [`std::time::Duration`] (any value the parsers above accept converts).
pub fn duration(seconds: f64) -> std::time::Duration {
    std::time::Duration::try_from_secs_f64(seconds.clamp(0.0, MAX_SECONDS)).unwrap_or(std::time::Duration::ZERO)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absurd_numbers_are_refused() {
        for bad in ["1e300", "-1", "NaN", "nan", "inf", "-inf", "0", "x", ""] {
            assert!(seconds(bad).is_err(), "{bad}");
            assert!(speed(bad).is_err(), "{bad}");
        }
        for bad in ["1e300", "-1", "NaN", "inf", "x"] {
            assert!(seconds_or_zero(bad).is_err(), "{bad}");
        }
        for bad in ["1e300", "-1e300", "NaN", "inf", "1001"] {
            assert!(goal_value(bad).is_err(), "{bad}");
        }
        assert_eq!(seconds("1.5"), Ok(1.5));
        assert_eq!(seconds_or_zero("0"), Ok(0.0));
        assert_eq!(speed("1e-3"), Ok(0.001));
        assert_eq!(goal_value("-0.03061"), Ok(-0.03061));
        assert!(seconds("1e300").unwrap_err().to_string().contains("seconds"));
        assert!(speed("1e-300").unwrap_err().to_string().contains("pace factor"));
        assert_eq!(seconds("x"), Err(BadNumber::NotANumber("x".into())));
    }

    #[test]
    fn every_accepted_time_is_a_duration() {
        assert_eq!(duration(MAX_SECONDS).as_secs(), 31_536_000);
        assert_eq!(duration(0.25), std::time::Duration::from_millis(250));
        assert_eq!(duration(f64::NAN), std::time::Duration::ZERO);
    }
}
