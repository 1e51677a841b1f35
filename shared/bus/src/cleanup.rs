//! Removing what a cell's bus leaves on the host once all its processes have ended.
//!
//! Dropping the last node of a cell removes its services and node records, but iceoryx2 keeps a
//! small node counter in shared memory (`/dev/shm/tc_<cell>_…global_mgmt`) for the next start.
//! Cells that live once (tests, benchmarks with a cell name per run) remove it here.
//!
//! A cell whose processes were all killed (no shutdown at all) leaves every file behind. The
//! launcher names each cell `<name>-<its pid>`, so [`dead_cells`] finds those whose launcher
//! is gone, and their files can go too.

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
    Ok(cell_files(cell)?.iter().filter(|p| fs::remove_file(p).is_ok()).count())
}

/// Every file of cell `cell` in shared memory and iceoryx2's directory.
pub fn cell_files(cell: &str) -> Result<Vec<std::path::PathBuf>, BusError> {
    let config = config_for(cell)?;
    let prefix = String::from_utf8_lossy(config.global.prefix.as_bytes()).into_owned();
    let root = String::from_utf8_lossy(config.global.root_path().as_bytes()).into_owned();
    let mut files = Vec::new();
    for dir in [Path::new(SHARED_MEMORY_DIR), Path::new(&root)] {
        prefixed(dir, &prefix, 0, &mut files);
    }
    Ok(files)
}

/// The cells named `<name>-<pid>` that have files in shared memory or iceoryx2's directory,
/// whose `pid` is not `alive` and of which iceoryx2 sees no node alive; sorted. Files of
/// other names are not looked at.
pub fn dead_cells(alive: impl Fn(u32) -> bool) -> Result<Vec<String>, BusError> {
    let config = config_for("probe-0")?;
    let root = String::from_utf8_lossy(config.global.root_path().as_bytes()).into_owned();
    let mut cells = std::collections::BTreeSet::new();
    for dir in [Path::new(SHARED_MEMORY_DIR), Path::new(&root)] {
        collect_cells(dir, 0, &mut cells);
    }
    Ok(cells
        .into_iter()
        .filter(|(cell, pid)| !alive(*pid) && !has_live_node(cell))
        .map(|(cell, _)| cell)
        .collect())
}

/// Removes what the nodes of `cell` whose process died left in the cell's services: their
/// ports (so that no publisher of a lossless topic waits for a dead reader), their samples and
/// their node records, as iceoryx2's dead-node cleanup does. Live nodes are not touched. The
/// nodes cleaned.
pub fn remove_dead_nodes(cell: &str) -> Result<usize, BusError> {
    use iceoryx2::prelude::{ipc, CallbackProgression, Node, NodeState};
    let config = config_for(cell)?;
    let mut dead = Vec::new();
    let listed = Node::<ipc::Service>::list(&config, |node| {
        if let NodeState::Dead(view) = node {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    listed.map_err(BusError::ListNodes)?;
    Ok(dead
        .into_iter()
        .filter(|view| view.clone().try_remove_stale_resources().is_ok())
        .count())
}

/// Whether iceoryx2 sees a node of `cell` whose process lives, or one it cannot judge.
fn has_live_node(cell: &str) -> bool {
    use iceoryx2::prelude::{ipc, CallbackProgression, Node, NodeState};
    let Ok(config) = config_for(cell) else { return true };
    let mut live = false;
    let listed = Node::<ipc::Service>::list(&config, |node| {
        live |= !matches!(node, NodeState::Dead(_));
        CallbackProgression::Continue
    });
    live || listed.is_err()
}

/// The `(cell, pid)` of every file below `dir` (up to 3 levels deep) named `tc_<cell>_…`
/// with a cell `<name>-<pid>`.
fn collect_cells(dir: &Path, depth: usize, cells: &mut std::collections::BTreeSet<(String, u32)>) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let Ok(kind) = entry.file_type() else { continue };
        if kind.is_dir() && !kind.is_symlink() {
            if depth < 3 {
                collect_cells(&entry.path(), depth + 1, cells);
            }
        } else if let Some(cell) = cell_of(&entry.file_name().to_string_lossy()) {
            cells.insert(cell);
        }
    }
}

/// The cell `<name>-<pid>` and its pid of a file named `tc_<name>-<pid>_…`.
fn cell_of(file: &str) -> Option<(String, u32)> {
    let rest = file.strip_prefix("tc_")?;
    let end = rest.find('_')?;
    let cell = &rest[..end];
    let (name, pid) = cell.rsplit_once('-')?;
    let pid: u32 = pid.parse().ok()?;
    (!name.is_empty() && crate::check_cell_name(cell).is_ok()).then(|| (cell.to_owned(), pid))
}

/// Removes the files below `dir` (up to 3 levels deep) whose names start with `prefix`.
/// Entries that vanish or cannot be removed meanwhile are skipped.
/// The files under `dir` (3 levels deep at most) whose names start with `prefix`, into `out`.
fn prefixed(dir: &Path, prefix: &str, depth: usize, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let Ok(kind) = entry.file_type() else { continue };
        let path = entry.path();
        if kind.is_dir() && !kind.is_symlink() {
            if depth < 3 {
                prefixed(&path, prefix, depth + 1, out);
            }
        } else if entry.file_name().to_string_lossy().starts_with(prefix) {
            out.push(path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cells_name_and_launcher_pid_are_read_from_its_files() {
        let f = "tc_throwcell-14653_9204dd183d1c4d8e1ff592a30766ffa6765aa8b5_node.0_10_0.global_mgmt";
        assert_eq!(cell_of(f), Some(("throwcell-14653".into(), 14653)));
        assert_eq!(cell_of("tc_my-cell-7_x"), Some(("my-cell-7".into(), 7)));
        assert_eq!(cell_of("tc_nosuchcell-x_abc"), None, "no pid");
        assert_eq!(cell_of("tc_-12_abc"), None, "no name");
        assert_eq!(cell_of("other-12_abc"), None);
    }
}
