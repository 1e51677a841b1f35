//! The sort schedule on the bus: [`Sorter`] decides; this builds it from the config, keeps its
//! journal and the learned state, and logs and sends what it decides.
//!
//! Every event is appended to the journal and synced to disk before the scheduler acts on it
//! (sends a plan request or a route). A scheduler started on an existing journal replays it
//! and goes on from there.

use std::fs::File;
use std::io::Write;
use std::path::PathBuf;
use throwcell_bus::topics::{
    ConveyorPart, PalletSwapped, PlanIntent, PlanStatus, PlanTrajectory, Route, ThrowOutcome, NO_NEST,
};
use throwcell_config::CellConfig;
use throwcell_learn::{Lessons, Memory};
use throwcell_model::{Cell, FlightModel, SearchOptions};
use throwcell_plan::Planner;
use throwcell_schedule::{parse_journal, Action, Note, PredictionOptions, Presented, Routing, SortRun, Sorter};

use crate::{band, measurement, refusal_name, Failure, Out, Schedule};

pub struct Sorting {
    sorter: Sorter<'static>,
    journal: File,
    journal_path: PathBuf,
    /// Where the learned state is kept after every throw it learned from.
    state: Option<PathBuf>,
}

/// Which layout the parts go into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LayoutChoice {
    /// `[sort]`'s pallets, the largest clearance preferred.
    Sort,
    /// `[assemble]`'s stack, the steepest final approach preferred.
    Assemble,
}

/// Kind `kind` of `config` lying as its presentation `presentation` says, with the flight
/// model of each braking its planner tries; kept for the process's life.
fn presented(config: &CellConfig, kind: usize, presentation: usize) -> Result<Presented<'static>, String> {
    let (lying, turn) = config.presented(kind, presentation).map_err(|e| e.to_string())?;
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
        name: lying.name,
        kind: kind as u32,
        presentation: presentation as u32,
        turn,
        cell,
        brakings,
        symmetry: lying.symmetry,
        outline: lying.shape.outline_about_com().map_err(|e| e.to_string())?,
    })
}

impl Sorting {
    /// The sort of `parts` parts into the config's `layout`, journalled at `journal` (resumed
    /// from it when it exists), what the throws teach kept at `state` (read back when it exists).
    pub fn start(
        config: &CellConfig,
        layout: LayoutChoice,
        parts: u64,
        journal: PathBuf,
        state: Option<PathBuf>,
    ) -> Result<Sorting, String> {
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
        let mut kinds = Vec::new();
        for k in 0..config.parts().count() {
            for p in 0..config.presentations(k) {
                kinds.push(presented(config, k, p)?);
            }
        }
        let memory = match &state {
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
        Ok(Sorting {
            sorter,
            journal: file,
            journal_path: journal,
            state,
        })
    }
}

impl Schedule for Sorting {
    fn part(&mut self, part: &ConveyorPart, out: &mut Out) -> Result<(), Failure> {
        // Timed for the summary's `planner_ms` only: nothing is decided by it.
        let started = std::time::Instant::now();
        let action = self.sorter.part(part.part_id, part.kind, part.presentation);
        let result = self.settle(part.part_id, part.header.time_ns, action, out);
        let decide_ms = started.elapsed().as_secs_f64() * 1e3;
        tracing::info!(event = "decided", part = part.part_id, decide_ms, "part decided");
        result
    }

    fn plan(&mut self, plan: &PlanTrajectory, out: &mut Out) -> Result<(), Failure> {
        let reply = match plan.status() == Some(PlanStatus::Planned) {
            true => Ok(plan.release),
            false => {
                tracing::warn!(
                    part = plan.part_id,
                    reason = refusal_name(plan),
                    "the planner refused the throw"
                );
                Err(band(plan).iter().map(|i| [i.min, i.max]).collect())
            }
        };
        let action = self.sorter.plan_reply(plan.part_id, reply);
        self.settle(plan.part_id, plan.header.time_ns, action, out)
    }

    fn outcome(&mut self, o: &ThrowOutcome) -> Result<(), Failure> {
        self.sorter.outcome(o.header.throw_id, measurement(o).as_ref());
        self.write_notes()
    }

    fn done(&self) -> bool {
        self.sorter.done()
    }

    fn pallet_swapped(&mut self, swap: &PalletSwapped) -> Result<(), Failure> {
        self.sorter.pallet_swapped(swap.pallet_id, swap.header.time_ns);
        self.write_notes()
    }

    fn off_the_line(&mut self, id: u64) -> Result<(), Failure> {
        self.sorter.off_the_line(id);
        self.write_notes()
    }

    /// Prepares a nest's landing curves and flights (see [`Sorter::prepare_one`]).
    fn prepare(&mut self) -> bool {
        self.sorter.prepare_one()
    }
}

impl Sorting {
    /// Journals and logs what was decided, then sends `action` for part `id`.
    fn settle(&mut self, id: u64, t: u64, action: Action, out: &mut Out) -> Result<(), Failure> {
        self.write_notes()?;
        match action {
            Action::None => {}
            Action::Request(r) => {
                tracing::info!(
                    event = "aimed",
                    part = id,
                    phi_hat_deg = r.virtual_goal.phi.to_degrees(),
                    learned_throws = r.learned_throws,
                    "virtual goal"
                );
                out.request_kind(id, t, r.lying, r.virtual_goal, PlanIntent::Throw, r.braking)?;
            }
            Action::Route { route, nest } => {
                let route = match route {
                    Routing::Throw => Route::Throw,
                    Routing::Reject => Route::Reject,
                    Routing::Recirculate => Route::Recirculate,
                };
                out.route_nest(id, t, route, nest.unwrap_or(NO_NEST))?;
            }
        }
        Ok(())
    }

    /// Journals (and syncs) every event decided, logs every note, keeps the learned state.
    fn write_notes(&mut self) -> Result<(), Failure> {
        for note in self.sorter.take_notes() {
            match note {
                Note::Event(e) => {
                    writeln!(self.journal, "{}", e.to_line())
                        .and_then(|_| self.journal.sync_data())
                        .map_err(|e| Failure::Journal(format!("cannot write {}: {e}", self.journal_path.display())))?;
                    tracing::info!(event = e.name(), part = e.part(), line = %e.to_line(), "journalled");
                }
                Note::Refused(error) => tracing::warn!(%error, "decision refused"),
                Note::PassedOver { part, what } => tracing::info!(part, "{what}: passed over"),
                Note::Learned { part, kind, outcome } => {
                    tracing::info!(
                        event = "sort_learn",
                        part,
                        kind,
                        result = outcome.name(),
                        ?outcome,
                        "learned"
                    );
                    if let Some(path) = &self.state {
                        crate::state::write(path, self.sorter.lessons().memory());
                    }
                }
            }
        }
        Ok(())
    }
}
