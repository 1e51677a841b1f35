//! Recordings of the bus: `recording.mcap` in a run directory, an [MCAP](https://mcap.dev)
//! file that any MCAP tool can list and read.
//!
//! - One channel per topic (`arm/state`, …), message encoding [`MESSAGE_ENCODING`]: each
//!   message is the sample's raw bytes, exactly as the bus carried them (`#[repr(C)]`, little
//!   endian, no padding; see `throwcell_bus::RawSample`), so that a replay is bit-exact.
//! - Each channel's schema is named after the Rust type (`throwcell::ArmState`), encoding
//!   [`SCHEMA_ENCODING`]; its data is a JSON object
//!   `{"rust_type": "throwcell::ArmState", "size": 56, "layout": "repr(C), little endian, no padding"}`.
//!   The channel's metadata says how the bus delivered it (`delivery`: `lossless` or
//!   `newest-wins`).
//! - `log_time` is when the recorder received the sample (ns since 1970, UTC, advancing on the
//!   monotonic clock from the recording's start); `publish_time` is the sample's cell time
//!   (`header.time_ns`, ns; simulated time in lock-step); `sequence` counts the channel's
//!   messages from 0.
//! - A metadata record `throwcell/recorder` holds the cell's name and, per topic,
//!   `seq_gaps/<topic>`: samples whose sequence number was skipped (missed, or never sent).
//!
//! Chunks are uncompressed and written whole, at least every half second, so that a file whose
//! recorder was killed can still be read up to its last whole chunk ([`Recording::cut_short`]).

mod read;
mod write;

pub use read::{RecordedMessage, Recording, RecordingChannel};
pub use write::{ChannelId, RecordingWriter};

use std::path::PathBuf;

/// The message encoding of every channel: a sample's raw bytes.
pub const MESSAGE_ENCODING: &str = "throwcell-raw";
/// The schema encoding of every channel: a JSON object naming the Rust type and its size.
pub const SCHEMA_ENCODING: &str = "throwcell-layout+json";
/// The layout every sample has, as the schema states it.
pub const LAYOUT: &str = "repr(C), little endian, no padding";
/// Name of the metadata record the recorder writes at the end.
pub const RECORDER_METADATA: &str = "throwcell/recorder";

/// What a channel carries: a topic and the layout of its samples.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicLayout {
    pub topic: String,
    /// The Rust type's name on the bus, e.g. `throwcell::ArmState`.
    pub type_name: String,
    /// Bytes of one sample.
    pub size: usize,
    /// `lossless` or `newest-wins`.
    pub delivery: String,
}

impl TopicLayout {
    /// The layout of topic type `T`.
    pub fn of<T: throwcell_bus::RawSample>() -> TopicLayout {
        TopicLayout {
            topic: T::NAME.into(),
            type_name: T::type_name_on_bus().into(),
            size: size_of::<T>(),
            delivery: match T::DELIVERY {
                throwcell_bus::Delivery::Lossless => "lossless",
                throwcell_bus::Delivery::LatestWins => "newest-wins",
            }
            .into(),
        }
    }
}

/// The schema data of a channel.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
struct SchemaData {
    rust_type: String,
    size: usize,
    layout: String,
}

/// Why a recording cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    #[error("{path}: channel {topic:?} is not a throwcell recording's: {why}")]
    ForeignChannel { path: PathBuf, topic: String, why: String },
    #[error("{path}: topic {topic:?} recorded twice")]
    DuplicateTopic { path: PathBuf, topic: String },
    #[error("{path}: {topic} holds {found}-byte samples of {type_name}, this build's are {expected} bytes")]
    Layout {
        path: PathBuf,
        topic: String,
        type_name: String,
        found: usize,
        expected: usize,
    },
    #[error("a sample of {got} bytes on a channel of {expected}-byte samples")]
    SampleSize { got: usize, expected: usize },
    #[error("no channel {0}")]
    UnknownChannel(usize),
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_bus::topics::{ArmState, Header, ThrowOutcome};
    use throwcell_bus::RawSample;

    fn state(seq: u64) -> ArmState {
        ArmState {
            header: Header::new(seq, seq * 1_000_000, 0),
            tick: seq,
            theta: -0.5 + seq as f64 * 1e-3,
            ..ArmState::default()
        }
    }

    #[test]
    fn samples_come_back_byte_for_byte_in_receive_order() {
        let dir = tempfile::tempdir().unwrap();
        let path = crate::RunDir::new(dir.path()).recording();
        let mut w = RecordingWriter::create(&path).unwrap();
        let arm = w.add_topic(&TopicLayout::of::<ArmState>()).unwrap();
        let outcome = w.add_topic(&TopicLayout::of::<ThrowOutcome>()).unwrap();
        for k in 1..=3 {
            let s = state(k);
            w.write(arm, 100 + 10 * k, s.header.time_ns, s.as_bytes()).unwrap();
        }
        let o = ThrowOutcome {
            header: Header::new(1, 2_500_000, 1),
            ..ThrowOutcome::default()
        };
        w.write(outcome, 115, o.header.time_ns, o.as_bytes()).unwrap();
        assert!(matches!(
            w.write(arm, 0, 0, &[1, 2, 3]),
            Err(RecordingError::SampleSize { got: 3, expected: 56 })
        ));
        w.flush().unwrap();
        // What a reader sees while the recorder still writes (or after it was killed).
        let partial = dir.path().join("partial.mcap");
        std::fs::copy(&path, &partial).unwrap();
        w.write(arm, 200, 4_000_000, state(4).as_bytes()).unwrap();
        w.finish(BTreeMapOf::from([("cell".to_string(), "north".to_string())]))
            .unwrap();

        let rec = Recording::read(&path).unwrap();
        assert!(!rec.cut_short);
        assert_eq!(rec.recorder.as_ref().unwrap()["cell"], "north");
        assert_eq!(
            rec.channels,
            vec![
                RecordingChannel {
                    topic: "arm/state".into(),
                    type_name: "throwcell::ArmState".into(),
                    size: 56
                },
                RecordingChannel {
                    topic: "throw/outcome".into(),
                    type_name: "throwcell::ThrowOutcome".into(),
                    size: size_of::<ThrowOutcome>()
                },
            ]
        );
        let states = rec.samples::<ArmState>().unwrap();
        assert_eq!(states.len(), 4);
        assert_eq!(states[1].1.as_bytes(), state(2).as_bytes());
        assert_eq!(rec.samples::<ThrowOutcome>().unwrap()[0].1.as_bytes(), o.as_bytes());
        let order: Vec<u64> = rec.in_receive_order(|_| true).iter().map(|m| m.log_time_ns).collect();
        assert_eq!(order, [110, 115, 120, 130, 200]);
        assert_eq!(rec.messages[0].publish_time_ns, 1_000_000);

        let cut = Recording::read(&partial).unwrap();
        assert!(cut.cut_short && cut.recorder.is_none());
        assert_eq!(cut.messages.len(), 4);
    }

    #[test]
    fn what_is_not_a_recording_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.mcap");
        std::fs::write(&path, b"not an mcap file at all").unwrap();
        assert!(Recording::read(&path).is_err());
        assert!(matches!(
            Recording::read(&dir.path().join("missing.mcap")),
            Err(RecordingError::Io { .. })
        ));
        let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&path).unwrap())).unwrap();
        let schema = w.add_schema("x", "jsonschema", b"{}").unwrap();
        let c = w.add_channel(schema, "arm/state", "json", &BTreeMapOf::new()).unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: c,
                sequence: 0,
                log_time: 0,
                publish_time: 0,
            },
            b"{}",
        )
        .unwrap();
        w.finish().unwrap();
        drop(w);
        assert!(matches!(
            Recording::read(&path),
            Err(RecordingError::ForeignChannel { .. })
        ));
    }

    type BTreeMapOf = std::collections::BTreeMap<String, String>;
}
