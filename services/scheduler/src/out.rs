//! What the scheduler does with a schedule's answers: [`Out`] sends its actions and keeps the
//! requests not yet answered; [`Keeper`] journals (and syncs) its events before they are acted
//! on, logs its notes and keeps the learned state after every throw learned from.

use std::fs::File;
use std::io::Write;
use std::path::PathBuf;
use throwcell_bus::topics::{
    ConveyorRoute, Header, PlanIntent, PlanRequest, PlanStatus, PlanTrajectory, Route, NO_NEST,
};
use throwcell_bus::{Bus, BusError, Publisher};
use throwcell_schedule::{Action, Answer, Level, Note, Outstanding, Request, Routing, Schedule};

use crate::Failure;

/// The ports a schedule answers on, and the requests still to be answered.
pub struct Out {
    requests: Publisher<PlanRequest>,
    routes: Publisher<ConveyorRoute>,
    outstanding: Outstanding<PlanRequest>,
}

impl Out {
    pub fn new(bus: &Bus) -> Result<Out, BusError> {
        Ok(Out {
            requests: bus.publisher::<PlanRequest>()?,
            routes: bus.publisher::<ConveyorRoute>()?,
            outstanding: Outstanding::default(),
        })
    }

    pub fn update_connections(&self) -> Result<(), BusError> {
        self.requests.update_connections()?;
        self.routes.update_connections()
    }

    /// Sends `action` for part `part` at `time_ns`.
    pub fn act(&mut self, part: u64, time_ns: u64, action: Action) -> Result<(), BusError> {
        match action {
            Action::None => Ok(()),
            Action::Request(r) => self.request(part, time_ns, &r),
            Action::Route { route, nest } => {
                let route = match route {
                    Routing::Throw => Route::Throw,
                    Routing::Reject => Route::Reject,
                    Routing::Recirculate => Route::Recirculate,
                };
                self.routes.send(&ConveyorRoute {
                    header: Header::new(0, time_ns, part),
                    part_id: part,
                    route: route.code(),
                    nest: nest.unwrap_or(NO_NEST),
                })?;
                Ok(())
            }
        }
    }

    fn request(&mut self, part: u64, time_ns: u64, r: &Request) -> Result<(), BusError> {
        let intent = match r.preview {
            true => PlanIntent::Preview,
            false => PlanIntent::Throw,
        };
        tracing::info!(
            event = "aimed",
            part,
            phi_hat_deg = r.virtual_goal.phi.to_degrees(),
            learned_throws = r.learned_throws,
            preview = r.preview,
            "plan requested for the virtual goal"
        );
        let z_hat = r.virtual_goal;
        let request = PlanRequest {
            header: Header::new(0, time_ns, part),
            part_id: part,
            goal: [z_hat.x, z_hat.y, z_hat.phi, z_hat.y_dot],
            intent: intent.code(),
            kind: r.lying.kind,
            presentation: r.lying.presentation,
            _pad: 0,
            braking: r.braking.unwrap_or(0.0),
        };
        self.requests.send(&request)?;
        self.outstanding.sent(part, request.intent, request);
        Ok(())
    }

    /// Whether `plan` answers a request of this scheduler that is waiting, and for the
    /// schedule to act on: an answer for a restarted servo only waits for its throw to start.
    pub fn answered(&mut self, plan: &PlanTrajectory) -> bool {
        let thrown = plan.status() == Some(PlanStatus::Planned) && plan.intent() == Some(PlanIntent::Throw);
        match self.outstanding.answered(plan.part_id, plan.intent, thrown) {
            Answer::Unasked => {
                tracing::info!(part = plan.part_id, "a plan answers no request waiting: passed over");
                false
            }
            Answer::ForTheServo => false,
            Answer::Act => true,
        }
    }

    /// Part `part`'s throw started, or the conveyor took it off the line.
    pub fn started(&mut self, part: u64) {
        self.outstanding.started(part);
    }

    /// A process announced itself ready: a restarted planner gets the requests it lost, a
    /// restarted servo the plans of the throws it lost.
    pub fn peer_ready(&mut self, process: &str) -> Result<(), BusError> {
        let again = match process {
            "planner" => self.outstanding.planner_restarted(),
            "servo" => self.outstanding.servo_restarted(),
            _ => return Ok(()),
        };
        for r in &again {
            tracing::warn!(
                part = r.part_id,
                process,
                "plan requested again for a restarted process"
            );
            self.requests.send(r)?;
        }
        Ok(())
    }
}

/// The journal and the learned state of a schedule.
pub struct Keeper {
    journal: Option<(File, PathBuf)>,
    /// Where the learned state is kept after every throw it learned from.
    state: Option<PathBuf>,
}

impl Keeper {
    pub fn new(journal: Option<(File, PathBuf)>, state: Option<PathBuf>) -> Keeper {
        Keeper { journal, state }
    }

    /// Journals (and syncs) every event `schedule` decided, logs every note and keeps the
    /// learned state.
    pub fn keep(&mut self, schedule: &mut dyn Schedule) -> Result<(), Failure> {
        let notes = schedule.take_notes();
        for note in &notes {
            if let (Note::Event(e), Some((file, path))) = (note, &mut self.journal) {
                writeln!(file, "{}", e.to_line())
                    .and_then(|_| file.sync_data())
                    .map_err(|e| Failure::Journal(format!("cannot write {}: {e}", path.display())))?;
            }
            log(note);
            if let (Note::Learned { .. }, Some(path), Some(memory)) = (note, &self.state, schedule.memory()) {
                crate::state::write(path, memory);
            }
        }
        Ok(())
    }
}

fn log(note: &Note) {
    let (event, part) = (note.event(), note.part());
    match note.level() {
        Level::Info => tracing::info!(event, part, "{note}"),
        Level::Warn => tracing::warn!(event, part, "{note}"),
        Level::Error => tracing::error!(event, part, "{note}"),
    }
}
