//! Following a run on the bus and writing its record.

use crate::processes::Processes;
use crate::Args;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{
    CellLanding, CellStatus, PlanRequest, PlanStatus, PlanTrajectory, ProcessState, ThrowOutcome, ThrowStatus,
};
use throwcell_bus::{Bus, Subscriber};
use throwcell_config::CellConfig;
use throwcell_ops::summary::{Parts, PlannedRelease, PlannerMs, ServoStats, Summary, ThrowRecord};

const PROCESSES: [&str; 5] = ["sim", "servo", "vision", "planner", "scheduler"];

/// What is known of one part.
#[derive(Default)]
struct Part {
    goal: Option<[f64; 4]>,
    plan: Option<PlanTrajectory>,
    outcome: Option<ThrowOutcome>,
    landing: Option<CellLanding>,
    written: bool,
}

impl Part {
    fn rejected(&self) -> bool {
        self.plan.is_some_and(|p| p.status() != Some(PlanStatus::Planned))
    }

    /// Taken off the line unthrown: the arm never took it.
    fn unthrown(&self) -> bool {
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
    if view.tty {
        println!("{}", throwcell_ops::progress::summary_table(&summary));
    }
    Ok(completed && unclean.is_empty())
}

/// The recorder's process name.
const RECORDER: &str = "record";

/// `cell` (the bus name, for the tools that listen in) and `cell.toml` (the configuration the
/// run used, for the report).
fn write_cell_files(cell: &str, config: &CellConfig, run_dir: &Path) -> Result<(), String> {
    std::fs::write(run_dir.join(throwcell_ops::rundir::CELL_FILE), format!("{cell}\n"))
        .map_err(|e| format!("cannot write the cell file: {e}"))?;
    let text = toml::to_string(config).map_err(|e| format!("cannot write cell.toml: {e}"))?;
    std::fs::write(run_dir.join("cell.toml"), text).map_err(|e| format!("cannot write cell.toml: {e}"))
}

/// The operator's view: on a terminal one status line, rewritten as the run goes on, below the
/// lines of the throws; elsewhere the throws' lines alone.
struct Live {
    tty: bool,
    progress: throwcell_ops::progress::Progress,
    started: Instant,
    drawn: Option<Instant>,
}

impl Live {
    fn new(total: u64) -> Live {
        use std::io::IsTerminal;
        Live {
            tty: std::io::stdout().is_terminal(),
            progress: throwcell_ops::progress::Progress::new(total),
            started: Instant::now(),
            drawn: None,
        }
    }

    /// A throw finished.
    fn throw(&mut self, r: &ThrowRecord) {
        self.progress.add(r);
        match self.tty {
            true => {
                print!("\r\x1b[2K{}\n", describe(r));
                self.draw();
            }
            false => println!("{}", describe(r)),
        }
    }

    /// Redraws the status line (at most every 250 ms unless a throw finished).
    fn tick(&mut self) {
        if self.tty && self.drawn.is_none_or(|d| d.elapsed() > Duration::from_millis(250)) {
            self.draw();
        }
    }

    fn draw(&mut self) {
        print!("\r\x1b[2K{}", self.progress.line(self.started.elapsed().as_secs_f64()));
        let _ = std::io::stdout().flush();
        self.drawn = Some(Instant::now());
    }

    /// Leaves the status line as it was last.
    fn finish(&mut self) {
        if self.tty && self.drawn.is_some() {
            self.draw();
            println!();
        }
    }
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
        // First, so that it is listening before anyone sends.
        let out = run_dir.join("recording").display().to_string();
        procs.spawn(RECORDER, &[common(RECORDER), vec!["--out".into(), out]].concat(), &logs)?;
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
    let sim = [
        common("sim"),
        realtime,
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

fn record(id: u64, p: &Part) -> ThrowRecord {
    let goal = p.goal.unwrap_or([f64::NAN; 4]);
    let planned = p
        .plan
        .filter(|pl| pl.status() == Some(PlanStatus::Planned))
        .map(|pl| PlannedRelease {
            theta: pl.release[0],
            theta_dot: pl.release[1],
            radius: pl.release[2],
            flight_time: pl.release[3],
        });
    let measured = p
        .outcome
        .filter(|o| o.status() == Some(ThrowStatus::Fitted))
        .map(|o| o.z);
    let truth = p.landing.and_then(|l| l.truth());
    let mut r = ThrowRecord::new(id, goal, goal, planned, measured, truth);
    r.thrown = !p.unthrown();
    if let Some(l) = p.landing {
        r.caught = l.is_caught();
        r.nest = l.is_caught().then_some(l.nest);
    }
    r.samples = p.outcome.map_or(0, |o| o.samples);
    r.frames_received = p.outcome.map_or(0, |o| o.frames_received);
    r.frames_published = p.landing.map_or(0, |l| l.frames_published);
    r
}

fn log_result(r: &ThrowRecord) {
    let m = r.measured_error;
    let t = r.true_error;
    tracing::info!(
        event = "throw_result",
        part = r.part,
        nest = r.nest.map_or(-1, i64::from),
        pos_mm = m.map_or(f64::NAN, |e| e.pos_mm),
        phi_deg = m.map_or(f64::NAN, |e| e.phi_deg),
        vy_mps = m.map_or(f64::NAN, |e| e.vy_mps),
        true_pos_mm = t.map_or(f64::NAN, |e| e.pos_mm),
        true_phi_deg = t.map_or(f64::NAN, |e| e.phi_deg),
        true_vy_mps = t.map_or(f64::NAN, |e| e.vy_mps),
        caught = r.caught,
        "throw result"
    );
}

/// One line for the operator.
fn describe(r: &ThrowRecord) -> String {
    let err = |e: Option<throwcell_ops::summary::ZError>| {
        e.map_or("—".to_string(), |e| {
            format!("{:.2} mm, {:.2}°, {:.4} m/s", e.pos_mm, e.phi_deg, e.vy_mps)
        })
    };
    let place = throwcell_ops::progress::place(r);
    format!(
        "part {}: {place}; measured error {}; true error {}",
        r.part,
        err(r.measured_error),
        err(r.true_error)
    )
}

/// Numbers a process logged as `event = <event>`: the field `field` of each such line.
fn logged(logs: &Path, process: &str, event: &str, field: &str) -> Vec<f64> {
    let Ok(text) = std::fs::read_to_string(logs.join(format!("{process}.jsonl"))) else {
        return Vec::new();
    };
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["fields"]["event"] == event)
        .filter_map(|v| v["fields"][field].as_f64())
        .collect()
}

fn write_summary(
    args: &Args,
    run_dir: &Path,
    logs: &Path,
    throws: Vec<ThrowRecord>,
    completed: bool,
) -> Result<Summary, String> {
    let parts = Parts::of(&throws);
    let summary = Summary {
        scenario: args.scenario.clone(),
        seed: args.seed,
        mode: if args.realtime { "realtime" } else { "lockstep" }.into(),
        completed,
        throws,
        servo: ServoStats {
            ticks: logged(logs, "servo", "servo_stats", "ticks")
                .first()
                .copied()
                .unwrap_or(0.0) as u64,
            deadline_misses: logged(logs, "sim", "sim_stats", "deadline_misses")
                .first()
                .copied()
                .unwrap_or(0.0) as u64,
        },
        planner_ms: PlannerMs::of(&logged(logs, "planner", "plan", "solve_ms")),
        parts,
    };
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    std::fs::write(run_dir.join("summary.json"), text).map_err(|e| format!("cannot write summary.json: {e}"))?;
    Ok(summary)
}
