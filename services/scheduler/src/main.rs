//! `throwcell-scheduler`: for each part on `conveyor/part` it chooses the goal and sends
//! `plan/request`; once the part's `plan/trajectory` is in it routes the part on
//! `conveyor/route` (thrown, rejected when there is no plan, recirculated when no throw is left
//! for it), and it follows `throw/outcome`. Three schedules: a fixed list of throws to one goal
//! (`--throws N`, [`ThrowList`]); the sort of `--parts N` parts into `[sort]`'s pallets or onto
//! `[assemble]`'s stack, journalled (`--sort`/`--assemble --journal FILE`, [`sort`]); or the
//! learning loop of section V-B at one goal (`--learn`, [`learn`]). With `--state FILE` it
//! starts from what earlier runs learned and writes back what this one learns after every
//! throw. Once its work is done it announces `Done` on `cell/status`.
//!
//! Before it decides on a part it reads every outcome already sent: in lock-step the simulator
//! sends the next part only after the last flight's outcome, so each decision sees the same
//! outcomes in every run. It takes a plan only in answer to a request of its own; a restarted
//! planner gets the requests it has not answered again, a restarted servo those of the parts
//! planned for a throw that has not started ([`Outstanding`]). A scheduler restarted on its
//! journal goes on from it.

mod learn;
mod sort;
mod state;

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;
use throwcell_bus::topics::{
    CellLanding, CellStatus, ConveyorPart, ConveyorRoute, Header, PalletSwapped, PlanIntent, PlanRefusal, PlanRequest,
    PlanStatus, PlanTrajectory, ProcessState, Route, ThrowOutcome, ThrowStarted, NO_NEST,
};
use throwcell_bus::{Bus, BusError, Publisher};
use throwcell_config::CellConfig;
use throwcell_learn::Measurement;
use throwcell_model::{orientation::describe, Goal, PhiInterval};
use throwcell_process::{finite_f64, CommonArgs};
use throwcell_schedule::{Answer, Outstanding, ThrowList};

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
    let [x, y, phi_deg, y_dot] = <[f64; 4]>::try_from(args.goal.as_slice()).unwrap_or_default();
    let goal = Goal {
        x,
        y,
        phi: phi_deg.to_radians(),
        y_dot,
    };
    let s = match args.common.start("scheduler") {
        Ok(s) => s,
        Err(code) => return code,
    };
    let layout = match args.assemble {
        true => sort::LayoutChoice::Assemble,
        false => sort::LayoutChoice::Sort,
    };
    let schedule: Result<Box<dyn Schedule>, String> = if args.sort || args.assemble {
        let journal = args.journal.clone().unwrap_or_default();
        sort::Sorting::start(&s.config, layout, args.parts, journal, args.state.clone()).map(|s| Box::new(s) as _)
    } else if args.learn {
        let strategy = args.strategy.as_deref();
        learn::Learning::start(&s.config, goal, args.trials, strategy, args.state).map(|l| Box::new(l) as _)
    } else {
        Ok(Box::new(ThrowList::repeat(goal, args.throws)))
    };
    match schedule {
        Ok(schedule) => throwcell_process::finish("scheduler", run(&s.config, &s.cell, schedule, s.restarted)),
        Err(message) => {
            tracing::error!(%message, "cannot start the schedule");
            eprintln!("throwcell-scheduler: {message}");
            ExitCode::from(2)
        }
    }
}

/// What decides the parts' goals: it answers a part's arrival, the plan for its request and
/// the throw's outcome, and is done once every part it needs has ended.
trait Schedule {
    fn part(&mut self, part: &ConveyorPart, out: &mut Out) -> Result<(), Failure>;
    fn plan(&mut self, plan: &PlanTrajectory, out: &mut Out) -> Result<(), Failure>;
    fn outcome(&mut self, o: &ThrowOutcome) -> Result<(), Failure>;
    fn done(&self) -> bool;
    /// An empty pallet replaced a full one.
    fn pallet_swapped(&mut self, _swap: &PalletSwapped) -> Result<(), Failure> {
        Ok(())
    }
    /// The conveyor took part `id` off the line unthrown.
    fn off_the_line(&mut self, _id: u64) -> Result<(), Failure> {
        Ok(())
    }
    /// Does the next piece of the work that spares the parts a wait; false when none is left.
    fn prepare(&mut self) -> bool {
        false
    }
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
    outstanding: Outstanding<PlanRequest>,
}

impl Out {
    /// Asks for a plan for a part of the cell's first kind.
    fn request(&mut self, part: u64, time_ns: u64, goal: Goal, intent: PlanIntent) -> Result<(), BusError> {
        self.request_kind(part, time_ns, (0, 0), goal, intent, None)
    }

    /// Asks for a plan for a part of kind and presentation `(kind, presentation)`, braking so.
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
        self.outstanding.sent(part, request.intent, request);
        Ok(())
    }

    /// Whether `plan` answers a request of this scheduler that is waiting, and for the
    /// schedule to act on: an answer for a restarted servo only waits for its throw to start.
    fn answered(&mut self, plan: &PlanTrajectory) -> bool {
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

    /// A process announced itself ready: a restarted planner gets the requests it lost, a
    /// restarted servo the plans of the throws it lost.
    fn peer_ready(&mut self, process: &str) -> Result<(), BusError> {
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

    fn route(&mut self, part: u64, time_ns: u64, route: Route) -> Result<(), BusError> {
        self.route_nest(part, time_ns, route, NO_NEST)
    }

    /// Routes the part; `nest`: the nest it is thrown to, or, rejected, gives up.
    fn route_nest(&mut self, part: u64, time_ns: u64, route: Route, nest: u32) -> Result<(), BusError> {
        self.routes.send(&ConveyorRoute {
            header: Header::new(0, time_ns, part),
            part_id: part,
            route: route.code(),
            nest,
        })?;
        Ok(())
    }
}

fn run(config: &CellConfig, cell_name: &str, mut schedule: Box<dyn Schedule>, restarted: bool) -> Result<(), Failure> {
    let bus = Bus::open(cell_name, "scheduler")?;
    let parts = bus.subscriber::<ConveyorPart>(config.bus.wait)?;
    let plans = bus.subscriber::<PlanTrajectory>(config.bus.wait)?;
    let outcomes = bus.subscriber::<ThrowOutcome>(config.bus.wait)?;
    let swaps = bus.subscriber::<PalletSwapped>(config.bus.wait)?;
    let starts = bus.subscriber::<ThrowStarted>(config.bus.wait)?;
    let landings = bus.subscriber::<CellLanding>(config.bus.wait)?;
    let peers = bus.subscriber::<CellStatus>(config.bus.wait)?;
    if !restarted {
        while schedule.prepare() {}
    }
    let mut out = Out {
        requests: bus.publisher::<PlanRequest>()?,
        routes: bus.publisher::<ConveyorRoute>()?,
        outstanding: Outstanding::default(),
    };
    // What the peers announced before this scheduler was ready is no news.
    while peers.try_recv()?.is_some() {}
    bus.announce(ProcessState::Ready)?;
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
                schedule.prepare();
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
            out.outstanding.started(started.part_id);
        }
        while let Some(landing) = landings.try_recv()? {
            if !landing.was_thrown() {
                out.outstanding.started(landing.part_id);
                schedule.off_the_line(landing.part_id)?;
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
            bus.announce(ProcessState::Done)?;
        }
    }
    let _ = bus.announce(ProcessState::Stopping);
    Ok(())
}

impl Schedule for ThrowList {
    fn part(&mut self, part: &ConveyorPart, out: &mut Out) -> Result<(), Failure> {
        let (id, t) = (part.part_id, part.header.time_ns);
        let Some(goal) = self.assign(id) else {
            tracing::info!(part = id, "no throw left for this part: recirculated");
            return Ok(out.route(id, t, Route::Recirculate)?);
        };
        tracing::info!(part = id, ?goal, "part assigned");
        Ok(out.request(id, t, goal, PlanIntent::Throw)?)
    }

    fn plan(&mut self, plan: &PlanTrajectory, out: &mut Out) -> Result<(), Failure> {
        let (id, t) = (plan.part_id, plan.header.time_ns);
        if plan.status() == Some(PlanStatus::Planned) {
            return Ok(out.route(id, t, Route::Throw)?);
        }
        if !self.rejected(id) {
            tracing::warn!(part = id, "plan of a part not in the journal");
        }
        let (reason, band) = (refusal_name(plan), band(plan));
        let reachable = (!band.is_empty()).then(|| describe(&band));
        tracing::warn!(
            part = id,
            status = plan.status,
            reason,
            reachable,
            "part rejected: no plan"
        );
        Ok(out.route(id, t, Route::Reject)?)
    }

    fn outcome(&mut self, o: &ThrowOutcome) -> Result<(), Failure> {
        if !self.measured(o.header.throw_id, o.z) {
            tracing::warn!(part = o.header.throw_id, "outcome of a part not in the journal");
        }
        Ok(())
    }

    fn done(&self) -> bool {
        ThrowList::done(self)
    }
}

fn refusal_name(plan: &PlanTrajectory) -> &'static str {
    plan.refusal().map_or("unknown", PlanRefusal::name)
}

/// The orientations the plan's landing point can be reached with, when the planner sent them.
fn band(plan: &PlanTrajectory) -> Vec<PhiInterval> {
    PhiInterval::from_pairs(plan.reach_band().unwrap_or_default())
}

/// What the camera measured of a throw, if it did.
fn measurement(o: &ThrowOutcome) -> Option<Measurement> {
    let z = o.fitted_z()?;
    Some(Measurement::of(z, o.samples, o.residual_pos, o.residual_phi))
}
