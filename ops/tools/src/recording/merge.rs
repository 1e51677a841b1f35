//! Records of several topics in the order they were received.

use super::format::{FileHeader, Record, RecordReader, RecordingError};
use std::path::Path;

/// A record with the topic it belongs to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicRecord {
    pub topic: String,
    pub record: Record,
}

/// The records of every file in `paths`, ordered by receive time (ties keep the order of
/// `paths`, then of the file), with each file's header.
pub fn merged(paths: &[&Path]) -> Result<(Vec<FileHeader>, Vec<TopicRecord>), RecordingError> {
    let mut headers = Vec::new();
    let mut all = Vec::new();
    for path in paths {
        let (header, records) = RecordReader::open(path)?.read_all()?;
        all.extend(records.into_iter().map(|record| TopicRecord {
            topic: header.topic.clone(),
            record,
        }));
        headers.push(header);
    }
    all.sort_by_key(|r| r.record.recv_ns);
    Ok((headers, all))
}

/// The samples of one topic's file decoded as `T`, with their receive times; records of
/// another size are skipped.
pub fn samples<T: throwcell_bus::RawSample>(path: &Path) -> Result<Vec<(u64, T)>, RecordingError> {
    let (_, records) = RecordReader::open(path)?.read_all()?;
    Ok(records
        .iter()
        .filter_map(|r| T::from_bytes(&r.sample).map(|s| (r.recv_ns, s)))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::format::RecordWriter;

    #[test]
    fn files_merge_by_receive_time() {
        let dir = std::env::temp_dir().join(format!("tc-merge-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, times: &[u64]| {
            let path = dir.join(format!("{name}.rec"));
            let h = FileHeader {
                topic: name.into(),
                type_name: "t".into(),
                sample_size: 1,
                start_unix_ns: 0,
            };
            let mut w = RecordWriter::create(&path, &h).unwrap();
            for (i, t) in times.iter().enumerate() {
                w.append(*t, &[i as u8]).unwrap();
            }
            w.flush().unwrap();
            path
        };
        let a = write("a", &[1, 5, 9]);
        let b = write("b", &[2, 5, 10]);
        let (headers, all) = merged(&[&a, &b]).unwrap();
        assert_eq!(headers.len(), 2);
        let order: Vec<(&str, u64)> = all.iter().map(|r| (r.topic.as_str(), r.record.recv_ns)).collect();
        assert_eq!(order, [("a", 1), ("b", 2), ("a", 5), ("b", 5), ("a", 9), ("b", 10)]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
