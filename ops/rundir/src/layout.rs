//! The run directory of a launch: `summary.json`, `outcomes.jsonl`, `logs/<process>.jsonl`,
//! `pids.json`, `cell` (the name of its bus), `cell.toml` (the configuration it ran with) and,
//! recorded, `recording.mcap`; and how a tool finds the run or the cell to look at.

use std::path::{Path, PathBuf};

/// Where runs go unless told otherwise: `$THROWCELL_RUNS`, else `runs/` in the current directory.
pub fn runs_root() -> PathBuf {
    std::env::var_os("THROWCELL_RUNS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("runs"))
}

/// The most recently modified run directory under `root` (one holding `logs/`).
pub fn newest_run(root: &Path) -> Option<PathBuf> {
    std::fs::read_dir(root)
        .ok()?
        .filter_map(Result::ok)
        .filter(|e| e.path().join("logs").is_dir())
        .filter_map(|e| Some((e.metadata().ok()?.modified().ok()?, e.path())))
        .max_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(&b.1)))
        .map(|(_, p)| p)
}

/// `logs/` of a run.
pub fn logs_dir(run: &Path) -> PathBuf {
    run.join("logs")
}

/// The file in a run directory that names the run's bus (its cell).
pub const CELL_FILE: &str = "cell";

/// The bus name of a run's cell, as the launcher wrote it.
pub fn cell_of(run: &Path) -> Option<String> {
    let text = std::fs::read_to_string(run.join(CELL_FILE)).ok()?;
    let name = text.trim();
    (!name.is_empty()).then(|| name.to_owned())
}

/// The options by which a bus tool finds the cell to join.
#[derive(Debug, Clone, clap::Args)]
pub struct CellArgs {
    /// The cell's bus name (default: the cell of --run-dir or of the newest run).
    #[arg(long)]
    pub cell: Option<String>,
    /// The run whose cell to join.
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
}

impl CellArgs {
    /// The cell to join: see [`choose_cell`].
    pub fn cell(&self) -> Result<String, NoCell> {
        choose_cell(self.cell.as_deref(), self.run_dir.as_deref())
    }
}

/// Why no cell can be chosen.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NoCell {
    #[error("no run under {} names a cell: pass --cell NAME (or --run-dir DIR)", .0.display())]
    NoRun(PathBuf),
    #[error("{} does not name its cell: pass --cell NAME", .0.display())]
    Unnamed(PathBuf),
}

/// The cell a tool joins: `cell` when given, else the cell of `run` (or of the newest run).
pub fn choose_cell(cell: Option<&str>, run: Option<&Path>) -> Result<String, NoCell> {
    if let Some(c) = cell {
        return Ok(c.to_owned());
    }
    let run = match run {
        Some(r) => r.to_path_buf(),
        None => newest_run(&runs_root()).ok_or_else(|| NoCell::NoRun(runs_root()))?,
    };
    cell_of(&run).ok_or(NoCell::Unnamed(run))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cell_comes_from_the_flag_or_the_run() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        std::fs::create_dir_all(dir.join("logs")).unwrap();
        assert!(choose_cell(None, Some(dir)).unwrap_err().to_string().contains("--cell"));
        std::fs::write(dir.join(CELL_FILE), "throwcell-42\n").unwrap();
        assert_eq!(choose_cell(None, Some(dir)).unwrap(), "throwcell-42");
        assert_eq!(choose_cell(Some("north"), Some(dir)).unwrap(), "north");
    }

    #[test]
    fn the_newest_run_is_a_directory_with_logs() {
        let root = tempfile::tempdir().unwrap();
        assert_eq!(newest_run(root.path()), None);
        std::fs::create_dir_all(root.path().join("a/logs")).unwrap();
        std::fs::create_dir_all(root.path().join("b")).unwrap();
        assert_eq!(newest_run(root.path()), Some(root.path().join("a")));
    }
}
