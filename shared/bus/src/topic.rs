//! What every sample type on the bus has in common: its topic name, how the bus may treat its
//! samples when a receiver falls behind, and a check receivers run before they trust a sample.

use core::fmt::Debug;

use iceoryx2::prelude::ZeroCopySend;

use crate::topics::Header;

/// What the bus does with a sample when a subscriber's buffer is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// Every sample reaches every subscriber: the publisher waits (up to
    /// [`DELIVERY_TIMEOUT`](crate::DELIVERY_TIMEOUT)) until the subscriber has room, and a
    /// subscriber that connects late still receives the most recent
    /// [`history`](Delivery::history) samples. Plans, outcomes, part arrivals and landings.
    Lossless,
    /// A full subscriber buffer drops its oldest sample; the publisher never waits. For streams
    /// where only the newest sample matters (arm state and command, camera frames, status).
    LatestWins,
}

impl Delivery {
    /// Samples a subscriber can hold before the policy above applies.
    pub const fn buffer(self) -> usize {
        match self {
            Delivery::Lossless => 64,
            Delivery::LatestWins => 8,
        }
    }

    /// Samples a publisher keeps for subscribers that connect after they were sent.
    pub const fn history(self) -> usize {
        match self {
            Delivery::Lossless => 16,
            Delivery::LatestWins => 1,
        }
    }

    /// Whether the oldest sample is overwritten when a subscriber's buffer is full.
    pub const fn overwrites(self) -> bool {
        matches!(self, Delivery::LatestWins)
    }
}

/// A fixed-size sample type with its topic.
///
/// Implemented by every type in [`topics`](crate::topics); the layout is `#[repr(C)]` and checked
/// at compile time, so every process of the cell agrees on it.
pub trait Topic: Copy + Debug + Default + ZeroCopySend + Send + 'static {
    /// The topic's service name, e.g. `arm/state`.
    const NAME: &'static str;
    /// What happens to samples a subscriber cannot take in time.
    const DELIVERY: Delivery;
    /// Publishers the topic admits at once (the cell's own plus tools that inject samples).
    const MAX_PUBLISHERS: usize = 4;

    /// The sample's common header.
    fn header(&self) -> &Header;

    /// The header, to number a sample as it is sent.
    fn header_mut(&mut self) -> &mut Header;

    /// Checks that every number is finite and every code in range, naming the first field that
    /// is not. A cell's subscriber calls it on every sample it receives, and hands on none that fails.
    fn validate(&self) -> Result<(), SampleError>;
}

/// Why a received sample cannot be trusted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleError {
    /// A float field holds NaN or ±∞.
    #[error("{topic}: field `{field}` is not finite ({value})")]
    NotFinite {
        topic: &'static str,
        field: &'static str,
        value: f64,
    },
    /// An integer field holds a value outside its documented range.
    #[error("{topic}: field `{field}` is {value}, allowed {allowed}")]
    OutOfRange {
        topic: &'static str,
        field: &'static str,
        value: i64,
        allowed: &'static str,
    },
    /// Any other broken field: a non-positive duration, text that is not UTF-8.
    #[error("{topic}: field `{field}` {why}")]
    Invalid {
        topic: &'static str,
        field: &'static str,
        why: &'static str,
    },
}

/// Fails with [`SampleError::NotFinite`] on the first non-finite value of `values`.
pub(crate) fn check_finite(topic: &'static str, field: &'static str, values: &[f64]) -> Result<(), SampleError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(SampleError::NotFinite { topic, field, value }),
        None => Ok(()),
    }
}

/// Fails with [`SampleError::OutOfRange`] unless `value <= max`.
pub(crate) fn check_at_most(
    topic: &'static str,
    field: &'static str,
    value: u32,
    max: u32,
    allowed: &'static str,
) -> Result<(), SampleError> {
    if value <= max {
        Ok(())
    } else {
        Err(SampleError::OutOfRange {
            topic,
            field,
            value: i64::from(value),
            allowed,
        })
    }
}
