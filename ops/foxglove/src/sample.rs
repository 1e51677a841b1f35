//! A sample of any topic, as the bridge takes it from the bus or from a recording.

use throwcell_bus::registry::{visit_topic, TopicVisitor};
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmState, CameraMarkers, CellLanding, CellStatus, ConveyorPart, ConveyorRoute, FrameAck,
    PalletSwapped, PlanRequest, PlanTrajectory, RecordAck, ThrowOutcome, ThrowStarted,
};
use throwcell_bus::{RawSample, Topic};

/// Declares [`Sample`] with a variant per topic type, and what every variant answers alike.
macro_rules! samples {
    ($($ty:ident),* $(,)?) => {
        /// One sample of one of the cell's topics. A plan (512 bytes) is held as it is, like
        /// the rest: a sample is copied a few times, never stored in bulk.
        #[derive(Debug, Clone, Copy, PartialEq)]
        #[allow(clippy::large_enum_variant)]
        pub enum Sample {
            $($ty($ty),)*
        }

        impl Sample {
            /// The topic's name, e.g. `arm/state`.
            pub fn topic(&self) -> &'static str {
                match self {
                    $(Sample::$ty(_) => <$ty as Topic>::NAME,)*
                }
            }

            /// The sample's cell time, ns.
            pub fn time_ns(&self) -> u64 {
                match self {
                    $(Sample::$ty(s) => s.header.time_ns,)*
                }
            }
        }

        $(impl From<$ty> for Sample {
            fn from(s: $ty) -> Self {
                Sample::$ty(s)
            }
        })*

        /// Every topic's name, in the order of [`Sample`]'s variants.
        pub const TOPICS: &[&str] = &[$(<$ty as Topic>::NAME),*];
    };
}

throwcell_bus::with_topics!(samples);

/// Decodes the raw bytes of a sample of `topic` (as `recording.mcap` holds them).
struct Decode<'a>(&'a [u8]);

impl TopicVisitor for Decode<'_> {
    type Output = Option<Sample>;

    fn visit<T: RawSample + serde::Serialize>(self) -> Option<Sample> {
        let sample = T::from_bytes(self.0)?;
        // Every topic type is one of `Sample`'s; the bytes are known to be a `T`.
        let any: &dyn core::any::Any = &sample;
        macro_rules! try_each {
            ($($ty:ident),*) => {$(
                if let Some(s) = any.downcast_ref::<$ty>() {
                    return Some(Sample::$ty(*s));
                }
            )*};
        }
        throwcell_bus::with_topics!(try_each);
        None
    }
}

impl Sample {
    /// The sample of `topic` whose raw bytes are `bytes`; `None` for an unknown topic or bytes
    /// of the wrong size.
    pub fn decode(topic: &str, bytes: &[u8]) -> Option<Sample> {
        visit_topic(topic, Decode(bytes)).ok().flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_bus::registry::TOPIC_NAMES;
    use throwcell_bus::topics::Header;

    #[test]
    fn every_topic_decodes_from_its_bytes() {
        assert_eq!(TOPICS.len(), TOPIC_NAMES.len());
        assert!(TOPIC_NAMES.iter().all(|t| TOPICS.contains(t)));
        let s = ArmState {
            header: Header::new(1, 42, 0),
            theta: 0.5,
            ..ArmState::default()
        };
        let back = Sample::decode("arm/state", s.as_bytes()).unwrap();
        assert_eq!(back, Sample::ArmState(s));
        assert_eq!((back.topic(), back.time_ns()), ("arm/state", 42));
        assert_eq!(Sample::decode("arm/state", &[0; 3]), None);
        assert_eq!(Sample::decode("no/topic", s.as_bytes()), None);
    }
}
