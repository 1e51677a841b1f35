//! Following a run on the bus and writing its record: the run's steps (start, wait until
//! ready, follow to the end, stop, summarise) and what is known of each part.

use crate::live::Live;
use crate::options::{Chaos, Scenario};
use crate::processes::{absolute, part_count, Process, Processes, Run};
use crate::records::{log_result, record, write_summary};
use crate::sorting::Judge;
use crate::supervise::{Supervisor, Verdict};
use crate::Args;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{
    CellLanding, CellStatus, ConveyorPart, PlanRequest, PlanStatus, PlanTrajectory, ProcessState, ThrowOutcome,
    ThrowStarted,
};
use throwcell_bus::{Bus, Subscriber};
use throwcell_config::CellConfig;
use throwcell_rundir::summary::{Fault, ThrowRecord};
use throwcell_rundir::RunDir;

/// What is known of one part.
#[derive(Default)]
pub struct Part {
    pub goal: Option<[f64; 4]>,
    pub plan: Option<PlanTrajectory>,
    pub outcome: Option<ThrowOutcome>,
    pub landing: Option<CellLanding>,
    /// Its arrival at the pick position, and when it came onto the conveyor, cell time ns.
    pub arrived_ns: Option<u64>,
    pub on_conveyor_ns: Option<u64>,
    /// How it lay on the arm (its kind's presentation index).
    pub presentation: u32,
    pub started: Option<ThrowStarted>,
    /// Under way when the whole cell stopped (a resumed run): taken off the line.
    pub under_way_at_stop: bool,
    written: bool,
}

impl Part {
    /// Taken off the line unthrown: the arm never took it.
    pub fn unthrown(&self) -> bool {
        self.landing.is_some_and(|l| !l.was_thrown())
    }

    /// The simulator reports every part's end: off the line unthrown (recirculated or
    /// rejected), or landed, and a thrown part also needs the camera's outcome. (A refused plan
    /// alone does not end a part: a learn run may plan it again.)
    fn complete(&self) -> bool {
        self.unthrown() || (self.outcome.is_some() && self.landing.is_some())
    }
}

pub struct Ports {
    pub status: Subscriber<CellStatus>,
    requests: Subscriber<PlanRequest>,
    plans: Subscriber<PlanTrajectory>,
    outcomes: Subscriber<ThrowOutcome>,
    landings: Subscriber<CellLanding>,
    arrivals: Subscriber<ConveyorPart>,
    starts: Subscriber<ThrowStarted>,
}

/// How a run ended.
pub enum Ended {
    /// The scenario completed and every process stopped cleanly.
    Completed,
    Failed,
    /// The learn scenario's goal cannot be planned; why, with the reachable band.
    OutOfReach(String),
}

/// Runs the scenario.
pub fn run(args: &Args, config: &CellConfig, run_dir: &RunDir) -> Result<Ended, String> {
    crate::start::remove_dead_cells();
    let base: String = config.bus.cell.chars().take(14).collect();
    let cell = format!("{base}-{}", std::process::id());
    let bus = Bus::open(&cell, crate::processes::LAUNCHER).map_err(|e| e.to_string())?;
    let w = config.bus.wait;
    let ports = Ports {
        status: bus.subscriber(w).map_err(|e| e.to_string())?,
        requests: bus.subscriber(w).map_err(|e| e.to_string())?,
        plans: bus.subscriber(w).map_err(|e| e.to_string())?,
        outcomes: bus.subscriber(w).map_err(|e| e.to_string())?,
        landings: bus.subscriber(w).map_err(|e| e.to_string())?,
        arrivals: bus.subscriber(w).map_err(|e| e.to_string())?,
        starts: bus.subscriber(w).map_err(|e| e.to_string())?,
    };
    crate::start::write_cell_files(&cell, config, run_dir)?;
    let mut procs = Processes::new(Run {
        args: args.clone(),
        cell: cell.clone(),
        dir: run_dir.absolute(),
        config: args.config.as_deref().map(absolute),
    });
    let viewer = match args.foxglove {
        Some(addr) => Some(crate::viewer::start(&procs.run, addr, args.foxglove_wait)?),
        None => None,
    };
    let mut view = Live::new(match args.scenario {
        Scenario::Learn => args.trials,
        Scenario::Sort | Scenario::Assemble => args.parts,
        Scenario::Throw => args.throws,
    });
    let result = drive(args, config, &ports, &mut procs, &mut view);
    // The recorder stops last, so that it sees everything the others sent.
    let mut unclean = procs.stop_where(Duration::from_secs(5), |p| p != Process::Recorder);
    unclean.extend(procs.stop(Duration::from_secs(5)));
    for u in &unclean {
        tracing::warn!(process = %u, "did not stop cleanly");
    }
    drop(viewer);
    drop(ports);
    drop(bus);
    match throwcell_bus::remove_cell_files(&cell) {
        Ok(n) if n > 0 => tracing::info!(files = n, "removed leftover shared memory"),
        Ok(_) => {}
        Err(e) => tracing::warn!(error = %e, "could not check for leftover shared memory"),
    }
    view.finish();
    let (followed, end) = result?;
    let summary = write_summary(args, config, run_dir, followed, end == End::Completed)?;
    if view.tty() {
        println!("{}", crate::progress::summary_table(&summary));
    }
    Ok(match end {
        End::OutOfReach(why) => Ended::OutOfReach(why),
        // A learn run succeeds when the truth says it converged.
        End::Completed if unclean.is_empty() && summary.learn.as_ref().is_none_or(|l| l.converged_at.is_some()) => {
            Ended::Completed
        }
        _ => Ended::Failed,
    })
}

/// The parts the sort journalled at `journal` had under way when it stopped: the resumed
/// simulator takes them off the line.
fn under_way_at_stop(config: &CellConfig, journal: &Path) -> Result<Vec<u64>, String> {
    let text = std::fs::read_to_string(journal).map_err(|e| format!("cannot read {}: {e}", journal.display()))?;
    let events = throwcell_schedule::parse_journal(&text).map_err(|e| format!("{}: {e}", journal.display()))?;
    let layout = config.layout().map_err(|e| e.to_string())?;
    let run = throwcell_schedule::SortRun::replay(layout, config.sort.settings(), &events)
        .map_err(|e| format!("{}: {e}", journal.display()))?;
    Ok(run.under_way())
}

/// How the scenario's follow ended.
#[derive(Debug, PartialEq)]
enum End {
    Completed,
    Incomplete,
    OutOfReach(String),
}

/// What following a run gave.
pub struct Followed {
    pub records: Vec<ThrowRecord>,
    /// The last landing's cell time, s.
    pub end_s: f64,
    /// Wall time from every process ready to the end of the follow, s.
    pub wall_s: f64,
    pub faults: Vec<Fault>,
}

/// Starts the processes, waits until they are ready and follows the scenario to its end,
/// restarting the processes that die.
fn drive(
    args: &Args,
    config: &CellConfig,
    ports: &Ports,
    procs: &mut Processes,
    view: &mut Live,
) -> Result<(Followed, End), String> {
    // A resumed run's parts under way at its stop are read from the journal before the
    // resumed scheduler writes their ends to it.
    let mut follow = Follow::new(args, config, procs.run.dir.clone(), view)?;
    let expected = crate::start::start_all(procs)?;
    crate::start::wait_ready(ports, procs, &expected)?;
    follow.began = Instant::now();
    let chaos = match args.chaos {
        Some(Chaos::KillEachOnce) => crate::supervise::kill_each_once(args.seed, part_count(args)),
        None => Default::default(),
    };
    let mut supervisor = Supervisor::new(config.supervise.clone(), &procs.run.cell, chaos);
    let end = follow.follow(ports, procs, &mut supervisor)?;
    if supervisor.kills_left() > 0 {
        tracing::warn!(left = supervisor.kills_left(), "chaos: the run ended before every kill");
    }
    Ok((follow.followed(supervisor.faults()), end))
}

/// Following the scenario: what is known of each part, and the records written.
struct Follow<'a> {
    args: &'a Args,
    run: RunDir,
    view: &'a mut Live,
    judge: Option<Judge>,
    parts: BTreeMap<u64, Part>,
    records: Vec<ThrowRecord>,
    outcomes: std::fs::File,
    scheduler_done: bool,
    /// The learn scenario's trials recorded, and its goal.
    trials: u32,
    z_d: [f64; 4],
    /// When the follow began, every process ready.
    began: Instant,
}

impl<'a> Follow<'a> {
    /// A follow from the start, or of a resumed run from the records of the parts that came
    /// to an end before.
    fn new(args: &'a Args, config: &CellConfig, run: RunDir, view: &'a mut Live) -> Result<Follow<'a>, String> {
        let judge = match args.scenario.sorting() {
            true => Some(Judge::new(config, args.scenario.assembling())?),
            false => None,
        };
        let mut parts: BTreeMap<u64, Part> = BTreeMap::new();
        let records = match args.resume {
            Some(_) => throwcell_rundir::summary::read_outcomes(&run).map_err(|e| e.to_string())?,
            None => Vec::new(),
        };
        for r in &records {
            parts.entry(r.part).or_default().written = true;
        }
        if args.resume.is_some() {
            for p in under_way_at_stop(config, &run.journal())? {
                parts.entry(p).or_default().under_way_at_stop = true;
            }
        }
        let outcomes = std::fs::File::options()
            .create(true)
            .append(true)
            .open(run.outcomes())
            .map_err(|e| e.to_string())?;
        if args.resume.is_none() {
            outcomes.set_len(0).map_err(|e| e.to_string())?;
        }
        Ok(Follow {
            args,
            run,
            view,
            judge,
            parts,
            records,
            outcomes,
            scheduler_done: false,
            trials: 0,
            z_d: goal_rad(args),
            began: Instant::now(),
        })
    }

    /// Follows the run to its end: the processes that die are restarted, each part that ends
    /// is recorded.
    fn follow(&mut self, ports: &Ports, procs: &mut Processes, supervisor: &mut Supervisor) -> Result<End, String> {
        let deadline = Instant::now() + Duration::from_secs(60 + 30 * part_count(self.args));
        let mut now_ready = Vec::new();
        loop {
            let throws = self.parts.values().filter(|p| p.started.is_some()).count() as u64;
            supervisor.chaos(procs, throws);
            while let Some((p, status)) = procs.take_exited() {
                if let Verdict::Stop(why) = supervisor.died(p, status) {
                    tracing::error!(%why, "the cell stops");
                    return Ok(End::Incomplete);
                }
            }
            if throwcell_bus::stop_requested() {
                tracing::warn!("stopped by the operator");
                return Ok(End::Incomplete);
            }
            if Instant::now() > deadline {
                tracing::error!("the scenario did not complete in time");
                return Ok(End::Incomplete);
            }
            match drain(ports, &mut self.parts, &mut self.scheduler_done, &mut now_ready) {
                Ok(()) => {}
                Err(throwcell_bus::BusError::StopRequested) => {
                    tracing::warn!("stopped by the operator");
                    return Ok(End::Incomplete);
                }
                Err(e) => return Err(e.to_string()),
            }
            for p in now_ready.drain(..) {
                supervisor.ready(p);
            }
            // A throw started and not measured is lost to a vision that died: everything the
            // dead vision sent is in by now.
            let parts = &self.parts;
            let lost = || {
                (parts.iter())
                    .filter(|(_, p)| p.started.is_some() && p.outcome.is_none())
                    .map(|(id, _)| *id)
                    .collect()
            };
            supervisor.restart_due(procs, lost)?;
            if let Some(why) = self.record_ended()? {
                return Ok(End::OutOfReach(why));
            }
            self.view.tick();
            if self.finished() {
                tracing::info!(throws = self.records.len(), "scenario complete");
                return Ok(End::Completed);
            }
        }
    }

    /// Records each part that came to its end (`outcomes.jsonl`, the log, the live view);
    /// why the learn scenario's goal is out of reach, when a record says so.
    fn record_ended(&mut self) -> Result<Option<String>, String> {
        let learn = self.args.scenario.learning();
        let mut out_of_reach_why = None;
        for (id, p) in
            (self.parts.iter_mut()).filter(|(_, p)| p.complete() && !p.written && !(learn && p.goal.is_none()))
        {
            p.written = true;
            // A sort's errors are against the nest's goal, which the scheduler journalled.
            let journal = self
                .judge
                .as_ref()
                .map(|_| crate::sorting::read_journal(&self.run.journal()));
            let goal = match &journal {
                Some(events) => crate::sorting::planned_goal(events, *id),
                None => learn.then_some(self.z_d),
            };
            let mut record = record(*id, p, goal);
            if let (Some(j), Some(events)) = (&self.judge, &journal) {
                j.judge(&mut record, p.landing.as_ref(), events);
            }
            if learn {
                self.trials += 1;
                record.trial = Some(self.trials);
                if let Some(why) = out_of_reach(p, &self.z_d) {
                    out_of_reach_why = Some(why);
                }
            }
            log_result(&record);
            self.view.throw(&record);
            let line = serde_json::to_string(&record).map_err(|e| e.to_string())?;
            writeln!(self.outcomes, "{line}").map_err(|e| e.to_string())?;
            self.records.push(record);
        }
        Ok(out_of_reach_why)
    }

    /// Whether the scenario is complete.
    fn finished(&self) -> bool {
        let args = self.args;
        let recorded = self.records.len() as u64;
        match args.scenario {
            // Every trial the scheduler started has its record.
            Scenario::Learn => self.scheduler_done && self.parts.values().all(|p| p.goal.is_none() || p.written),
            // Every part the conveyor brought has its end.
            Scenario::Sort | Scenario::Assemble => self.scheduler_done && recorded >= args.parts,
            Scenario::Throw => recorded >= args.throws,
        }
    }

    /// What the follow gave, with the run's `faults`.
    fn followed(self, faults: Vec<Fault>) -> Followed {
        let end_s = (self.parts.values())
            .filter_map(|p| p.landing.map(|l| l.header.time_ns as f64 * 1e-9))
            .fold(0.0, f64::max);
        Followed {
            records: self.records,
            end_s,
            wall_s: self.began.elapsed().as_secs_f64(),
            faults,
        }
    }
}

/// The goal as the processes take it: x m, y m, φ rad, ẏ m/s (zero without one).
fn goal_rad(args: &Args) -> [f64; 4] {
    match args.goal[..] {
        [x, y, phi, y_dot] => [x, y, phi.to_radians(), y_dot],
        _ => [0.0; 4],
    }
}

/// Why the learn scenario's goal is out of reach, when this part's plan for the goal itself
/// was refused.
fn out_of_reach(p: &Part, z_d: &[f64; 4]) -> Option<String> {
    let plan = p.plan.filter(|pl| pl.status() != Some(PlanStatus::Planned))?;
    if p.goal != Some(*z_d) {
        return None;
    }
    let reason = plan
        .refusal()
        .map_or("unknown", throwcell_bus::topics::PlanRefusal::name);
    let band = throwcell_model::PhiInterval::from_pairs(plan.reach_band().unwrap_or_default());
    Some(match band.is_empty() {
        true => format!("the goal is out of reach ({reason})"),
        false => format!(
            "the goal is out of reach ({reason}); its landing point is reached with φ {}",
            throwcell_model::orientation::describe(&band)
        ),
    })
}

/// Reads what came; `ready` gets the processes that announced themselves ready.
fn drain(
    ports: &Ports,
    parts: &mut BTreeMap<u64, Part>,
    scheduler_done: &mut bool,
    ready: &mut Vec<Process>,
) -> Result<(), throwcell_bus::BusError> {
    if let Some(o) = ports.outcomes.recv_timeout(Duration::from_millis(10))? {
        parts.entry(o.header.throw_id).or_default().outcome = Some(o);
    }
    while let Some(o) = ports.outcomes.try_recv()? {
        parts.entry(o.header.throw_id).or_default().outcome = Some(o);
    }
    while let Some(r) = ports.requests.try_recv()? {
        parts.entry(r.part_id).or_default().goal = Some(r.goal);
    }
    while let Some(p) = ports.plans.try_recv()? {
        parts.entry(p.part_id).or_default().plan = Some(p);
    }
    while let Some(l) = ports.landings.try_recv()? {
        parts.entry(l.part_id).or_default().landing = Some(l);
    }
    while let Some(a) = ports.arrivals.try_recv()? {
        let p = parts.entry(a.part_id).or_default();
        p.arrived_ns = Some(a.header.time_ns);
        p.on_conveyor_ns = Some(a.on_conveyor_ns);
        p.presentation = a.presentation;
    }
    while let Some(t) = ports.starts.try_recv()? {
        parts.entry(t.part_id).or_default().started = Some(t);
    }
    while let Some(s) = ports.status.try_recv()? {
        let process = s.process_name().and_then(Process::named);
        if s.state() == Some(ProcessState::Done) && process == Some(Process::Scheduler) {
            *scheduler_done = true;
        }
        if s.state() == Some(ProcessState::Ready) {
            ready.extend(process);
        }
    }
    Ok(())
}
