//! Writing `recording.mcap`.

use super::{RecordingError, SchemaData, TopicLayout, LAYOUT, MESSAGE_ENCODING, RECORDER_METADATA, SCHEMA_ENCODING};
use mcap::records::{MessageHeader, Metadata};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// A channel of a [`RecordingWriter`], as [`RecordingWriter::add_topic`] gave it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelId(usize);

struct Channel {
    id: u16,
    size: usize,
    messages: u32,
}

/// Writes one recording. [`finish`](Self::finish) writes the summary and the footer; a writer
/// dropped without it leaves a file readable up to its last flushed chunk.
pub struct RecordingWriter {
    mcap: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    channels: Vec<Channel>,
}

impl RecordingWriter {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> Result<RecordingWriter, RecordingError> {
        let file = File::create(path).map_err(|source| RecordingError::Io {
            path: path.into(),
            source,
        })?;
        // Chunks written whole (buffered), uncompressed: a file being written, or whose writer
        // was killed, is readable up to its last whole chunk.
        let options = mcap::WriteOptions::new()
            .compression(None)
            .disable_seeking(true)
            .profile("")
            .library(format!("throwcell-rundir {}", env!("CARGO_PKG_VERSION")));
        let mcap = options
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(|source| RecordingError::Mcap {
                path: path.into(),
                source,
            })?;
        Ok(RecordingWriter {
            mcap,
            path: path.into(),
            channels: Vec::new(),
        })
    }

    fn mcap_error(&self, source: mcap::McapError) -> RecordingError {
        RecordingError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    /// Adds the channel of one topic, with its schema.
    pub fn add_topic(&mut self, layout: &TopicLayout) -> Result<ChannelId, RecordingError> {
        let schema = SchemaData {
            rust_type: layout.type_name.clone(),
            size: layout.size,
            layout: LAYOUT.into(),
        };
        let data = serde_json::to_vec(&schema).map_err(|e| RecordingError::Io {
            path: self.path.clone(),
            source: e.into(),
        })?;
        let schema_id = self
            .mcap
            .add_schema(&layout.type_name, SCHEMA_ENCODING, &data)
            .map_err(|e| self.mcap_error(e))?;
        let metadata = BTreeMap::from([("delivery".to_string(), layout.delivery.clone())]);
        let id = self
            .mcap
            .add_channel(schema_id, &layout.topic, MESSAGE_ENCODING, &metadata)
            .map_err(|e| self.mcap_error(e))?;
        self.channels.push(Channel {
            id,
            size: layout.size,
            messages: 0,
        });
        Ok(ChannelId(self.channels.len() - 1))
    }

    /// Appends one sample's bytes, received at `log_time_ns`, stamped `publish_time_ns` (cell time).
    pub fn write(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        publish_time_ns: u64,
        sample: &[u8],
    ) -> Result<(), RecordingError> {
        let c = self
            .channels
            .get_mut(channel.0)
            .ok_or(RecordingError::UnknownChannel(channel.0))?;
        if sample.len() != c.size {
            return Err(RecordingError::SampleSize {
                got: sample.len(),
                expected: c.size,
            });
        }
        let header = MessageHeader {
            channel_id: c.id,
            sequence: c.messages,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        c.messages = c.messages.wrapping_add(1);
        self.mcap
            .write_to_known_channel(&header, sample)
            .map_err(|e| self.mcap_error(e))
    }

    /// Closes the current chunk and writes what is buffered to the file.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.mcap.flush().map_err(|e| self.mcap_error(e))
    }

    /// Writes the metadata record `throwcell/recorder` with `entries`, the summary and the
    /// footer.
    pub fn finish(mut self, entries: BTreeMap<String, String>) -> Result<(), RecordingError> {
        let metadata = Metadata {
            name: RECORDER_METADATA.into(),
            metadata: entries,
        };
        self.mcap.write_metadata(&metadata).map_err(|e| self.mcap_error(e))?;
        self.mcap.finish().map_err(|e| self.mcap_error(e))?;
        let mut out = self.mcap.into_inner();
        std::io::Write::flush(&mut out).map_err(|source| RecordingError::Io {
            path: self.path.clone(),
            source,
        })
    }
}
