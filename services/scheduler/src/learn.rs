//! The learn schedule on the bus: [`LearnRun`] decides, this keeps the state file and logs.

use std::path::PathBuf;
use throwcell_bus::topics::{ConveyorPart, PlanIntent, PlanRefusal, PlanStatus, PlanTrajectory, Route, ThrowOutcome};
use throwcell_bus::BusError;
use throwcell_config::CellConfig;
use throwcell_learn::{Measurement, Memory, Outcome, SameGoal, Source};
use throwcell_model::{orientation::describe, Goal};
use throwcell_schedule::{LearnRun, Planned, Progress, Refused, Replan};

use crate::{band, refusal_name, Out};

/// The learning state's name for a part kind.
fn kind_name(kind: u32) -> String {
    match kind {
        0 => "block".into(),
        k => format!("kind-{k}"),
    }
}

pub struct Learning {
    run: LearnRun,
    memory: Memory,
    state: Option<PathBuf>,
    kind: String,
}

impl Learning {
    /// The learning of `goal`, from the state file when there is one.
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
        let kind = kind_name(0);
        let same = SameGoal::default();
        let start = memory.start(&kind, &goal, &same);
        let entry = memory.find(&kind, &goal, &same);
        let earlier = entry.map_or(0, |e| e.throws);
        let mut run = LearnRun::new(&kind, goal, settings, trials, &start, earlier);
        // A fresh goal starts from the transfer, applied once the goal's own plan is in.
        let source = match (start.source, memory.transfer(&kind)) {
            (Source::Fresh, Some(t)) => {
                run = run.with_transfer(t);
                "transferred"
            }
            (s, _) => s.name(),
        };
        tracing::info!(
            event = "learn_start",
            source,
            strategy = settings.strategy.name(),
            phi_hat_deg = start.virtual_goal.phi.to_degrees(),
            slope_phi = start.slope[2],
            trials,
            "learning starts"
        );
        Ok(Learning {
            run,
            memory,
            state,
            kind,
        })
    }

    pub fn done(&self) -> bool {
        self.run.done()
    }

    pub fn part(&mut self, part: &ConveyorPart, out: &mut Out) -> Result<(), BusError> {
        let (id, t) = (part.part_id, part.header.time_ns);
        match self.run.assign(id) {
            Some((trial, zhat)) => {
                tracing::info!(
                    event = "learn_trial",
                    part = id,
                    trial,
                    x = zhat.x,
                    y = zhat.y,
                    phi_deg = zhat.phi.to_degrees(),
                    y_dot = zhat.y_dot,
                    "trial at the virtual goal"
                );
                out.request(id, t, zhat, self.intent(id))
            }
            None => {
                tracing::info!(part = id, "no trial for this part: recirculated");
                out.route(id, t, Route::Recirculate)
            }
        }
    }

    /// The intent of the plan asked for `id`: a preview for the transfer is never thrown.
    fn intent(&self, id: u64) -> PlanIntent {
        if self.run.preview(id) {
            PlanIntent::Preview
        } else {
            PlanIntent::Throw
        }
    }

    pub fn plan(&mut self, plan: &PlanTrajectory, out: &mut Out) -> Result<(), BusError> {
        let (id, t) = (plan.part_id, plan.header.time_ns);
        if plan.status() == Some(PlanStatus::Planned) {
            return match self.run.planned(id, plan.release) {
                Some(Planned::Again(zhat)) => {
                    tracing::info!(
                        event = "learn_transfer",
                        part = id,
                        phi_hat_deg = zhat.phi.to_degrees(),
                        source = self.run.source().name(),
                        "the transfer looked up at the plan's release state: planning for its virtual goal"
                    );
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
                tracing::warn!(
                    part = id,
                    reason = refusal_name(plan),
                    phi_hat_deg = zhat.phi.to_degrees(),
                    "virtual goal refused: planning again"
                );
                out.request(id, t, zhat, PlanIntent::Throw)
            }
            Some(Replan::OutOfReach(band)) => {
                let reachable = (!band.is_empty()).then(|| describe(&band));
                tracing::error!(
                    event = "goal_out_of_reach",
                    part = id,
                    reason = refusal_name(plan),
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

    pub fn outcome(&mut self, o: &ThrowOutcome) {
        let id = o.header.throw_id;
        let m = o.fitted_z().map(|z| Measurement {
            z: Goal {
                x: z[0],
                y: z[1],
                phi: z[2],
                y_dot: z[3],
            },
            samples: o.samples,
            residual_pos: o.residual_pos,
            residual_phi: o.residual_phi,
        });
        let outcome = self.run.measured(id, m.as_ref());
        let learned = match outcome {
            Some(Outcome::Converged { norms }) => Some(("converged", norms)),
            Some(Outcome::Step { norms, .. }) => Some(("step", norms)),
            Some(Outcome::Diverged { norms }) => Some(("diverged", norms)),
            Some(Outcome::NotLearned { skip }) => {
                tracing::warn!(event = "learn_step", part = id, result = "not_learned", %skip, "not learned from");
                None
            }
            None if m.is_none() => {
                tracing::warn!(
                    event = "learn_step",
                    part = id,
                    result = "unmeasured",
                    "not learned from"
                );
                None
            }
            None => {
                tracing::warn!(part = id, "outcome of a part that is not a trial");
                None
            }
        };
        if let Some((result, norms)) = learned {
            let (cut, pulled_back) = match outcome {
                Some(Outcome::Step { cut, pulled_back, .. }) => (cut, pulled_back),
                _ => (false, false),
            };
            tracing::info!(
                event = "learn_step",
                part = id,
                result,
                pos_mm = norms.pos * 1e3,
                phi_deg = norms.phi.to_degrees(),
                y_dot = norms.y_dot,
                phi_hat_deg = self.run.learner().virtual_goal().phi.to_degrees(),
                cut,
                pulled_back,
                "learned from the throw"
            );
            self.save();
        }
        match self.run.progress() {
            Progress::Diverged if self.run.done() => tracing::error!(
                event = "learn_end",
                result = "diverged",
                "the error grew throw after throw: learning stops"
            ),
            Progress::Exhausted if self.run.done() => {
                tracing::warn!(event = "learn_end", result = "exhausted", "the trials ran out")
            }
            Progress::Converged { trial } if self.run.done() => {
                tracing::info!(event = "learn_end", result = "converged", trial, "learned")
            }
            _ => {}
        }
    }

    /// Writes the state file, whole or not at all.
    fn save(&mut self) {
        let Some(path) = &self.state else { return };
        let goal = self.run.learner().goal();
        self.memory
            .remember(&self.kind, &goal, self.run.learned(), &SameGoal::default());
        for sample in self.run.take_samples() {
            self.memory.record(sample);
        }
        crate::state::write(path, &self.memory);
    }
}
