//! Reading `recording.mcap`.

use super::{RecordingError, SchemaData, MESSAGE_ENCODING, RECORDER_METADATA, SCHEMA_ENCODING};
use std::collections::BTreeMap;
use std::path::Path;
use throwcell_bus::RawSample;

/// A channel of a recording: its topic and the layout of its samples.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingChannel {
    pub topic: String,
    pub type_name: String,
    pub size: usize,
}

/// One recorded sample.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedMessage {
    /// Index into [`Recording::channels`].
    pub channel: usize,
    /// When the recorder received it, ns since 1970 (UTC).
    pub log_time_ns: u64,
    /// The sample's cell time, ns.
    pub publish_time_ns: u64,
    pub data: Vec<u8>,
}

/// A whole recording, in file order.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    pub channels: Vec<RecordingChannel>,
    pub messages: Vec<RecordedMessage>,
    /// The recorder's `throwcell/recorder` metadata, when it finished.
    pub recorder: Option<BTreeMap<String, String>>,
    /// Whether the file ended before its footer (its recorder was killed, or is still
    /// writing): what it holds up to its last whole chunk is read.
    pub cut_short: bool,
}

impl Recording {
    /// Reads `path`. A file cut short is read up to its last whole record.
    pub fn read(path: &Path) -> Result<Recording, RecordingError> {
        let bytes = std::fs::read(path).map_err(|source| RecordingError::Io {
            path: path.into(),
            source,
        })?;
        let mcap_error = |source| RecordingError::Mcap {
            path: path.into(),
            source,
        };
        let stream = mcap::MessageStream::new_with_options(&bytes, mcap::read::Options::IgnoreEndMagic.into())
            .map_err(mcap_error)?;
        let summary = mcap::Summary::read(&bytes).ok().flatten();
        let mut rec = Recording::default();
        let mut ids: BTreeMap<u16, usize> = BTreeMap::new();
        if let Some(summary) = &summary {
            let mut known: Vec<_> = summary.channels.values().collect();
            known.sort_by_key(|c| c.id);
            for c in known {
                rec.add_channel(path, c, &mut ids)?;
            }
        }
        for message in stream {
            let message = match message {
                Ok(m) => m,
                Err(e) if rec.messages.is_empty() && !unfinished(&e) => return Err(mcap_error(e)),
                Err(_) => {
                    rec.cut_short = true;
                    break;
                }
            };
            let channel = match ids.get(&message.channel.id) {
                Some(&c) => c,
                None => rec.add_channel(path, &message.channel, &mut ids)?,
            };
            rec.messages.push(RecordedMessage {
                channel,
                log_time_ns: message.log_time,
                publish_time_ns: message.publish_time,
                data: message.data.into_owned(),
            });
        }
        rec.cut_short |= summary.is_none();
        rec.recorder = summary.as_ref().and_then(|s| recorder_metadata(&bytes, s));
        Ok(rec)
    }

    fn add_channel(
        &mut self,
        path: &Path,
        channel: &mcap::Channel,
        ids: &mut BTreeMap<u16, usize>,
    ) -> Result<usize, RecordingError> {
        let c = channel_of(path, channel)?;
        if self.channels.iter().any(|k| k.topic == c.topic) {
            return Err(RecordingError::DuplicateTopic {
                path: path.into(),
                topic: c.topic,
            });
        }
        self.channels.push(c);
        ids.insert(channel.id, self.channels.len() - 1);
        Ok(self.channels.len() - 1)
    }

    /// The index of `topic`'s channel.
    pub fn channel(&self, topic: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.topic == topic)
    }

    /// The recorded samples of topic `T` with their receive times (ns since 1970); none when
    /// the topic was not recorded. Fails when its samples are not `T`'s size.
    pub fn samples<T: RawSample>(&self) -> Result<Vec<(u64, T)>, RecordingError> {
        let Some(c) = self.channel(T::NAME) else {
            return Ok(Vec::new());
        };
        let size = self.channels[c].size;
        if size != size_of::<T>() {
            return Err(RecordingError::SampleSize {
                got: size,
                expected: size_of::<T>(),
            });
        }
        Ok(self
            .messages
            .iter()
            .filter(|m| m.channel == c)
            .filter_map(|m| T::from_bytes(&m.data).map(|s| (m.log_time_ns, s)))
            .collect())
    }

    /// The messages of the channels `wanted` accepts, ordered by receive time (ties keep the
    /// order of the file).
    pub fn in_receive_order(&self, wanted: impl Fn(&RecordingChannel) -> bool) -> Vec<&RecordedMessage> {
        let mut out: Vec<&RecordedMessage> = self
            .messages
            .iter()
            .filter(|m| wanted(&self.channels[m.channel]))
            .collect();
        out.sort_by_key(|m| m.log_time_ns);
        out
    }
}

/// Whether `e` is what the end of a file still being written (or cut short) gives.
fn unfinished(e: &mcap::McapError) -> bool {
    matches!(e, mcap::McapError::UnexpectedEof | mcap::McapError::UnexpectedEoc)
}

fn channel_of(path: &Path, channel: &mcap::Channel) -> Result<RecordingChannel, RecordingError> {
    let foreign = |why: String| RecordingError::ForeignChannel {
        path: path.into(),
        topic: channel.topic.clone(),
        why,
    };
    if channel.message_encoding != MESSAGE_ENCODING {
        return Err(foreign(format!(
            "message encoding {:?}, not {MESSAGE_ENCODING:?}",
            channel.message_encoding
        )));
    }
    let schema = channel.schema.as_ref().ok_or_else(|| foreign("no schema".into()))?;
    if schema.encoding != SCHEMA_ENCODING {
        return Err(foreign(format!(
            "schema encoding {:?}, not {SCHEMA_ENCODING:?}",
            schema.encoding
        )));
    }
    let data: SchemaData =
        serde_json::from_slice(&schema.data).map_err(|e| foreign(format!("unreadable schema: {e}")))?;
    Ok(RecordingChannel {
        topic: channel.topic.clone(),
        type_name: data.rust_type,
        size: data.size,
    })
}

/// The recorder's metadata record, from the summary of a finished file.
fn recorder_metadata(bytes: &[u8], summary: &mcap::Summary) -> Option<BTreeMap<String, String>> {
    summary
        .metadata_indexes
        .iter()
        .filter(|i| i.name == RECORDER_METADATA)
        .find_map(|i| mcap::read::metadata(bytes, i).ok())
        .map(|m| m.metadata)
}
