//! Following a run on the bus and writing its record.

use crate::live::Live;
use crate::processes::Processes;
use crate::records::{log_result, record, write_summary};
use crate::Args;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{
    CellLanding, CellStatus, PlanRequest, PlanStatus, PlanTrajectory, ProcessState, ThrowOutcome,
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
    written: bool,
}

impl Part {
    fn rejected(&self) -> bool {
        self.plan.is_some_and(|p| p.status() != Some(PlanStatus::Planned))
    }

    /// Taken off the line unthrown: the arm never took it.
    pub fn unthrown(&self) -> bool {
        self.landing.is_some_and(|l| !l.was_thrown())
    }

    fn complete(&self) -> bool {
        self.rejected() || self.unthrown() || (self.outcome.is_some() && self.landing.is_some())
    }
}

struct Ports {
    status: Subscriber<CellStatus>,
    requests: Subscriber<PlanRequest>,
    plans: Subscriber<PlanTrajectory>,
    outcomes: Subscriber<ThrowOutcome>,
    landings: Subscriber<CellLanding>,
}

/// Runs the scenario; true when it completed and every process stopped cleanly.
pub fn run(args: &Args, config: &CellConfig, run_dir: &Path) -> Result<bool, String> {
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
    };
    let logs = run_dir.join("logs");
    write_cell_files(&cell, config, run_dir)?;
    let mut procs = Processes { list: Vec::new() };
    let mut view = Live::new(args.throws);
    let result = drive(args, &cell, &ports, &mut procs, run_dir, &mut view);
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
    let (records, completed) = result?;
    let summary = write_summary(args, run_dir, &logs, records, completed)?;
    if view.tty() {
        println!("{}", crate::progress::summary_table(&summary));
    }
    Ok(completed && unclean.is_empty())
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

/// Starts the processes and follows the scenario to its end: the records and whether it completed.
fn drive(
    args: &Args,
    cell: &str,
    ports: &Ports,
    procs: &mut Processes,
    run_dir: &Path,
    view: &mut Live,
) -> Result<(Vec<ThrowRecord>, bool), String> {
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
    let sched = [
        common("scheduler"),
        vec!["--goal".into()],
        goal,
        vec!["--throws".into(), args.throws.to_string()],
    ]
    .concat();
    procs.spawn("scheduler", &sched, &logs)?;
    // In lock-step the simulator keeps pace with the recorder, so the recording misses nothing.
    let recorder: Vec<String> = match args.record {
        true => vec!["--recorder".into()],
        false => vec![],
    };
    let sim = [
        common("sim"),
        realtime,
        recorder,
        vec![
            "--seed".into(),
            args.seed.to_string(),
            "--parts".into(),
            args.throws.to_string(),
        ],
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
        if let Some((name, status)) = procs.exited() {
            return Err(format!(
                "{name} exited while starting ({status}); see {}",
                logs.join(format!("{name}.out")).display()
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

    let mut parts: BTreeMap<u64, Part> = BTreeMap::new();
    let mut records = Vec::new();
    let mut outcomes_file = std::fs::File::create(run_dir.join("outcomes.jsonl")).map_err(|e| e.to_string())?;
    let deadline = Instant::now() + Duration::from_secs(60 + 30 * args.throws);
    let mut completed = false;
    loop {
        if let Some((name, status)) = procs.exited() {
            tracing::error!(process = name, %status, "a process exited during the run");
            break;
        }
        if throwcell_bus::stop_requested() {
            tracing::warn!("stopped by the operator");
            break;
        }
        if Instant::now() > deadline {
            tracing::error!("the scenario did not complete in time");
            break;
        }
        match drain(ports, &mut parts) {
            Ok(()) => {}
            Err(throwcell_bus::BusError::StopRequested) => {
                tracing::warn!("stopped by the operator");
                break;
            }
            Err(e) => return Err(e.to_string()),
        }
        for (id, p) in parts.iter_mut().filter(|(_, p)| p.complete() && !p.written) {
            p.written = true;
            let record = record(*id, p);
            log_result(&record);
            view.throw(&record);
            let line = serde_json::to_string(&record).map_err(|e| e.to_string())?;
            writeln!(outcomes_file, "{line}").map_err(|e| e.to_string())?;
            records.push(record);
        }
        view.tick();
        if records.len() as u64 >= args.throws {
            completed = true;
            tracing::info!(throws = records.len(), "scenario complete");
            break;
        }
    }
    Ok((records, completed))
}

fn drain(ports: &Ports, parts: &mut BTreeMap<u64, Part>) -> Result<(), throwcell_bus::BusError> {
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
    while ports.status.try_recv()?.is_some() {}
    Ok(())
}
