//! The file format of one recorded topic: a header, then fixed-size records.
//!
//! ```text
//! header, 160 bytes, little endian:
//!   magic        8   b"TCRECORD"
//!   version      4   u32, 1
//!   sample_size  4   u32, bytes of one sample
//!   start_unix_ns 8  u64, wall-clock time (UTC, ns since 1970) of the recording's time origin
//!   topic       64   UTF-8, NUL-padded (e.g. "camera/markers")
//!   type_name   64   UTF-8, NUL-padded (e.g. "throwcell::CameraMarkers")
//!   reserved     8   zero
//! record, 8 + sample_size bytes:
//!   recv_ns      8   u64, monotonic time the recorder received the sample, ns since the origin
//!   sample       sample_size raw bytes of the #[repr(C)] sample
//! ```
//!
//! Files are append-only; a last record cut short (the recorder was killed) is ignored.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// The first bytes of every recording file.
pub const MAGIC: [u8; 8] = *b"TCRECORD";
/// The format version this code writes and reads.
pub const VERSION: u32 = 1;
/// Bytes of the header.
pub const HEADER_LEN: usize = 160;
const NAME_LEN: usize = 64;

/// What a recording file says about itself.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileHeader {
    pub topic: String,
    pub type_name: String,
    pub sample_size: u32,
    pub start_unix_ns: u64,
}

/// Why a recording file cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a throwcell recording (bad magic)")]
    BadMagic { path: PathBuf },
    #[error("{path}: recording format version {found}, this tool reads {VERSION}")]
    Version { path: PathBuf, found: u32 },
    #[error("{path}: {why}")]
    BadHeader { path: PathBuf, why: String },
    #[error("{name:?} is longer than {NAME_LEN} bytes")]
    NameTooLong { name: String },
    #[error("a sample of {got} bytes in a recording of {expected}-byte samples")]
    SampleSize { got: usize, expected: u32 },
}

impl FileHeader {
    /// The 160 header bytes.
    pub fn encode(&self) -> Result<[u8; HEADER_LEN], RecordingError> {
        let mut out = [0u8; HEADER_LEN];
        out[..8].copy_from_slice(&MAGIC);
        out[8..12].copy_from_slice(&VERSION.to_le_bytes());
        out[12..16].copy_from_slice(&self.sample_size.to_le_bytes());
        out[16..24].copy_from_slice(&self.start_unix_ns.to_le_bytes());
        put_name(&mut out[24..24 + NAME_LEN], &self.topic)?;
        put_name(&mut out[88..88 + NAME_LEN], &self.type_name)?;
        Ok(out)
    }

    /// The header in `bytes`; `path` names the file in errors.
    pub fn decode(bytes: &[u8; HEADER_LEN], path: &Path) -> Result<FileHeader, RecordingError> {
        if bytes[..8] != MAGIC {
            return Err(RecordingError::BadMagic { path: path.into() });
        }
        let u32_at = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        let version = u32_at(8);
        if version != VERSION {
            return Err(RecordingError::Version {
                path: path.into(),
                found: version,
            });
        }
        let mut start = [0u8; 8];
        start.copy_from_slice(&bytes[16..24]);
        let name = |range: std::ops::Range<usize>, what: &str| {
            let raw = &bytes[range];
            let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
            String::from_utf8(raw[..end].to_vec()).map_err(|_| RecordingError::BadHeader {
                path: path.into(),
                why: format!("{what} is not UTF-8"),
            })
        };
        let header = FileHeader {
            sample_size: u32_at(12),
            start_unix_ns: u64::from_le_bytes(start),
            topic: name(24..24 + NAME_LEN, "topic")?,
            type_name: name(88..88 + NAME_LEN, "type name")?,
        };
        if header.sample_size == 0 || header.sample_size > 1 << 20 {
            return Err(RecordingError::BadHeader {
                path: path.into(),
                why: format!("sample size {} is implausible", header.sample_size),
            });
        }
        Ok(header)
    }
}

fn put_name(slot: &mut [u8], name: &str) -> Result<(), RecordingError> {
    let b = name.as_bytes();
    if b.len() > slot.len() || b.contains(&0) {
        return Err(RecordingError::NameTooLong { name: name.into() });
    }
    slot[..b.len()].copy_from_slice(b);
    Ok(())
}

/// Appends records to one topic's file.
pub struct RecordWriter {
    out: BufWriter<File>,
    path: PathBuf,
    sample_size: u32,
    records: u64,
}

impl RecordWriter {
    /// Creates (truncates) `path` and writes its header.
    pub fn create(path: &Path, header: &FileHeader) -> Result<RecordWriter, RecordingError> {
        let io = |source| RecordingError::Io {
            path: path.into(),
            source,
        };
        let bytes = header.encode()?;
        let mut out = BufWriter::with_capacity(1 << 16, File::create(path).map_err(io)?);
        out.write_all(&bytes).map_err(io)?;
        Ok(RecordWriter {
            out,
            path: path.into(),
            sample_size: header.sample_size,
            records: 0,
        })
    }

    /// Appends one record.
    pub fn append(&mut self, recv_ns: u64, sample: &[u8]) -> Result<(), RecordingError> {
        if sample.len() != self.sample_size as usize {
            return Err(RecordingError::SampleSize {
                got: sample.len(),
                expected: self.sample_size,
            });
        }
        let io = |source| RecordingError::Io {
            path: self.path.clone(),
            source,
        };
        self.out.write_all(&recv_ns.to_le_bytes()).map_err(io)?;
        self.out.write_all(sample).map_err(io)?;
        self.records += 1;
        Ok(())
    }

    /// Records written so far.
    pub fn records(&self) -> u64 {
        self.records
    }

    /// Writes what is buffered to the file.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.out.flush().map_err(|source| RecordingError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

/// One record read back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Record {
    pub recv_ns: u64,
    pub sample: Vec<u8>,
}

/// Reads one topic's file record by record.
pub struct RecordReader {
    input: BufReader<File>,
    path: PathBuf,
    header: FileHeader,
    /// Whether the file ended inside a record.
    truncated: bool,
}

impl RecordReader {
    /// Opens `path` and reads its header.
    pub fn open(path: &Path) -> Result<RecordReader, RecordingError> {
        let io = |source| RecordingError::Io {
            path: path.into(),
            source,
        };
        let mut input = BufReader::with_capacity(1 << 16, File::open(path).map_err(io)?);
        let mut bytes = [0u8; HEADER_LEN];
        input.read_exact(&mut bytes).map_err(|e| match e.kind() {
            std::io::ErrorKind::UnexpectedEof => RecordingError::BadHeader {
                path: path.into(),
                why: "shorter than a header".into(),
            },
            _ => io(e),
        })?;
        let header = FileHeader::decode(&bytes, path)?;
        Ok(RecordReader {
            input,
            path: path.into(),
            header,
            truncated: false,
        })
    }

    pub fn header(&self) -> &FileHeader {
        &self.header
    }

    /// Whether reading met a record cut short at the end of the file.
    pub fn truncated(&self) -> bool {
        self.truncated
    }

    /// The next record; `None` at the end of the file (or at a record cut short).
    pub fn next_record(&mut self) -> Result<Option<Record>, RecordingError> {
        let mut buf = vec![0u8; 8 + self.header.sample_size as usize];
        let mut filled = 0;
        while filled < buf.len() {
            match self.input.read(&mut buf[filled..]) {
                Ok(0) => {
                    self.truncated = filled > 0;
                    return Ok(None);
                }
                Ok(n) => filled += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(source) => {
                    return Err(RecordingError::Io {
                        path: self.path.clone(),
                        source,
                    })
                }
            }
        }
        let mut t = [0u8; 8];
        t.copy_from_slice(&buf[..8]);
        Ok(Some(Record {
            recv_ns: u64::from_le_bytes(t),
            sample: buf.split_off(8),
        }))
    }

    /// Every remaining record.
    pub fn read_all(mut self) -> Result<(FileHeader, Vec<Record>), RecordingError> {
        let mut records = Vec::new();
        while let Some(r) = self.next_record()? {
            records.push(r);
        }
        Ok((self.header, records))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> FileHeader {
        FileHeader {
            topic: "arm/state".into(),
            type_name: "throwcell::ArmState".into(),
            sample_size: 4,
            start_unix_ns: 1_700_000_000_000_000_000,
        }
    }

    #[test]
    fn header_round_trips_and_is_checked() {
        let bytes = header().encode().unwrap();
        assert_eq!(&bytes[..8], b"TCRECORD");
        assert_eq!(FileHeader::decode(&bytes, Path::new("x")).unwrap(), header());
        let mut bad = bytes;
        bad[0] = b'X';
        assert!(matches!(
            FileHeader::decode(&bad, Path::new("x")),
            Err(RecordingError::BadMagic { .. })
        ));
        let mut newer = bytes;
        newer[8] = 2;
        assert!(matches!(
            FileHeader::decode(&newer, Path::new("x")),
            Err(RecordingError::Version { found: 2, .. })
        ));
        let long = FileHeader {
            topic: "t".repeat(65),
            ..header()
        };
        assert!(long.encode().is_err());
    }

    #[test]
    fn records_round_trip_and_a_cut_record_is_ignored() {
        let dir = std::env::temp_dir().join(format!("tc-rec-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("arm_state.rec");
        let mut w = RecordWriter::create(&path, &header()).unwrap();
        w.append(10, &[1, 2, 3, 4]).unwrap();
        w.append(20, &[5, 6, 7, 8]).unwrap();
        assert!(w.append(30, &[1]).is_err());
        w.flush().unwrap();
        drop(w);
        // A record cut short by a kill.
        let mut f = std::fs::OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(&[9, 9, 9]).unwrap();
        drop(f);
        let mut r = RecordReader::open(&path).unwrap();
        assert_eq!(r.header().topic, "arm/state");
        assert_eq!(
            r.next_record().unwrap(),
            Some(Record {
                recv_ns: 10,
                sample: vec![1, 2, 3, 4]
            })
        );
        assert_eq!(r.next_record().unwrap().unwrap().recv_ns, 20);
        assert_eq!(r.next_record().unwrap(), None);
        assert!(r.truncated());
        std::fs::write(&path, b"short").unwrap();
        assert!(matches!(
            RecordReader::open(&path),
            Err(RecordingError::BadHeader { .. })
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
