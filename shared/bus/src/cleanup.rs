//! Removing what a cell's bus leaves on the host once all its processes have ended.
//!
//! Dropping the last node of a cell removes its services and node records, but iceoryx2 keeps a
//! small node counter in shared memory (`/dev/shm/tc_<cell>_…global_mgmt`) for the next start.
//! Cells that live once (tests, benchmarks with a cell name per run) remove it here.

use std::fs;
use std::path::Path;

use iceoryx2::prelude::SemanticString;

use crate::bus::config_for;
use crate::BusError;

/// Where POSIX shared memory lives on Linux.
const SHARED_MEMORY_DIR: &str = "/dev/shm";

/// Removes every file of cell `cell` from shared memory and iceoryx2's directory; returns how
/// many it removed. Call it only when no process of the cell runs any more: files of running
/// processes would be removed too.
pub fn remove_cell_files(cell: &str) -> Result<usize, BusError> {
    let config = config_for(cell)?;
    let prefix = String::from_utf8_lossy(config.global.prefix.as_bytes()).into_owned();
    let root = String::from_utf8_lossy(config.global.root_path().as_bytes()).into_owned();
    Ok(remove_prefixed(Path::new(SHARED_MEMORY_DIR), &prefix, 0) + remove_prefixed(Path::new(&root), &prefix, 0))
}

/// Removes the files below `dir` (up to 3 levels deep) whose names start with `prefix`.
/// Entries that vanish or cannot be removed meanwhile are skipped.
fn remove_prefixed(dir: &Path, prefix: &str, depth: usize) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let Ok(kind) = entry.file_type() else { continue };
        let path = entry.path();
        if kind.is_dir() && !kind.is_symlink() {
            if depth < 3 {
                removed += remove_prefixed(&path, prefix, depth + 1);
            }
        } else if entry.file_name().to_string_lossy().starts_with(prefix) && fs::remove_file(&path).is_ok() {
            removed += 1;
        }
    }
    removed
}
