//! The sort schedule: a [`Sorter`] built from the config, over the run its journal holds.
//!
//! Every event is appended to the journal and synced to disk before the scheduler acts on it
//! (sends a plan request or a route). A scheduler started on an existing journal replays it
//! and goes on from there.

use std::fs::File;
use std::path::{Path, PathBuf};
use throwcell_config::{CellConfig, Lying};
use throwcell_learn::{Lessons, Memory};
use throwcell_model::{Cell, FlightModel, SearchOptions};
use throwcell_plan::Planner;
use throwcell_schedule::{parse_journal, PredictionOptions, Presented, SortRun, Sorter};

/// Which layout the parts go into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LayoutChoice {
    /// `[sort]`'s pallets, the largest clearance preferred.
    Sort,
    /// `[assemble]`'s stack, the steepest final approach preferred.
    Assemble,
}

/// A kind of `config` lying as `lying` says, with the flight model of each braking its
/// planner tries; kept for the process's life.
fn presented(config: &CellConfig, lying: Lying) -> Result<Presented<'static>, String> {
    let (kind, presentation) = (lying.kind as usize, lying.presentation as usize);
    let (part, turn) = config.lying_as(lying).map_err(|e| e.to_string())?;
    let cell = config.cell_presented(kind, presentation).map_err(|e| e.to_string())?;
    let model = config
        .flight_model_presented(kind, presentation, &cell)
        .map_err(|e| e.to_string())?;
    let cell: &'static Cell = Box::leak(Box::new(cell));
    let model: &'static dyn FlightModel = Box::leak(model);
    let planner = Planner::new(cell, model, config.planner.clone()).map_err(|e| format!("planner settings: {e}"))?;
    let brakings = (planner.brakings().into_iter())
        .map(|(b, m)| (b, m.map_or(model, |m| &*Box::leak(m))))
        .collect();
    Ok(Presented {
        name: part.name,
        lying,
        turn,
        cell,
        brakings,
        symmetry: part.symmetry,
        outline: part.shape.outline_about_com().map_err(|e| e.to_string())?,
    })
}

/// The sort of `parts` parts into the config's `layout`, journalled at `journal` (resumed
/// from it when it exists, and returned open for appending), starting from what `state` holds
/// (when it exists).
pub fn start(
    config: &CellConfig,
    layout: LayoutChoice,
    parts: u64,
    journal: PathBuf,
    state: Option<&Path>,
) -> Result<(Sorter<'static>, (File, PathBuf)), String> {
    let (layout, settings) = match layout {
        LayoutChoice::Sort => (config.layout(), config.sort.settings()),
        LayoutChoice::Assemble => (config.assembly(), config.assembly_settings()),
    };
    let layout = layout.map_err(|e| e.to_string())?;
    let y_dots = settings.y_dot.values().map_err(|e| e.to_string())?;
    let at = |e: &dyn std::fmt::Display| format!("{}: {e}", journal.display());
    let run = match std::fs::read_to_string(&journal) {
        Ok(text) => {
            let events = parse_journal(&text).map_err(|e| at(&e))?;
            tracing::info!(events = events.len(), path = %journal.display(), "resuming from the journal");
            SortRun::replay(layout, settings, &events).map_err(|e| at(&e))?
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            SortRun::new(layout, settings).map_err(|e| e.to_string())?
        }
        Err(e) => return Err(format!("cannot read {}: {e}", journal.display())),
    };
    let file = (File::options().create(true).append(true).open(&journal))
        .map_err(|e| format!("cannot open {}: {e}", journal.display()))?;
    let kinds = (config.lyings().into_iter())
        .map(|lying| presented(config, lying))
        .collect::<Result<Vec<_>, _>>()?;
    let memory = match state {
        Some(path) => crate::state::read(path)?,
        None => Memory::default(),
    };
    let learn = config.learn.settings(None).map_err(|e| e.to_string())?;
    let options = PredictionOptions {
        y_dots,
        samples: config.sort.flight_samples,
        approach: config.sort.approach,
        search: SearchOptions::default(),
    };
    let sorter = Sorter::new(run, parts, kinds, options, Lessons::new(memory, learn));
    Ok((sorter, (file, journal)))
}
