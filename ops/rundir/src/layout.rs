//! The run directory of a launch ([`RunDir`]: every path in it) and how a tool finds the run,
//! or the cell, to look at.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where runs go unless told otherwise: `$THROWCELL_RUNS`, else `runs/` in the current directory.
pub fn runs_root() -> PathBuf {
    std::env::var_os("THROWCELL_RUNS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("runs"))
}

/// A run directory, and every file the launcher and the processes write in it:
///
/// | path | what |
/// | --- | --- |
/// | `summary.json` | the run's [`Summary`](crate::summary::Summary) |
/// | `outcomes.jsonl` | one [`ThrowRecord`](crate::summary::ThrowRecord) a line, as each part ends |
/// | `journal.jsonl` | the sort's journal (the scheduler's), which `--resume` goes on from |
/// | `learned.json` | what a sort learned, read back by a restarted scheduler |
/// | `curves.json` | the landing curves at the nests, traced by the launcher for the planner and the scheduler |
/// | `launch.json` | the launcher's arguments, for `--resume` |
/// | `pids.json` | each process's pid, rewritten at every start |
/// | `ready` | written once every process announced itself ready |
/// | `cell` | the name of the run's bus |
/// | `cell.toml` | the configuration the run used |
/// | `logs/<process>.jsonl`, `logs/<process>.out` | each process's log and its stdout/stderr |
/// | `recording.mcap` | with `--record`, every sample of every topic |
/// | `stats/<process>-<n>.json` | the figures of the `n`th incarnation of a process (from 1) |
/// | `report/` | what `throwcell-report` draws of the run |
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    root: PathBuf,
}

/// Why a file of a run directory could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: std::io::Error },
    #[error("{}: {why}", path.display())]
    Parse { path: PathBuf, why: String },
}

impl RunDir {
    /// The run directory at `root` (nothing is created).
    pub fn new(root: impl Into<PathBuf>) -> RunDir {
        RunDir { root: root.into() }
    }

    /// The same directory by its absolute path, as the processes take it.
    pub fn absolute(&self) -> RunDir {
        RunDir::new(std::path::absolute(&self.root).unwrap_or_else(|_| self.root.clone()))
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    pub fn summary(&self) -> PathBuf {
        self.root.join("summary.json")
    }

    pub fn outcomes(&self) -> PathBuf {
        self.root.join("outcomes.jsonl")
    }

    pub fn journal(&self) -> PathBuf {
        self.root.join("journal.jsonl")
    }

    pub fn learned(&self) -> PathBuf {
        self.root.join("learned.json")
    }

    pub fn curves(&self) -> PathBuf {
        self.root.join("curves.json")
    }

    pub fn launch(&self) -> PathBuf {
        self.root.join("launch.json")
    }

    pub fn pids(&self) -> PathBuf {
        self.root.join("pids.json")
    }

    pub fn ready(&self) -> PathBuf {
        self.root.join("ready")
    }

    /// The file that names the run's bus (its cell).
    pub fn cell(&self) -> PathBuf {
        self.root.join("cell")
    }

    /// The configuration the run used.
    pub fn config(&self) -> PathBuf {
        self.root.join("cell.toml")
    }

    pub fn logs(&self) -> PathBuf {
        self.root.join("logs")
    }

    /// `logs/<process>.jsonl`.
    pub fn log(&self, process: &str) -> PathBuf {
        self.logs().join(format!("{process}.jsonl"))
    }

    /// `logs/<process>.out`: what the process wrote to stdout and stderr.
    pub fn output(&self, process: &str) -> PathBuf {
        self.logs().join(format!("{process}.out"))
    }

    pub fn recording(&self) -> PathBuf {
        self.root.join("recording.mcap")
    }

    /// Where `throwcell-report` writes its figures and `index.html`.
    pub fn report(&self) -> PathBuf {
        self.root.join("report")
    }

    pub fn stats_dir(&self) -> PathBuf {
        self.root.join("stats")
    }

    /// `stats/<process>-<n>.json`: the figures of the `n`th incarnation of `process`.
    pub fn stats(&self, process: &str, n: u32) -> PathBuf {
        self.stats_dir().join(format!("{process}-{n}.json"))
    }

    /// Every stats file there is, `(process, n, path)`, by process and incarnation.
    pub fn stats_files(&self) -> Vec<(String, u32, PathBuf)> {
        let Ok(entries) = std::fs::read_dir(self.stats_dir()) else {
            return Vec::new();
        };
        let mut files: Vec<(String, u32, PathBuf)> = entries
            .filter_map(Result::ok)
            .filter_map(|e| {
                let name = e.file_name().to_str()?.strip_suffix(".json")?.to_owned();
                let (process, n) = name.rsplit_once('-')?;
                Some((process.to_owned(), n.parse().ok()?, e.path()))
            })
            .collect();
        files.sort();
        files
    }

    /// The last incarnation of each process that left a stats file (a resumed run counts on).
    pub fn incarnations(&self) -> BTreeMap<String, u32> {
        let mut last = BTreeMap::new();
        for (process, n, _) in self.stats_files() {
            let e = last.entry(process).or_insert(0);
            *e = n.max(*e);
        }
        last
    }

    /// Creates the directory with `logs/` and `stats/`.
    pub fn create(&self) -> Result<(), RunDirError> {
        for dir in [self.logs(), self.stats_dir()] {
            std::fs::create_dir_all(&dir).map_err(|source| RunDirError::Write { path: dir, source })?;
        }
        Ok(())
    }

    /// Writes `text` to `path` whole: beside it, then renamed over it.
    pub fn write_whole(path: &Path, text: &str) -> Result<(), RunDirError> {
        let mut partial = path.as_os_str().to_owned();
        partial.push(".partial");
        let err = |source| RunDirError::Write {
            path: path.to_owned(),
            source,
        };
        std::fs::write(&partial, text).map_err(err)?;
        std::fs::rename(&partial, path).map_err(err)
    }

    /// Each process's pid, as `pids.json` holds it.
    pub fn read_pids(&self) -> Result<BTreeMap<String, u32>, RunDirError> {
        read_json(&self.pids())
    }

    /// Rewrites `pids.json` with `pids`.
    pub fn write_pids(&self, pids: &BTreeMap<&str, u32>) -> Result<(), RunDirError> {
        let text = serde_json::to_string_pretty(pids).unwrap_or_default();
        RunDir::write_whole(&self.pids(), &text)
    }

    /// `summary.json`.
    pub fn read_summary(&self) -> Result<crate::summary::Summary, RunDirError> {
        read_json(&self.summary())
    }

    /// The bus name of the run's cell, as the launcher wrote it.
    pub fn cell_name(&self) -> Option<String> {
        let text = std::fs::read_to_string(self.cell()).ok()?;
        let name = text.trim();
        (!name.is_empty()).then(|| name.to_owned())
    }

    /// Whether it looks like a run directory: it has `logs/`.
    pub fn is_run(&self) -> bool {
        self.logs().is_dir()
    }
}

/// Reads the JSON file at `path` as a `T`.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, RunDirError> {
    let text = std::fs::read_to_string(path).map_err(|source| RunDirError::Read {
        path: path.to_owned(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| RunDirError::Parse {
        path: path.to_owned(),
        why: e.to_string(),
    })
}

/// The most recently modified run directory under `root` (one holding `logs/`).
pub fn newest_run(root: &Path) -> Option<PathBuf> {
    std::fs::read_dir(root)
        .ok()?
        .filter_map(Result::ok)
        .filter(|e| RunDir::new(e.path()).is_run())
        .filter_map(|e| Some((e.metadata().ok()?.modified().ok()?, e.path())))
        .max_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(&b.1)))
        .map(|(_, p)| p)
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
    RunDir::new(&run).cell_name().ok_or(NoCell::Unnamed(run))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cell_comes_from_the_flag_or_the_run() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let run = RunDir::new(dir);
        run.create().unwrap();
        assert!(choose_cell(None, Some(dir)).unwrap_err().to_string().contains("--cell"));
        std::fs::write(run.cell(), "throwcell-42\n").unwrap();
        assert_eq!(choose_cell(None, Some(dir)).unwrap(), "throwcell-42");
        assert_eq!(choose_cell(Some("north"), Some(dir)).unwrap(), "north");
    }

    #[test]
    fn the_newest_run_is_a_directory_with_logs() {
        let root = tempfile::tempdir().unwrap();
        assert_eq!(newest_run(root.path()), None);
        RunDir::new(root.path().join("a")).create().unwrap();
        std::fs::create_dir_all(root.path().join("b")).unwrap();
        assert_eq!(newest_run(root.path()), Some(root.path().join("a")));
    }

    #[test]
    fn stats_files_are_found_by_process_and_incarnation() {
        let tmp = tempfile::tempdir().unwrap();
        let run = RunDir::new(tmp.path());
        assert!(run.stats_files().is_empty());
        run.create().unwrap();
        for (p, n) in [("servo", 2), ("servo", 10), ("sim", 1)] {
            std::fs::write(run.stats(p, n), "{}").unwrap();
        }
        std::fs::write(run.stats_dir().join("servo-3.json.partial"), "{").unwrap();
        let found: Vec<(String, u32)> = run.stats_files().into_iter().map(|(p, n, _)| (p, n)).collect();
        assert_eq!(found, [("servo".into(), 2), ("servo".into(), 10), ("sim".into(), 1)]);
        assert_eq!(run.incarnations()["servo"], 10);
        let pids = BTreeMap::from([("servo", 42u32)]);
        run.write_pids(&pids).unwrap();
        assert_eq!(run.read_pids().unwrap()["servo"], 42);
    }
}
