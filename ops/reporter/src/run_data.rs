//! What the report reads from a run directory: its configuration (`cell.toml`, with the
//! simulated plant of its `[sim]`), its record (`summary.json`, else `outcomes.jsonl`) and its
//! recording (`recording.mcap`), sorted by throw. A sort run (its summary says so, or it has a
//! `journal.jsonl`) may have no recording: its layout figure needs the record alone.

use crate::series::StateSample;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use throwcell_bus::topics::{ArmLoad, ArmState, CameraMarkers, CellLanding, PlanStatus, PlanTrajectory, ThrowStarted};
use throwcell_bus::Topic;
use throwcell_config::CellConfig;
use throwcell_plant::{PlantError, PlantParams};
use throwcell_rundir::recording::{Recording, RecordingError};
use throwcell_rundir::summary::{Summary, ThrowRecord};
use throwcell_rundir::RunDir;

/// Why a run cannot be reported.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("no run under {}", .0.display())]
    NoRun(PathBuf),
    #[error("{path}: {why}")]
    Cell { path: PathBuf, why: String },
    #[error(transparent)]
    Figure(#[from] crate::figures::FigureError),
    #[error("{0} holds no recording: run the launcher with --record")]
    NoRecording(PathBuf),
    #[error(transparent)]
    Recording(#[from] RecordingError),
    #[error("{0}")]
    Config(String),
    #[error("{path}: {topic} was not recorded")]
    Missing { path: PathBuf, topic: &'static str },
    #[error("{path}: {why}")]
    Record { path: PathBuf, why: String },
    #[error("cannot write {path}: {why}")]
    Write { path: PathBuf, why: String },
}

/// Everything recorded of one throw.
#[derive(Debug, Clone, Default)]
pub struct ThrowData {
    pub part: u64,
    pub started: Option<ThrowStarted>,
    pub plan: Option<PlanTrajectory>,
    pub radius: Option<f64>,
    /// The arm's states while this part was the cell's, in cell time order.
    pub states: Vec<StateSample>,
    /// The camera frames of its flight.
    pub frames: Vec<CameraMarkers>,
    pub landing: Option<CellLanding>,
    pub record: Option<ThrowRecord>,
}

impl ThrowData {
    /// The plan, when one was made.
    pub fn planned(&self) -> Option<&PlanTrajectory> {
        self.plan
            .as_ref()
            .filter(|p| p.status() == Some(PlanStatus::Planned) && p.control_points().is_some())
    }
}

/// A run, ready to be drawn.
#[derive(Debug, Clone)]
pub struct RunData {
    pub dir: PathBuf,
    pub config: CellConfig,
    /// The simulated plant of `[sim]`, or why it cannot be read.
    pub plant: Result<PlantParams, PlantError>,
    pub summary: Option<Summary>,
    pub throws: Vec<ThrowData>,
    /// Whether the run has a recording (else its throws hold only their records).
    pub recorded: bool,
    /// Whether it is a sort run (or an assemble run, which is drawn as one).
    pub sort: bool,
    /// Whether it is an assemble run.
    pub assemble: bool,
}

/// Reads run directory `run`.
pub fn load(run: &Path) -> Result<RunData, ReportError> {
    let dir = RunDir::new(run);
    let config_path = dir.config();
    let config = match config_path.exists() {
        true => throwcell_process::load_config(Some(&config_path)).map_err(|e| ReportError::Config(e.to_string()))?,
        false => CellConfig::default(),
    };
    let plant = PlantParams::from_sim_table(&config.sim, &config.part.markers, None);
    let summary = read_summary(&dir)?;
    let sort = match &summary {
        Some(s) => s.scenario == "sort" || s.scenario == "assemble",
        None => dir.journal().exists(),
    };
    let assemble = summary.as_ref().is_some_and(|s| s.scenario == "assemble");
    let mut throws: BTreeMap<u64, ThrowData> = BTreeMap::new();
    let path = dir.recording();
    let recorded = path.exists();
    match recorded {
        true => read_recording(&path, &mut throws)?,
        false if sort => {}
        false => return Err(ReportError::NoRecording(run.into())),
    }
    let records: Vec<ThrowRecord> = match &summary {
        Some(s) => s.throws.clone(),
        None => read_outcomes(&dir)?,
    };
    for r in records {
        let part = r.part;
        of(&mut throws, part).record = Some(r);
    }
    Ok(RunData {
        dir: run.into(),
        config,
        plant,
        summary,
        throws: throws.into_values().collect(),
        recorded,
        sort,
        assemble,
    })
}

fn of(throws: &mut BTreeMap<u64, ThrowData>, part: u64) -> &mut ThrowData {
    throws.entry(part).or_insert_with(|| ThrowData {
        part,
        ..ThrowData::default()
    })
}

/// Sorts the samples of the recording at `path` into `throws`.
fn read_recording(path: &Path, throws: &mut BTreeMap<u64, ThrowData>) -> Result<(), ReportError> {
    let recording = Recording::read(path)?;
    if recording.channel(ArmState::NAME).is_none() {
        return Err(ReportError::Missing {
            path: path.to_path_buf(),
            topic: ArmState::NAME,
        });
    }
    for (_, s) in recording.samples::<ArmState>()? {
        if s.header.throw_id != 0 {
            let d = of(throws, s.header.throw_id);
            let t = s.header.time_ns as f64 * 1e-9;
            // The simulator sends a state again while it waits: keep one per tick.
            if d.states.last().is_none_or(|l| l.t < t) {
                d.states.push(StateSample {
                    t,
                    theta: s.theta,
                    theta_dot: s.theta_dot,
                    tau: s.tau_applied,
                });
            }
        }
    }
    for (_, p) in recording.samples::<PlanTrajectory>()? {
        of(throws, p.part_id).plan = Some(p);
    }

    for (_, s) in recording.samples::<ThrowStarted>()? {
        of(throws, s.part_id).started = Some(s);
    }

    for (_, l) in recording.samples::<ArmLoad>()? {
        of(throws, l.part_id).radius = Some(l.radius);
    }

    for (_, f) in recording.samples::<CameraMarkers>()? {
        if f.header.throw_id != 0 && f.count >= 2 {
            of(throws, f.header.throw_id).frames.push(f);
        }
    }

    for (_, l) in recording.samples::<CellLanding>()? {
        of(throws, l.part_id).landing = Some(l);
    }
    Ok(())
}

fn read_summary(run: &RunDir) -> Result<Option<Summary>, ReportError> {
    let path = run.summary();
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    serde_json::from_str(&text).map(Some).map_err(|e| ReportError::Record {
        path,
        why: e.to_string(),
    })
}

fn read_outcomes(run: &RunDir) -> Result<Vec<ThrowRecord>, ReportError> {
    throwcell_rundir::summary::read_outcomes(run).map_err(|e| ReportError::Record {
        why: format!("line {}: {}", e.line, e.why),
        path: e.path,
    })
}
