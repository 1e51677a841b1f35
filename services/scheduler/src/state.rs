//! The learning state file: what the cell learned, read at the start and written after each
//! throw, whole or not at all, so that it survives a restart.

use std::path::Path;
use throwcell_learn::Memory;

/// The learned state at `path`; nothing learned when there is no file.
pub fn read(path: &Path) -> Result<Memory, String> {
    if !path.exists() {
        return Ok(Memory::default());
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Memory::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes `memory` to `path` through a file beside it, synced, then renamed over it.
pub fn write(path: &Path, memory: &Memory) {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let written = tempfile::NamedTempFile::new_in(dir)
        .and_then(|mut f| {
            std::io::Write::write_all(&mut f, memory.to_json().as_bytes())?;
            f.as_file().sync_all()?;
            Ok(f)
        })
        .and_then(|f| f.persist(path).map_err(|e| e.error));
    if let Err(e) = written {
        tracing::error!(path = %path.display(), error = %e, "cannot write the learning state");
    }
}
