//! `throwcell-scheduler`: for each part on `conveyor/part` it chooses the goal and sends
//! `plan/request`; once the part's `plan/trajectory` is in it routes the part on
//! `conveyor/route` (thrown, or rejected when there is no plan; recirculated when no throw is
//! left for it). It follows `throw/outcome` to keep the journal of every part.
//!
//! Three schedules: a fixed list of throws to one goal (`--throws N`); the sort of `--parts N`
//! parts into the nests of `[sort]`'s pallets (`--sort --journal FILE`), each goal's orientation
//! turned by the part's symmetry into reach and its ẏ chosen for the largest clearance of the
//! flight, aimed with what the throws before taught; the same onto `[assemble]`'s stack
//! (`--assemble --journal FILE`), each step's ẏ chosen for the steepest final approach and a
//! missed step thrown again with the next part of its kind; or the learning loop of
//! section V-B (`--learn`): each part is a trial aimed at the virtual goal that the camera's
//! outcome of the trial before moved, until a measured throw meets the threshold or
//! `--trials` run out. With `--state FILE` it starts from what earlier runs learned and writes
//! back what this one learns, after every throw. Once its work is done it announces `Done` on
//! `cell/status`.
//!
//! Before it decides on a part it reads every outcome already sent: in lock-step the simulator
//! sends the next part only after the last flight's outcome, so each decision sees the same
//! outcomes in every run.
//!
//! It takes a plan only in answer to a request of its own. When a planner announces itself
//! ready again (it was restarted), the requests it has not answered are sent again; when a
//! servo does, so are the requests of the parts planned for a throw that has not started. A
//! scheduler restarted on its journal goes on from it (`--sort`, `--assemble`), with what the
//! throws taught read back from `--state`.

mod learn;
mod sort;
mod state;

use clap::Parser;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;
use throwcell_bus::topics::{
    CellLanding, CellStatus, ConveyorPart, ConveyorRoute, Header, PalletSwapped, PlanIntent, PlanRefusal, PlanRequest,
    PlanStatus, PlanTrajectory, ProcessState, Route, ThrowOutcome, ThrowStarted, NO_NEST,
};
use throwcell_bus::{Bus, BusError, Publisher};
use throwcell_config::CellConfig;
use throwcell_model::{orientation::describe, Goal, PhiInterval};
use throwcell_process::{finite_f64, CommonArgs};
use throwcell_schedule::ThrowList;

#[derive(Parser)]
#[command(name = "throwcell-scheduler", version, about = "Assigns parts to goals")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// The goal of every throw: x (m), y (m), φ (degrees), ẏ (m/s).
    #[arg(long, num_args = 4, value_names = ["X", "Y", "PHI_DEG", "YDOT"], allow_negative_numbers = true,
          value_parser = finite_f64, required_unless_present_any = ["sort", "assemble"])]
    goal: Vec<f64>,
    /// Number of throws (without `--learn` or `--sort`).
    #[arg(long, default_value_t = 1, conflicts_with_all = ["learn", "sort", "assemble"])]
    throws: usize,
    /// Sort the conveyor's parts into the nests of `[sort]`'s pallets.
    #[arg(long, conflicts_with_all = ["learn", "goal", "assemble"], requires = "journal")]
    sort: bool,
    /// Assemble: throw the conveyor's parts onto `[assemble]`'s stack, each step once the one
    /// below it is in place, aiming for the steepest final approach; a step missed is thrown
    /// again with the next part of its kind.
    #[arg(long, conflicts_with_all = ["learn", "goal"], requires = "journal")]
    assemble: bool,
    /// Parts the conveyor brings (with `--sort` or `--assemble`).
    #[arg(long, default_value_t = 1)]
    parts: u64,
    /// The journal of `--sort` or `--assemble`: one JSON line per event, resumed from when it
    /// exists.
    #[arg(long)]
    journal: Option<PathBuf>,
    /// Learn the goal: throw at a virtual goal that follows the measured error.
    #[arg(long)]
    learn: bool,
    /// Most trials of the learning loop.
    #[arg(long, default_value_t = 10, requires = "learn", value_parser = clap::value_parser!(u32).range(1..=1000))]
    trials: u32,
    /// The learning strategy, `paper` or `secant` (default: the config's `[learn] strategy`).
    #[arg(long, requires = "learn")]
    strategy: Option<String>,
    /// The learning state to start from and to update after every throw (JSON; created when
    /// missing): with `--learn` the goal's, with `--sort` or `--assemble` what every throw
    /// taught.
    #[arg(long)]
    state: Option<PathBuf>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let goal = match args.goal[..] {
        [x, y, phi_deg, y_dot] => Goal {
            x,
            y,
            phi: phi_deg.to_radians(),
            y_dot,
        },
        _ => Goal {
            x: 0.0,
            y: 0.0,
            phi: 0.0,
            y_dot: 0.0,
        },
    };
    let s = match args.common.start("scheduler") {
        Ok(s) => s,
        Err(code) => return code,
    };
    let schedule = if args.sort || args.assemble {
        let journal = args.journal.clone().unwrap_or_default();
        let layout = match args.assemble {
            true => sort::LayoutChoice::Assemble,
            false => sort::LayoutChoice::Sort,
        };
        match sort::Sorting::start(&s.config, layout, args.parts, journal, args.state.clone()) {
            Ok(sorting) => Schedule::Sort(Box::new(sorting)),
            Err(message) => {
                tracing::error!(%message, "cannot start sorting");
                eprintln!("throwcell-scheduler: {message}");
                return ExitCode::from(2);
            }
        }
    } else if args.learn {
        match learn::Learning::start(&s.config, goal, args.trials, args.strategy.as_deref(), args.state) {
            Ok(l) => Schedule::Learn(Box::new(l)),
            Err(message) => {
                tracing::error!(%message, "cannot start learning");
                eprintln!("throwcell-scheduler: {message}");
                return ExitCode::from(2);
            }
        }
    } else {
        Schedule::List(ThrowList::repeat(goal, args.throws))
    };
    throwcell_process::finish("scheduler", run(&s.config, &s.cell, schedule, s.restarted))
}

/// What decides the parts' goals.
enum Schedule {
    List(ThrowList),
    Learn(Box<learn::Learning>),
    Sort(Box<sort::Sorting>),
}

/// Why the scheduler stopped.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    #[error(transparent)]
    Bus(#[from] BusError),
    /// The journal could not be written: no decision may go on without it.
    #[error("journal: {0}")]
    Journal(String),
}

/// The ports a schedule answers on, and the requests still to be answered.
pub struct Out {
    requests: Publisher<PlanRequest>,
    routes: Publisher<ConveyorRoute>,
    /// Requests sent and not answered yet, by part and intent.
    pending: BTreeMap<(u64, u32), PlanRequest>,
    /// The requests of parts planned for a throw that has not started, by part.
    unstarted: BTreeMap<u64, PlanRequest>,
    /// Parts asked for again for a restarted servo: their answer goes to the servo alone.
    replanned: BTreeSet<u64>,
}

impl Out {
    /// Asks for a plan for a part of the cell's first kind.
    fn request(&mut self, part: u64, time_ns: u64, goal: Goal, intent: PlanIntent) -> Result<(), BusError> {
        self.request_kind(part, time_ns, (0, 0), goal, intent, None)
    }

    /// Asks for a plan for a part of kind and presentation `(kind, presentation)`.
    fn request_kind(
        &mut self,
        part: u64,
        time_ns: u64,
        (kind, presentation): (u32, u32),
        goal: Goal,
        intent: PlanIntent,
        braking: Option<f64>,
    ) -> Result<(), BusError> {
        let request = PlanRequest {
            header: Header::new(0, time_ns, part),
            part_id: part,
            goal: [goal.x, goal.y, goal.phi, goal.y_dot],
            intent: intent.code(),
            kind,
            presentation,
            _pad: 0,
            braking: braking.unwrap_or(0.0),
        };
        self.requests.send(&request)?;
        self.pending.insert((part, request.intent), request);
        Ok(())
    }

    /// Whether `plan` answers a request of this scheduler that is waiting, and for the
    /// schedule to act on: an answer for a restarted servo only moves its part to `unstarted`.
    fn answered(&mut self, plan: &PlanTrajectory) -> bool {
        let Some(request) = self.pending.remove(&(plan.part_id, plan.intent)) else {
            tracing::info!(part = plan.part_id, "a plan answers no request waiting: passed over");
            return false;
        };
        let thrown = plan.status() == Some(PlanStatus::Planned) && plan.intent() == Some(PlanIntent::Throw);
        if thrown {
            self.unstarted.insert(plan.part_id, request);
        }
        !self.replanned.remove(&plan.part_id)
    }

    /// A process announced itself ready: a restarted planner gets the requests it lost, a
    /// restarted servo the plans of the throws it lost.
    fn peer_ready(&mut self, process: &str) -> Result<(), BusError> {
        let again: Vec<PlanRequest> = match process {
            "planner" => self.pending.values().copied().collect(),
            "servo" => {
                let lost: Vec<PlanRequest> = std::mem::take(&mut self.unstarted).into_values().collect();
                for r in &lost {
                    self.replanned.insert(r.part_id);
                    self.pending.insert((r.part_id, r.intent), *r);
                }
                lost
            }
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

    fn route(&mut self, part: u64, time_ns: u64, route: Route) -> Result<(), BusError> {
        self.send_route(part, time_ns, route, NO_NEST)
    }

    /// The part is thrown, aimed at `nest`.
    fn throw_to(&mut self, part: u64, time_ns: u64, nest: u32) -> Result<(), BusError> {
        self.send_route(part, time_ns, Route::Throw, nest)
    }

    /// The part is rejected, giving up `nest`, which no throw reaches.
    fn reject_giving_up(&mut self, part: u64, time_ns: u64, nest: u32) -> Result<(), BusError> {
        self.send_route(part, time_ns, Route::Reject, nest)
    }

    fn send_route(&mut self, part: u64, time_ns: u64, route: Route, nest: u32) -> Result<(), BusError> {
        self.routes.send(&ConveyorRoute {
            header: Header::new(0, time_ns, part),
            part_id: part,
            route: route.code(),
            nest,
        })?;
        Ok(())
    }
}

fn run(config: &CellConfig, cell_name: &str, mut schedule: Schedule, restarted: bool) -> Result<(), Failure> {
    let bus = Bus::open(cell_name, "scheduler")?;
    let parts = bus.subscriber::<ConveyorPart>(config.bus.wait)?;
    let plans = bus.subscriber::<PlanTrajectory>(config.bus.wait)?;
    let outcomes = bus.subscriber::<ThrowOutcome>(config.bus.wait)?;
    let swaps = bus.subscriber::<PalletSwapped>(config.bus.wait)?;
    let starts = bus.subscriber::<ThrowStarted>(config.bus.wait)?;
    let landings = bus.subscriber::<CellLanding>(config.bus.wait)?;
    let peers = bus.subscriber::<CellStatus>(config.bus.wait)?;
    if let Some(s) = schedule.as_sort().filter(|_| !restarted) {
        s.prepare_nests();
    }
    let mut out = Out {
        requests: bus.publisher::<PlanRequest>()?,
        routes: bus.publisher::<ConveyorRoute>()?,
        pending: BTreeMap::new(),
        unstarted: BTreeMap::new(),
        replanned: BTreeSet::new(),
    };
    let status = bus.publisher::<CellStatus>()?;
    // What the peers announced before this scheduler was ready is no news.
    while peers.try_recv()?.is_some() {}
    announce(&status, ProcessState::Ready)?;
    tracing::info!(cell = cell_name, "scheduler ready");
    let mut announced_done = false;
    loop {
        match parts.recv_timeout(Duration::from_millis(10)) {
            Ok(Some(part)) => {
                // What came before the part: the last throw's outcome, then a pallet swap.
                while let Some(o) = outcomes.try_recv()? {
                    schedule.outcome(&o)?;
                }
                while let Some(s) = swaps.try_recv()? {
                    schedule.pallet_swapped(&s)?;
                }
                schedule.part(&part, &mut out)?;
            }
            Ok(None) => {
                out.requests.update_connections()?;
                out.routes.update_connections()?;
                if let Some(s) = schedule.as_sort() {
                    s.prepare_one();
                }
            }
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e.into()),
        }
        while let Some(plan) = plans.try_recv()? {
            if out.answered(&plan) {
                schedule.plan(&plan, &mut out)?;
            }
        }
        while let Some(started) = starts.try_recv()? {
            out.unstarted.remove(&started.part_id);
        }
        while let Some(landing) = landings.try_recv()? {
            if !landing.was_thrown() {
                out.unstarted.remove(&landing.part_id);
                if let Some(s) = schedule.as_sort() {
                    s.off_the_line(landing.part_id)?;
                }
            }
        }
        // After the plans: a plan that came before a restarted servo was ready is asked again.
        while let Some(s) = peers.try_recv()? {
            if s.state() == Some(ProcessState::Ready) {
                out.peer_ready(s.process_name().unwrap_or_default())?;
            }
        }
        while let Some(o) = outcomes.try_recv()? {
            schedule.outcome(&o)?;
        }
        if schedule.done() && !announced_done {
            announced_done = true;
            tracing::info!(event = "schedule_done", "every throw measured");
            announce(&status, ProcessState::Done)?;
        }
    }
    let _ = announce(&status, ProcessState::Stopping);
    Ok(())
}

fn announce(status: &Publisher<CellStatus>, state: ProcessState) -> Result<(), BusError> {
    match CellStatus::new(Header::new(0, 0, 0), "scheduler", state) {
        Some(s) => status.send(&s).map(drop),
        None => Ok(()),
    }
}

impl Schedule {
    fn as_sort(&mut self) -> Option<&mut sort::Sorting> {
        match self {
            Schedule::Sort(s) => Some(s),
            _ => None,
        }
    }

    fn part(&mut self, part: &ConveyorPart, out: &mut Out) -> Result<(), Failure> {
        let (id, t) = (part.part_id, part.header.time_ns);
        match self {
            Schedule::Sort(s) => s.part(part, out),
            Schedule::List(list) => match list.assign(id) {
                Some(goal) => {
                    tracing::info!(
                        part = id,
                        x = goal.x,
                        y = goal.y,
                        phi_deg = goal.phi.to_degrees(),
                        y_dot = goal.y_dot,
                        "part assigned"
                    );
                    Ok(out.request(id, t, goal, PlanIntent::Throw)?)
                }
                None => {
                    tracing::info!(part = id, "no throw left for this part: recirculated");
                    Ok(out.route(id, t, Route::Recirculate)?)
                }
            },
            Schedule::Learn(l) => Ok(l.part(part, out)?),
        }
    }

    fn plan(&mut self, plan: &PlanTrajectory, out: &mut Out) -> Result<(), Failure> {
        let (id, t) = (plan.part_id, plan.header.time_ns);
        let list = match self {
            Schedule::Learn(l) => return Ok(l.plan(plan, out)?),
            Schedule::Sort(s) => return s.plan_reply(plan, out),
            Schedule::List(list) => list,
        };
        if plan.status() == Some(PlanStatus::Planned) {
            return Ok(out.route(id, t, Route::Throw)?);
        }
        if !list.rejected(id) {
            tracing::warn!(part = id, "plan of a part not in the journal");
        }
        tracing::warn!(
            part = id,
            status = plan.status,
            reason = refusal_name(plan),
            reachable = reachable(plan).as_deref(),
            "part rejected: no plan"
        );
        Ok(out.route(id, t, Route::Reject)?)
    }

    fn outcome(&mut self, o: &ThrowOutcome) -> Result<(), Failure> {
        match self {
            Schedule::List(list) => {
                if !list.measured(o.header.throw_id, o.z) {
                    tracing::warn!(part = o.header.throw_id, "outcome of a part not in the journal");
                }
            }
            Schedule::Learn(l) => l.outcome(o),
            Schedule::Sort(s) => s.outcome(o)?,
        }
        Ok(())
    }

    fn pallet_swapped(&mut self, swap: &PalletSwapped) -> Result<(), Failure> {
        match self {
            Schedule::Sort(s) => s.pallet_swapped(swap.pallet_id, swap.header.time_ns),
            _ => Ok(()),
        }
    }

    fn done(&self) -> bool {
        match self {
            Schedule::List(list) => list.done(),
            Schedule::Learn(l) => l.done(),
            Schedule::Sort(s) => s.done(),
        }
    }
}

fn refusal_name(plan: &PlanTrajectory) -> &'static str {
    plan.refusal().map_or("unknown", PlanRefusal::name)
}

/// The orientations the plan's landing point can be reached with, when the planner sent them.
fn band(plan: &PlanTrajectory) -> Vec<PhiInterval> {
    PhiInterval::from_pairs(plan.reach_band().unwrap_or_default())
}

/// [`band`] in words, `None` when there is none.
fn reachable(plan: &PlanTrajectory) -> Option<String> {
    let band = band(plan);
    (!band.is_empty()).then(|| describe(&band))
}
