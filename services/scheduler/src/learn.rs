//! The learn schedule on the bus: [`LearnRun`] decides, this keeps the state file and logs.

use std::path::PathBuf;
use throwcell_bus::topics::{ConveyorPart, PlanIntent, PlanRefusal, PlanStatus, PlanTrajectory, Route, ThrowOutcome};
use throwcell_bus::BusError;
use throwcell_config::CellConfig;
use throwcell_learn::{LearnRun, Memory, Outcome, Planned, Refused, Replan};
use throwcell_model::{orientation::describe, Goal};

use crate::{band, measurement, refusal_name, Failure, Out, Schedule};

pub struct Learning {
    run: LearnRun,
    memory: Memory,
    state: Option<PathBuf>,
}

impl Learning {
    /// The learning of `goal` (a part of the cell's first kind, "block" in the state), from
    /// the state file when there is one.
    pub fn start(
        config: &CellConfig,
        goal: Goal,
        trials: u32,
        strategy: Option<&str>,
        state: Option<PathBuf>,
    ) -> Result<Learning, String> {
        let settings = config.learn.settings(strategy).map_err(|e| e.to_string())?;
        let memory = match &state {
            Some(path) => crate::state::read(path)?,
            None => Memory::default(),
        };
        let (run, source) = LearnRun::from_memory("block", goal, settings, trials, &memory);
        let (virtual_goal, slope) = (run.learner().virtual_goal(), run.learner().slope());
        let (strategy, phi_hat_deg) = (settings.strategy.name(), virtual_goal.phi.to_degrees());
        tracing::info!(
            event = "learn_start",
            source,
            strategy,
            phi_hat_deg,
            slope_phi = slope[2],
            trials,
            "learning starts"
        );
        Ok(Learning { run, memory, state })
    }

    fn trial(&mut self, part: &ConveyorPart, out: &mut Out) -> Result<(), BusError> {
        let (id, t) = (part.part_id, part.header.time_ns);
        let Some((trial, zhat)) = self.run.assign(id) else {
            tracing::info!(part = id, "no trial for this part: recirculated");
            return out.route(id, t, Route::Recirculate);
        };
        tracing::info!(event = "learn_trial", part = id, trial, virtual_goal = ?zhat, "trial at the virtual goal");
        out.request(id, t, zhat, self.intent(id))
    }

    /// The intent of the plan asked for `id`: a preview for the transfer is never thrown.
    fn intent(&self, id: u64) -> PlanIntent {
        match self.run.preview(id) {
            true => PlanIntent::Preview,
            false => PlanIntent::Throw,
        }
    }

    fn planned(&mut self, plan: &PlanTrajectory, out: &mut Out) -> Result<(), BusError> {
        let (id, t, reason) = (plan.part_id, plan.header.time_ns, refusal_name(plan));
        if plan.status() == Some(PlanStatus::Planned) {
            return match self.run.planned(id, plan.release) {
                Some(Planned::Again(zhat)) => {
                    let source = self.run.source().name();
                    tracing::info!(event = "learn_transfer", part = id, virtual_goal = ?zhat, source,
                        "the transfer looked up at the plan's release state: planning for its virtual goal");
                    out.request(id, t, zhat, self.intent(id))
                }
                Some(Planned::Throw) => out.route(id, t, Route::Throw),
                None => {
                    tracing::warn!(part = id, "plan of a part that is not a trial");
                    out.route(id, t, Route::Throw)
                }
            };
        }
        let why = match plan.refusal() {
            Some(PlanRefusal::OrientationOutOfReach) => Refused::Orientation(band(plan)),
            _ => Refused::Other,
        };
        match self.run.refused(id, why) {
            Some(Replan::Again(zhat)) => {
                tracing::warn!(part = id, reason, virtual_goal = ?zhat, "virtual goal refused: planning again");
                out.request(id, t, zhat, PlanIntent::Throw)
            }
            Some(Replan::OutOfReach(band)) => {
                let reachable = (!band.is_empty()).then(|| describe(&band));
                tracing::error!(
                    event = "goal_out_of_reach",
                    part = id,
                    reason,
                    reachable = reachable.as_deref(),
                    "the goal is out of reach: learning stops"
                );
                out.route(id, t, Route::Reject)
            }
            None => {
                tracing::warn!(part = id, "refusal of a part that is not a trial");
                out.route(id, t, Route::Reject)
            }
        }
    }

    fn measured(&mut self, o: &ThrowOutcome) {
        let (id, m) = (o.header.throw_id, measurement(o));
        match self.run.measured(id, m.as_ref()) {
            Some(Outcome::NotLearned { skip }) => {
                tracing::warn!(event = "learn_step", part = id, result = "not_learned", %skip, "not learned from")
            }
            Some(outcome) => {
                let virtual_goal = self.run.learner().virtual_goal();
                tracing::info!(
                    event = "learn_step",
                    part = id,
                    result = outcome.name(),
                    ?outcome,
                    ?virtual_goal,
                    "learned from the throw"
                );
                if let Some(path) = &self.state {
                    self.run.keep_in(&mut self.memory);
                    crate::state::write(path, &self.memory);
                }
            }
            None => tracing::warn!(
                part = id,
                measured = m.is_some(),
                "not learned from: unmeasured, or no trial"
            ),
        }
        if self.run.done() {
            tracing::info!(event = "learn_end", progress = ?self.run.progress(), "learning ends");
        }
    }
}

impl Schedule for Learning {
    fn part(&mut self, part: &ConveyorPart, out: &mut Out) -> Result<(), Failure> {
        Ok(self.trial(part, out)?)
    }

    fn plan(&mut self, plan: &PlanTrajectory, out: &mut Out) -> Result<(), Failure> {
        Ok(self.planned(plan, out)?)
    }

    fn outcome(&mut self, o: &ThrowOutcome) -> Result<(), Failure> {
        self.measured(o);
        Ok(())
    }

    fn done(&self) -> bool {
        self.run.done()
    }
}
