//! The channels the live view and the export share, in one Foxglove context: the scene, a
//! JSON channel per bus topic (named after it: `/arm/state` for `arm/state`), the derived
//! `/arm/tracking` and `/throw/errors`, and the processes' logs. Every message is logged at
//! its cell time.

use crate::derived::{ArmTracking, Derived, Deriver, ThrowErrors};
use crate::geometry::Geometry;
use crate::logs::to_log;
use crate::sample::Sample;
use crate::scene::{Scene, SceneMessage};
use crate::topics::*;
use foxglove::messages::{FrameTransforms, Log, SceneUpdate};
use foxglove::{Channel, Context, Encode};
use std::sync::Arc;
use throwcell_rundir::logline::LogLine;

/// The scene's channel (`foxglove.SceneUpdate`).
pub const SCENE_TOPIC: &str = "/scene";
/// The frames' channel (`foxglove.FrameTransforms`).
pub const TRANSFORMS_TOPIC: &str = "/scene/transforms";
/// The logs' channel (`foxglove.Log`).
pub const LOG_TOPIC: &str = "/log";
/// The derived channels.
pub const TRACKING_TOPIC: &str = "/arm/tracking";
pub const ERRORS_TOPIC: &str = "/throw/errors";

/// The channel of bus topic `topic`: `/arm/state` for `arm/state`.
pub fn topic_channel(topic: &str) -> String {
    format!("/{topic}")
}

/// Every channel the bridge advertises, in no particular order.
pub fn channel_topics() -> Vec<String> {
    let mut all: Vec<String> = [SCENE_TOPIC, TRANSFORMS_TOPIC, LOG_TOPIC, TRACKING_TOPIC, ERRORS_TOPIC]
        .map(String::from)
        .to_vec();
    all.extend(crate::sample::TOPICS.iter().map(|t| topic_channel(t)));
    all
}

/// Declares the JSON channels of the bus topics and how a sample goes onto its own.
macro_rules! topic_channels {
    ($($variant:ident => $field:ident: $json:ident),* $(,)?) => {
        /// A JSON channel per bus topic.
        struct TopicChannels {
            $($field: Channel<$json>,)*
        }

        impl TopicChannels {
            fn new(ctx: &Arc<Context>) -> TopicChannels {
                TopicChannels {
                    $($field: channel(ctx, &topic_channel(<throwcell_bus::topics::$variant as throwcell_bus::Topic>::NAME)),)*
                }
            }

            fn log(&self, sample: &Sample) {
                let ns = sample.time_ns();
                match sample {
                    $(Sample::$variant(s) => self.$field.log_with_time(&$json::from(s), ns),)*
                }
            }
        }
    };
}

topic_channels!(
    ArmState => arm_state: ArmStateJson,
    ArmCommand => arm_command: ArmCommandJson,
    ArmLoad => arm_load: ArmLoadJson,
    CameraMarkers => camera_markers: CameraMarkersJson,
    FrameAck => frame_ack: FrameAckJson,
    CellStatus => cell_status: CellStatusJson,
    CellLanding => cell_landing: CellLandingJson,
    ConveyorPart => conveyor_part: ConveyorPartJson,
    ConveyorRoute => conveyor_route: ConveyorRouteJson,
    PalletSwapped => pallet_swapped: PalletSwappedJson,
    PlanRequest => plan_request: PlanRequestJson,
    PlanTrajectory => plan_trajectory: PlanTrajectoryJson,
    ThrowStarted => throw_started: ThrowStartedJson,
    ThrowOutcome => throw_outcome: ThrowOutcomeJson,
    RecordAck => record_ack: RecordAckJson,
);

fn channel<T: Encode>(ctx: &Arc<Context>, topic: &str) -> Channel<T> {
    ctx.channel_builder(topic).build::<T>()
}

/// Turns samples and log lines into messages on the context's channels.
pub struct Bridge {
    scene: Scene,
    deriver: Deriver,
    topics: TopicChannels,
    scene_channel: Channel<SceneUpdate>,
    transforms: Channel<FrameTransforms>,
    logs: Channel<Log>,
    tracking: Channel<ArmTracking>,
    errors: Channel<ThrowErrors>,
}

impl Bridge {
    /// Every channel, made on `ctx` at once (so that a viewer sees them all advertised).
    pub fn new(ctx: &Arc<Context>, geo: Geometry) -> Bridge {
        Bridge {
            scene: Scene::new(geo.clone()),
            deriver: Deriver::new(geo),
            topics: TopicChannels::new(ctx),
            scene_channel: channel(ctx, SCENE_TOPIC),
            transforms: channel(ctx, TRANSFORMS_TOPIC),
            logs: channel(ctx, LOG_TOPIC),
            tracking: channel(ctx, TRACKING_TOPIC),
            errors: channel(ctx, ERRORS_TOPIC),
        }
    }

    /// Logs `sample` on its topic's channel, and what it changes of the scene and the derived
    /// channels.
    pub fn take(&mut self, sample: &Sample) {
        let ns = sample.time_ns();
        self.topics.log(sample);
        for m in self.scene.take(sample) {
            match m {
                SceneMessage::Update(u) => self.scene_channel.log_with_time(&u, ns),
                SceneMessage::Transforms(t) => self.transforms.log_with_time(&t, ns),
            }
        }
        match self.deriver.take(sample) {
            Some(Derived::Tracking(t)) => self.tracking.log_with_time(&t, ns),
            Some(Derived::Errors(e)) => self.errors.log_with_time(&e, ns),
            None => {}
        }
    }

    /// Logs `line` at cell time `cell_ns`.
    pub fn log_line(&self, line: &LogLine, cell_ns: u64) {
        self.logs.log_with_time(&to_log(line, cell_ns), cell_ns);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_config::CellConfig;

    #[test]
    fn every_channel_is_made_with_a_schema_foxglove_decodes() {
        let ctx = Context::new();
        let _bridge = Bridge::new(&ctx, Geometry::from_config(&CellConfig::default()).unwrap());
        let topics = channel_topics();
        assert_eq!(topics.len(), 5 + 15);
        for topic in &topics {
            let c = ctx
                .get_channel_by_topic(topic)
                .unwrap_or_else(|| panic!("no channel {topic}"));
            let schema = c.schema().unwrap();
            match c.message_encoding() {
                "json" => {
                    assert_eq!(schema.encoding, "jsonschema", "{topic}");
                    let s: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
                    assert_eq!(s["type"], "object", "{topic}");
                }
                "protobuf" => assert!(schema.name.starts_with("foxglove."), "{topic}"),
                other => panic!("{topic}: {other}"),
            }
        }
        assert_eq!(topic_channel("arm/state"), "/arm/state");
    }
}
