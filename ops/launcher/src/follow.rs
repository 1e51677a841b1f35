//! Following a run on the bus and writing its record.

use crate::live::Live;
use crate::processes::Processes;
use crate::records::{log_result, record, write_summary};
use crate::supervise::{Supervisor, Verdict};
use crate::Args;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{
    CellLanding, CellStatus, ConveyorPart, PlanRequest, PlanStatus, PlanTrajectory, ProcessState, ThrowOutcome,
    ThrowStarted,
};
use throwcell_bus::{Bus, Subscriber};
use throwcell_config::CellConfig;
use throwcell_rundir::recording::recording_path;
use throwcell_rundir::summary::ThrowRecord;

const PROCESSES: [&str; 5] = ["sim", "servo", "vision", "planner", "scheduler"];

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

struct Ports {
    status: Subscriber<CellStatus>,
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

/// Removes what the cells of launchers that died left on the host (each cell is named after its
/// launcher's pid), and logs each; a cell whose launcher or any node lives is not touched.
fn remove_dead_cells() {
    let alive = |pid: u32| {
        let pid = nix::unistd::Pid::from_raw(i32::try_from(pid).unwrap_or(i32::MAX));
        // Signal 0 only asks whether the process exists (EPERM: it does, someone else's).
        !matches!(nix::sys::signal::kill(pid, None), Err(nix::errno::Errno::ESRCH))
    };
    match throwcell_bus::dead_cells(alive) {
        Ok(cells) => {
            for cell in cells {
                match throwcell_bus::remove_cell_files(&cell) {
                    Ok(files) => tracing::info!(cell, files, "removed a dead cell's leftovers"),
                    Err(e) => tracing::warn!(cell, error = %e, "could not remove a dead cell's leftovers"),
                }
            }
        }
        Err(e) => tracing::warn!(error = %e, "could not look for dead cells' leftovers"),
    }
}

/// Runs the scenario.
pub fn run(args: &Args, config: &CellConfig, run_dir: &Path) -> Result<Ended, String> {
    remove_dead_cells();
    let base: String = config.bus.cell.chars().take(14).collect();
    let cell = format!("{base}-{}", std::process::id());
    let bus = Bus::open(&cell, "launch").map_err(|e| e.to_string())?;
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
    let logs = run_dir.join("logs");
    write_cell_files(&cell, config, run_dir)?;
    let mut procs = Processes { list: Vec::new() };
    let mut view = Live::new(match args.scenario.as_str() {
        "learn" => args.trials,
        "sort" | "assemble" => args.parts,
        _ => args.throws,
    });
    let judge = match sorting(args) {
        true => Some(crate::sorting::Judge::new(config, assembling(args))?),
        false => None,
    };
    let result = drive(
        args,
        config,
        &cell,
        &ports,
        &mut procs,
        run_dir,
        &mut view,
        judge.as_ref(),
    );
    // The recorder stops last, so that it sees everything the others sent.
    let mut unclean = procs.stop_where(Duration::from_secs(5), |name| name != RECORDER);
    unclean.extend(procs.stop(Duration::from_secs(5)));
    for u in &unclean {
        tracing::warn!(process = %u, "did not stop cleanly");
    }
    drop(ports);
    drop(bus);
    match throwcell_bus::remove_cell_files(&cell) {
        Ok(n) if n > 0 => tracing::info!(files = n, "removed leftover shared memory"),
        Ok(_) => {}
        Err(e) => tracing::warn!(error = %e, "could not check for leftover shared memory"),
    }
    view.finish();
    let (followed, end) = result?;
    let summary = write_summary(args, config, run_dir, &logs, followed, end == End::Completed)?;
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

/// Whether the run is the learn scenario.
pub fn learning(args: &Args) -> bool {
    args.scenario == "learn"
}

/// Whether the run puts parts into a layout's nests: the sort scenario or the assemble one.
pub fn sorting(args: &Args) -> bool {
    args.scenario == "sort" || assembling(args)
}

/// Whether the run is the assemble scenario.
pub fn assembling(args: &Args) -> bool {
    args.scenario == "assemble"
}

/// The flag that gives the scheduler and the simulator the run's layout.
fn layout_flag(args: &Args) -> String {
    match assembling(args) {
        true => "--assemble".into(),
        false => "--sort".into(),
    }
}

/// What a sort or assembly learned, in the run directory: a restarted scheduler reads it back.
const LEARNED_FILE: &str = "learned.json";

/// The sort scenario's journal in the run directory.
pub fn journal_path(run_dir: &Path) -> std::path::PathBuf {
    run_dir.join("journal.jsonl")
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

/// The recorder's process name.
const RECORDER: &str = "record";

/// `cell` (the bus name, for the tools that listen in) and `cell.toml` (the configuration the
/// run used, for the report).
fn write_cell_files(cell: &str, config: &CellConfig, run_dir: &Path) -> Result<(), String> {
    std::fs::write(run_dir.join(throwcell_rundir::CELL_FILE), format!("{cell}\n"))
        .map_err(|e| format!("cannot write the cell file: {e}"))?;
    let text = toml::to_string(config).map_err(|e| format!("cannot write cell.toml: {e}"))?;
    std::fs::write(run_dir.join("cell.toml"), text).map_err(|e| format!("cannot write cell.toml: {e}"))
}

/// What following a run gave.
pub struct Followed {
    pub records: Vec<ThrowRecord>,
    /// The last landing's cell time, s.
    pub end_s: f64,
    pub faults: Vec<throwcell_rundir::summary::Fault>,
}

/// Starts the processes and follows the scenario to its end, restarting the processes that die.
#[allow(clippy::too_many_arguments)]
fn drive(
    args: &Args,
    config: &CellConfig,
    cell: &str,
    ports: &Ports,
    procs: &mut Processes,
    run_dir: &Path,
    view: &mut Live,
    judge: Option<&crate::sorting::Judge>,
) -> Result<(Followed, End), String> {
    let logs = run_dir.join("logs");
    let common = |name: &str| {
        let mut a = vec![
            "--cell".to_string(),
            cell.to_string(),
            "--log".into(),
            logs.join(format!("{name}.jsonl")).display().to_string(),
        ];
        if let Some(c) = &args.config {
            a.push("--config".into());
            a.push(
                std::path::absolute(c)
                    .unwrap_or_else(|_| c.clone())
                    .display()
                    .to_string(),
            );
        }
        a
    };
    let mut expected: Vec<&str> = PROCESSES.to_vec();
    if args.record {
        // First, so that it is listening before anyone sends. It joins the cell by name and
        // needs no configuration.
        let out = recording_path(run_dir).display().to_string();
        let log = logs.join(format!("{RECORDER}.jsonl")).display().to_string();
        let recorder = ["--cell", cell, "--log", &log, "--out", &out].map(String::from);
        procs.spawn(RECORDER, &recorder, &logs)?;
        expected.push(RECORDER);
    }
    let goal: Vec<String> = args.goal.iter().map(|g| g.to_string()).collect();
    let realtime: Vec<String> = if args.realtime {
        vec!["--realtime".into()]
    } else {
        vec![]
    };
    procs.spawn(
        "planner",
        &[vec!["serve".to_string()], common("planner")].concat(),
        &logs,
    )?;
    procs.spawn("vision", &common("vision"), &logs)?;
    procs.spawn("servo", &[common("servo"), realtime.clone()].concat(), &logs)?;
    let schedule: Vec<String> = if learning(args) {
        let mut a = vec!["--learn".into(), "--trials".into(), args.trials.to_string()];
        if let Some(s) = &args.strategy {
            a.extend(["--strategy".into(), s.clone()]);
        }
        if let Some(f) = &args.state {
            let f = std::path::absolute(f).unwrap_or_else(|_| f.clone());
            a.extend(["--state".into(), f.display().to_string()]);
        }
        a
    } else if sorting(args) {
        let dir = absolute(run_dir);
        vec![
            layout_flag(args),
            "--parts".into(),
            args.parts.to_string(),
            "--journal".into(),
            journal_path(&dir).display().to_string(),
            "--state".into(),
            dir.join(LEARNED_FILE).display().to_string(),
        ]
    } else {
        vec!["--throws".into(), args.throws.to_string()]
    };
    let goal = match goal.is_empty() {
        true => vec![],
        false => [vec!["--goal".to_string()], goal].concat(),
    };
    let sched = [common("scheduler"), goal, schedule].concat();
    procs.spawn("scheduler", &sched, &logs)?;
    // In lock-step the simulator keeps pace with the recorder, so the recording misses nothing.
    let recorder: Vec<String> = match args.record {
        true => vec!["--recorder".into()],
        false => vec![],
    };
    let pallets: Vec<String> = match sorting(args) {
        true => vec![layout_flag(args)],
        false => vec![],
    };
    let sim = [
        common("sim"),
        realtime,
        recorder,
        pallets,
        vec![
            "--seed".into(),
            args.seed.to_string(),
            "--parts".into(),
            part_count(args).to_string(),
        ],
        match args.resume.is_some() {
            true => vec![
                "--resume-from".into(),
                journal_path(&absolute(run_dir)).display().to_string(),
            ],
            false => vec![],
        },
    ]
    .concat();
    procs.spawn("sim", &sim, &logs)?;
    let pids: BTreeMap<&str, u32> = procs.list.iter().map(|p| (p.name, p.child.id())).collect();
    std::fs::write(
        run_dir.join("pids.json"),
        serde_json::to_string_pretty(&pids).unwrap_or_default(),
    )
    .map_err(|e| format!("cannot write pids.json: {e}"))?;

    // Every process announces itself ready on cell/status.
    let mut ready = BTreeSet::new();
    let started = Instant::now();
    while ready.len() < expected.len() {
        if let Some((p, status)) = procs.take_exited() {
            return Err(format!(
                "{} exited while starting ({status}); see {}",
                p.name,
                logs.join(format!("{}.out", p.name)).display()
            ));
        }
        if throwcell_bus::stop_requested() {
            return Err("stopped before the cell was ready".into());
        }
        if started.elapsed() > Duration::from_secs(60) {
            let missing: Vec<&str> = expected.iter().copied().filter(|p| !ready.contains(p)).collect();
            return Err(format!("not ready after 60 s: {}", missing.join(", ")));
        }
        match ports.status.recv_timeout(Duration::from_millis(50)) {
            Ok(Some(s)) if s.state() == Some(ProcessState::Ready) => {
                if let Some(name) = s.process_name().and_then(|n| expected.iter().find(|p| **p == n)) {
                    ready.insert(*name);
                }
            }
            Ok(_) => {}
            Err(e) => return Err(e.to_string()),
        }
    }
    tracing::info!(ms = started.elapsed().as_millis() as u64, "every process ready");
    let chaos = match args.chaos.as_deref() {
        Some(_) => crate::supervise::kill_each_once(args.seed),
        None => Default::default(),
    };
    let mut supervisor = Supervisor::new(config.supervise.clone(), cell, chaos);
    let mut now_ready = Vec::new();

    let mut parts: BTreeMap<u64, Part> = BTreeMap::new();
    // A resumed run goes on with the records of the parts that came to an end before.
    let mut records = match args.resume {
        Some(_) => throwcell_rundir::summary::read_outcomes(run_dir).map_err(|e| e.to_string())?,
        None => Vec::new(),
    };
    for r in &records {
        parts.entry(r.part).or_default().written = true;
    }
    if args.resume.is_some() {
        for p in under_way_at_stop(config, &journal_path(run_dir))? {
            parts.entry(p).or_default().under_way_at_stop = true;
        }
    }
    let mut scheduler_done = false;
    let mut outcomes_file = std::fs::File::options()
        .create(true)
        .append(true)
        .open(run_dir.join("outcomes.jsonl"))
        .map_err(|e| e.to_string())?;
    if args.resume.is_none() {
        outcomes_file.set_len(0).map_err(|e| e.to_string())?;
    }
    let deadline = Instant::now() + Duration::from_secs(60 + 30 * part_count(args));
    let z_d = goal_rad(args);
    let learn = learning(args);
    let sort = sorting(args);
    let mut trials = 0;
    let mut end = End::Incomplete;
    'follow: loop {
        supervisor.chaos(procs);
        while let Some((p, status)) = procs.take_exited() {
            if let Verdict::Stop(why) = supervisor.died(p, status) {
                tracing::error!(%why, "the cell stops");
                break 'follow;
            }
        }
        if throwcell_bus::stop_requested() {
            tracing::warn!("stopped by the operator");
            break;
        }
        if Instant::now() > deadline {
            tracing::error!("the scenario did not complete in time");
            break;
        }
        match drain(ports, &mut parts, &mut scheduler_done, &mut now_ready) {
            Ok(()) => {}
            Err(throwcell_bus::BusError::StopRequested) => {
                tracing::warn!("stopped by the operator");
                break;
            }
            Err(e) => return Err(e.to_string()),
        }
        for name in now_ready.drain(..) {
            supervisor.ready(&name);
        }
        // A throw started and not measured is lost to a vision that died: everything the dead
        // vision sent is in by now.
        let lost = || {
            (parts.iter())
                .filter(|(_, p)| p.started.is_some() && p.outcome.is_none())
                .map(|(id, _)| *id)
                .collect()
        };
        supervisor.restart_due(procs, &logs, lost)?;
        // A learn run's parts that were no trial pass unthrown: they have no record.
        for (id, p) in parts
            .iter_mut()
            .filter(|(_, p)| p.complete() && !p.written && !(learn && p.goal.is_none()))
        {
            p.written = true;
            // A sort's errors are against the nest's goal, which the scheduler journalled.
            let journal = judge.map(|_| crate::sorting::read_journal(&journal_path(run_dir)));
            let goal = match &journal {
                Some(events) => crate::sorting::planned_goal(events, *id),
                None => learn.then_some(z_d),
            };
            let mut record = record(*id, p, goal);
            if let (Some(j), Some(events)) = (judge, &journal) {
                j.judge(&mut record, p.landing.as_ref(), events);
            }
            if learn {
                trials += 1;
                record.trial = Some(trials);
                if let Some(why) = out_of_reach(p, &z_d) {
                    end = End::OutOfReach(why);
                }
            }
            log_result(&record);
            view.throw(&record);
            let line = serde_json::to_string(&record).map_err(|e| e.to_string())?;
            writeln!(outcomes_file, "{line}").map_err(|e| e.to_string())?;
            records.push(record);
        }
        view.tick();
        if matches!(end, End::OutOfReach(_)) {
            break;
        }
        let finished = match (learn, sort) {
            // Every trial the scheduler started has its record.
            (true, _) => scheduler_done && parts.values().all(|p| p.goal.is_none() || p.written),
            // Every part the conveyor brought has its end.
            (_, true) => scheduler_done && records.len() as u64 >= args.parts,
            _ => records.len() as u64 >= args.throws,
        };
        if finished {
            end = End::Completed;
            tracing::info!(throws = records.len(), "scenario complete");
            break;
        }
    }
    let end_s = parts
        .values()
        .filter_map(|p| p.landing.map(|l| l.header.time_ns as f64 * 1e-9))
        .fold(0.0, f64::max);
    if supervisor.kills_left() > 0 {
        tracing::warn!(left = supervisor.kills_left(), "chaos: the run ended before every kill");
    }
    let followed = Followed {
        records,
        end_s,
        faults: supervisor.faults(),
    };
    Ok((followed, end))
}

/// `path` made absolute, as the processes take it.
fn absolute(path: &Path) -> std::path::PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// The parts the simulator brings: in a learn run a part that comes while a trial is still
/// out passes unthrown, so in real time it brings three per trial.
pub fn part_count(args: &Args) -> u64 {
    match (args.scenario.as_str(), args.realtime) {
        ("learn", true) => 3 * args.trials,
        ("learn", false) => args.trials,
        ("sort" | "assemble", _) => args.parts,
        _ => args.throws,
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
    ready: &mut Vec<String>,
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
        if s.state() == Some(ProcessState::Done) && s.process_name() == Some("scheduler") {
            *scheduler_done = true;
        }
        if s.state() == Some(ProcessState::Ready) {
            ready.extend(s.process_name().map(str::to_owned));
        }
    }
    Ok(())
}
