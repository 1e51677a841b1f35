//! Every topic of the cell by name, for tools that are told a topic at run time (echo, hz,
//! record, replay). A new topic is a sample type in [`topics`](crate::topics) and one line in
//! the list of [`with_topics!`](crate::with_topics).

use crate::topics::{
    ArmCommand, ArmLoad, ArmState, CameraMarkers, CellLanding, CellStatus, ConveyorPart, ConveyorRoute, FrameAck,
    PalletSwapped, PlanRequest, PlanTrajectory, RecordAck, ThrowOutcome, ThrowStarted,
};
use crate::{RawSample, Topic};
use serde::Serialize;

/// Work to do with the sample type of a topic chosen at run time.
pub trait TopicVisitor {
    type Output;
    fn visit<T: RawSample + Serialize>(self) -> Self::Output;
}

/// A topic name that is not one of the cell's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown topic {name:?}; the topics are: {}", TOPIC_NAMES.join(", "))]
pub struct UnknownTopic {
    pub name: String,
}

/// The list: [`TOPIC_NAMES`] and [`visit_topic`] from one list of sample types.
macro_rules! registry {
    ($($ty:ty),* $(,)?) => {
        /// The cell's topics, in the order the tools list them.
        pub const TOPIC_NAMES: &[&str] = &[$(<$ty as Topic>::NAME),*];

        /// Runs `visitor` with the sample type of topic `name`.
        pub fn visit_topic<V: TopicVisitor>(name: &str, visitor: V) -> Result<V::Output, UnknownTopic> {
            $(
                if name == <$ty as Topic>::NAME {
                    return Ok(visitor.visit::<$ty>());
                }
            )*
            Err(UnknownTopic { name: name.to_owned() })
        }
    };
}

/// Calls the macro `$m` with every topic's sample type, in the order the tools list them:
/// `$m!(ArmState, ArmCommand, …)`. The one list of the cell's topics; code that needs each
/// topic's type (a tool's onlookers, a decoder by type) takes it from here, with the types of
/// [`topics`](crate::topics) in scope.
#[macro_export]
macro_rules! with_topics {
    ($m:ident) => {
        $m! {
            ArmState,
            ArmCommand,
            ArmLoad,
            CameraMarkers,
            FrameAck,
            CellStatus,
            CellLanding,
            ConveyorPart,
            ConveyorRoute,
            PalletSwapped,
            PlanRequest,
            PlanTrajectory,
            ThrowStarted,
            ThrowOutcome,
            RecordAck
        }
    };
}

with_topics!(registry);

/// Checks a topic name (a clap value parser): the name, or an error listing the valid ones.
pub fn topic_name(name: &str) -> Result<String, UnknownTopic> {
    match TOPIC_NAMES.contains(&name) {
        true => Ok(name.to_owned()),
        false => Err(UnknownTopic { name: name.to_owned() }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Size;
    impl TopicVisitor for Size {
        type Output = usize;
        fn visit<T: RawSample + Serialize>(self) -> usize {
            size_of::<T>()
        }
    }

    #[test]
    fn every_listed_topic_can_be_visited_once() {
        for name in TOPIC_NAMES {
            assert!(visit_topic(name, Size).unwrap() >= 24, "{name}");
            assert_eq!(TOPIC_NAMES.iter().filter(|n| *n == name).count(), 1, "{name}");
        }
        assert_eq!(TOPIC_NAMES.len(), 15);
        assert_eq!(visit_topic("camera/markers", Size), Ok(104));
    }

    #[test]
    fn unknown_topics_name_the_valid_ones() {
        let e = visit_topic("camera/marker", Size).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("\"camera/marker\"") && text.contains("camera/markers") && text.contains("throw/outcome")
        );
        assert!(topic_name("").is_err());
        assert_eq!(topic_name("arm/state"), Ok("arm/state".to_owned()));
    }
}
