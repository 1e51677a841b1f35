//! `throwcell-scheduler`: for each part on `conveyor/part` it chooses the goal and sends
//! `plan/request`; once the part's `plan/trajectory` is in it routes the part on
//! `conveyor/route` (thrown, rejected when there is no plan, recirculated when no throw is left
//! for it), and it follows `throw/outcome`. Three [`Schedule`]s decide: a fixed list of throws
//! to one goal (`--throws N`, [`ThrowList`]); the sort of `--parts N` parts into `[sort]`'s
//! pallets or onto `[assemble]`'s stack, journalled (`--sort`/`--assemble --journal FILE`,
//! [`sort`]); or the learning loop of section V-B at one goal (`--learn`, [`Learning`]). This
//! process feeds them the bus's samples, journals and logs their notes, and sends their actions
//! ([`out`]). With `--state FILE` it
//! starts from what earlier runs learned and writes back what this one learns after every
//! throw. Once its work is done it announces `Done` on `cell/status`.
//!
//! Before it decides on a part it reads every outcome already sent: in lock-step the simulator
//! sends the next part only after the last flight's outcome, so each decision sees the same
//! outcomes in every run. It takes a plan only in answer to a request of its own; a restarted
//! planner gets the requests it has not answered again, a restarted servo those of the parts
//! planned for a throw that has not started ([`Outstanding`]). A scheduler restarted on its
//! journal goes on from it.

mod out;
mod sort;
mod state;

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;
use throwcell_bus::topics::{
    CellLanding, CellStatus, ConveyorPart, PalletSwapped, PlanRefusal, PlanStatus, PlanTrajectory, ProcessState,
    ThrowOutcome, ThrowStarted,
};
use throwcell_bus::{Bus, BusError};
use throwcell_config::CellConfig;
use throwcell_learn::Measurement;
use throwcell_model::{Goal, Lying, PhiInterval};
use throwcell_process::{finite_f64, main_of, CommonArgs, Exit};
use throwcell_schedule::{Learning, Reply, Schedule, ThrowList};

use out::{Keeper, Out};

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
    /// The landing curves at the nests, traced by the launcher (`curves.json`): the sort
    /// starts from them instead of tracing its own.
    #[arg(long, requires = "journal")]
    curves: Option<PathBuf>,
}

fn main() -> ExitCode {
    main_of("throwcell-scheduler", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    let [x, y, phi_deg, y_dot] = <[f64; 4]>::try_from(args.goal.as_slice()).unwrap_or_default();
    let goal = Goal {
        x,
        y,
        phi: phi_deg.to_radians(),
        y_dot,
    };
    let s = args.common.start("scheduler")?;
    let (schedule, keeper) = schedule(&args, &s.config, goal).map_err(throwcell_process::bad_input)?;
    run(&s.config, &s.cell, schedule, keeper, s.restarted).map_err(throwcell_process::failed("scheduler"))
}

/// The schedule the arguments ask for, and what keeps its journal and learned state.
fn schedule(args: &Args, config: &CellConfig, goal: Goal) -> Result<(Box<dyn Schedule>, Keeper), String> {
    let state = args.state.clone();
    if args.sort || args.assemble {
        let layout = match args.assemble {
            true => sort::LayoutChoice::Assemble,
            false => sort::LayoutChoice::Sort,
        };
        let journal = args.journal.clone().unwrap_or_default();
        let (sorter, journal) = sort::start(config, layout, args.parts, journal, state.as_deref())?;
        let sorter = sorter.with_traced(throwcell_process::curves::read_or_trace(args.curves.as_deref()));
        return Ok((Box::new(sorter), Keeper::new(Some(journal), state)));
    }
    if !args.learn {
        return Ok((Box::new(ThrowList::repeat(goal, args.throws)), Keeper::new(None, None)));
    }
    let settings = config
        .learn
        .settings(args.strategy.as_deref())
        .map_err(|e| e.to_string())?;
    let memory = match &state {
        Some(path) => state::read(path)?,
        None => throwcell_learn::Memory::default(),
    };
    let learning = Learning::new("block", goal, settings, args.trials, memory);
    let learner = learning.run().learner();
    tracing::info!(
        event = "learn_start",
        source = learning.start(),
        strategy = settings.strategy.name(),
        phi_hat_deg = learner.virtual_goal().phi.to_degrees(),
        slope_phi = learner.slope()[2],
        trials = args.trials,
        "learning starts"
    );
    Ok((Box::new(learning), Keeper::new(None, state)))
}

fn run(
    config: &CellConfig,
    cell_name: &str,
    mut schedule: Box<dyn Schedule>,
    mut keeper: Keeper,
    restarted: bool,
) -> Result<(), Failure> {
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
    let mut out = Out::new(&bus)?;
    // What the peers announced before this scheduler was ready is no news.
    while peers.try_recv()?.is_some() {}
    bus.announce(ProcessState::Ready)?;
    tracing::info!(cell = cell_name, "scheduler ready");
    let mut announced_done = false;
    let heard = |schedule: &mut Box<dyn Schedule>, keeper: &mut Keeper, o: &ThrowOutcome| {
        schedule.outcome(o.header.throw_id, measurement(o).as_ref());
        keeper.keep(schedule.as_mut())
    };
    let landed = |schedule: &mut Box<dyn Schedule>, keeper: &mut Keeper, out: &mut Out, l: &CellLanding| {
        if l.was_thrown() {
            return Ok(());
        }
        out.started(l.part_id);
        schedule.off_the_line(l.part_id);
        keeper.keep(schedule.as_mut())
    };
    loop {
        match parts.recv_timeout(Duration::from_millis(10)) {
            Ok(Some(part)) => {
                // What came before the part: the last throw's outcome, the parts taken off the
                // line (a resumed cell's under way at its stop), then a pallet swap.
                while let Some(o) = outcomes.try_recv()? {
                    heard(&mut schedule, &mut keeper, &o)?;
                }
                while let Some(l) = landings.try_recv()? {
                    landed(&mut schedule, &mut keeper, &mut out, &l)?;
                }
                while let Some(s) = swaps.try_recv()? {
                    schedule.pallet_swapped(s.pallet_id, s.header.time_ns);
                    keeper.keep(schedule.as_mut())?;
                }
                // Timed for the summary's `planner_ms` only: nothing is decided by it.
                let started = std::time::Instant::now();
                let action = schedule.part(part.part_id, Lying::new(part.kind, part.presentation));
                let (id, t) = (part.part_id, part.header.time_ns);
                let kept = keeper.keep(schedule.as_mut());
                let decide_ms = started.elapsed().as_secs_f64() * 1e3;
                tracing::info!(event = "decided", part = id, decide_ms, "part decided");
                kept?;
                out.act(id, t, action)?;
            }
            Ok(None) => {
                out.update_connections()?;
                schedule.prepare();
            }
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e.into()),
        }
        while let Some(plan) = plans.try_recv()? {
            if out.answered(&plan) {
                let reply = reply(&plan);
                let action = schedule.plan(plan.part_id, &reply);
                keeper.keep(schedule.as_mut())?;
                out.act(plan.part_id, plan.header.time_ns, action)?;
            }
        }
        while let Some(started) = starts.try_recv()? {
            out.started(started.part_id);
        }
        while let Some(l) = landings.try_recv()? {
            landed(&mut schedule, &mut keeper, &mut out, &l)?;
        }
        // After the plans: a plan that came before a restarted servo was ready is asked again.
        while let Some(s) = peers.try_recv()? {
            if s.state() == Some(ProcessState::Ready) {
                out.peer_ready(s.process_name().unwrap_or_default())?;
            }
        }
        while let Some(o) = outcomes.try_recv()? {
            heard(&mut schedule, &mut keeper, &o)?;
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

/// Why the scheduler stopped.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    #[error(transparent)]
    Bus(#[from] BusError),
    /// The journal could not be written: no decision may go on without it.
    #[error("journal: {0}")]
    Journal(String),
}

/// The planner's answer as the schedules take it; a refusal is logged.
fn reply(plan: &PlanTrajectory) -> Reply {
    if plan.status() == Some(PlanStatus::Planned) {
        return Reply::Planned { release: plan.release };
    }
    let reason = plan.refusal().map_or("unknown", PlanRefusal::name);
    tracing::warn!(
        part = plan.part_id,
        status = plan.status,
        reason,
        "the planner refused the throw"
    );
    Reply::Refused {
        orientation: plan.refusal() == Some(PlanRefusal::OrientationOutOfReach),
        band: PhiInterval::from_pairs(plan.reach_band().unwrap_or_default()),
    }
}

/// What the camera measured of a throw, if it did.
fn measurement(o: &ThrowOutcome) -> Option<Measurement> {
    let z = o.fitted_z()?;
    Some(Measurement::of(z, o.samples, o.residual_pos, o.residual_phi))
}
