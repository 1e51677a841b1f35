//! Every topic of the cell by name, for tools that are told a topic on the command line.

use serde::Serialize;
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmState, CameraMarkers, CellLanding, CellStatus, ConveyorPart, PlanRequest, PlanTrajectory,
    ThrowOutcome, ThrowStarted,
};
use throwcell_bus::{RawSample, Topic};

/// The cell's topics, in the order the tools list them.
pub const TOPIC_NAMES: [&str; 11] = [
    ArmState::NAME,
    ArmCommand::NAME,
    ArmLoad::NAME,
    CameraMarkers::NAME,
    CellStatus::NAME,
    CellLanding::NAME,
    ConveyorPart::NAME,
    PlanRequest::NAME,
    PlanTrajectory::NAME,
    ThrowStarted::NAME,
    ThrowOutcome::NAME,
];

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

/// Runs `visitor` with the sample type of topic `name`.
pub fn visit_topic<V: TopicVisitor>(name: &str, visitor: V) -> Result<V::Output, UnknownTopic> {
    Ok(match name {
        ArmState::NAME => visitor.visit::<ArmState>(),
        ArmCommand::NAME => visitor.visit::<ArmCommand>(),
        ArmLoad::NAME => visitor.visit::<ArmLoad>(),
        CameraMarkers::NAME => visitor.visit::<CameraMarkers>(),
        CellStatus::NAME => visitor.visit::<CellStatus>(),
        CellLanding::NAME => visitor.visit::<CellLanding>(),
        ConveyorPart::NAME => visitor.visit::<ConveyorPart>(),
        PlanRequest::NAME => visitor.visit::<PlanRequest>(),
        PlanTrajectory::NAME => visitor.visit::<PlanTrajectory>(),
        ThrowStarted::NAME => visitor.visit::<ThrowStarted>(),
        ThrowOutcome::NAME => visitor.visit::<ThrowOutcome>(),
        _ => return Err(UnknownTopic { name: name.to_owned() }),
    })
}

/// Checks a topic name (a clap value parser): the name, or an error listing the valid ones.
pub fn topic_name(name: &str) -> Result<String, UnknownTopic> {
    match TOPIC_NAMES.contains(&name) {
        true => Ok(name.to_owned()),
        false => Err(UnknownTopic { name: name.to_owned() }),
    }
}

/// A topic's name as a file name: `camera/markers` → `camera_markers`.
pub fn file_stem(topic: &str) -> String {
    topic.replace('/', "_")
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
    fn every_listed_topic_can_be_visited() {
        for name in TOPIC_NAMES {
            assert!(visit_topic(name, Size).unwrap() >= 24, "{name}");
        }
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
        assert_eq!(file_stem("arm/state"), "arm_state");
    }
}
