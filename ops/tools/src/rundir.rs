//! The run directory of a launch.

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
    /// The cell to join; when there is none, says why on stderr as `tool` and gives exit code 2.
    pub fn cell_or_exit(&self, tool: &str) -> Result<String, std::process::ExitCode> {
        choose_cell(self.cell.as_deref(), self.run_dir.as_deref()).map_err(|e| {
            eprintln!("{tool}: {e}");
            std::process::ExitCode::from(2)
        })
    }
}

/// The cell a tool joins: `cell` when given, else the cell of `run` (or of the newest run).
pub fn choose_cell(cell: Option<&str>, run: Option<&Path>) -> Result<String, String> {
    if let Some(c) = cell {
        return Ok(c.to_owned());
    }
    let run = match run {
        Some(r) => r.to_path_buf(),
        None => newest_run(&runs_root()).ok_or_else(|| {
            format!(
                "no run under {} names a cell: pass --cell NAME (or --run-dir DIR)",
                runs_root().display()
            )
        })?,
    };
    cell_of(&run).ok_or_else(|| format!("{} does not name its cell: pass --cell NAME", run.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cell_comes_from_the_flag_or_the_run() {
        let dir = std::env::temp_dir().join(format!("tc-rundir-test-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("logs")).unwrap();
        assert!(choose_cell(None, Some(&dir)).unwrap_err().contains("--cell"));
        std::fs::write(dir.join(CELL_FILE), "throwcell-42\n").unwrap();
        assert_eq!(choose_cell(None, Some(&dir)).unwrap(), "throwcell-42");
        assert_eq!(choose_cell(Some("north"), Some(&dir)).unwrap(), "north");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
