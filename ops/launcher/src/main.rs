//! `throwcell-launch`: runs a scenario on the cell's processes. It starts every process on a
//! bus of its own, waits until each is ready, follows the run on the bus, writes the run
//! directory (`throwcell_rundir::RunDir`: the summary, the records, the logs, the pids, the
//! bus name, the configuration, the arguments, each incarnation's stats and, with `--record`,
//! the recording), stops everything
//! cleanly (also on Ctrl-C) and leaves no process or shared memory behind. A process that dies
//! meanwhile is restarted by `[supervise]` (see `supervise`); `--resume` goes on with a sort
//! whose launcher was killed. Exit code 0 only
//! when the scenario completed (`learn`: converged by the simulator's truth), 3 when the learn
//! scenario's goal is out of reach, 2 for bad input found before any process starts (arguments,
//! the configuration, a sort nest out of the cell's reach); the run directory's path is the
//! last line printed.

mod follow;
mod live;
mod options;
mod processes;
mod progress;
mod reach;
mod records;
mod sorting;
mod start;
mod supervise;
mod viewer;

use clap::Parser;
use options::{Chaos, Scenario, Strategy};
use std::path::PathBuf;
use std::process::ExitCode;
use throwcell_config::CellConfig;
use throwcell_model::TracedCurves;
use throwcell_rundir::{args, RunDir};
use throwcell_telemetry::exit::{main_of, Exit, FAILED};

#[derive(Parser, Clone)]
#[command(
    name = "throwcell-launch",
    version,
    about = "Runs a scenario on the throwing cell's processes"
)]
pub struct Args {
    /// The scenario: `throw` repeats one planned throw; `learn` throws at a virtual goal that
    /// learns from each throw's measured error until it meets the threshold; `sort` throws the
    /// conveyor's parts into the nests of the config's `[sort]` pallets; `assemble` throws
    /// them onto the stack of `[assemble]` (Fig. 11: an H onto a fixed T, then a T into the H),
    /// a step missed again with the next part of its kind.
    #[arg(long, value_enum, default_value_t = Scenario::Throw)]
    scenario: Scenario,
    /// Goal of the throws of `throw` and `learn`: x (m), y (m), φ (degrees), ẏ (m/s), each
    /// within ±1000.
    #[arg(long, num_args = 4, value_names = ["X", "Y", "PHI_DEG", "YDOT"], allow_negative_numbers = true,
          value_parser = args::goal_value)]
    goal: Vec<f64>,
    /// Parts the conveyor brings in `sort` and `assemble`.
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    parts: u64,
    /// Number of throws of `throw` (their spread is the cell's repeatability).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    throws: u64,
    /// Most trials of `learn`.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=1000))]
    trials: u64,
    /// The learning strategy of `learn`: `paper` (the paper's update with K = I) or `secant`
    /// (default: the config's `[learn] strategy`).
    #[arg(long, value_enum)]
    strategy: Option<Strategy>,
    /// The learning state of `learn`: read at the start (a goal learned before resumes, a new
    /// goal starts from what was learned elsewhere) and updated after every throw. Without it
    /// a run starts fresh.
    #[arg(long)]
    state: Option<PathBuf>,
    /// Step the simulator on a 1 kHz wall clock instead of lock-step.
    #[arg(long)]
    realtime: bool,
    /// Seed of the simulator's noise (and of `--chaos`'s kills).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Faults to inject: `kill-each-once` SIGKILLs each control process (servo, vision,
    /// planner, scheduler) once, at seeded wall times during the run; `[supervise]` restarts
    /// them. `summary.json`'s `faults` lists each.
    #[arg(long, value_enum)]
    chaos: Option<Chaos>,
    /// Cell configuration (TOML); without it, the built-in paper cell.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Record every sample of every topic into the run directory (`recording.mcap`), for
    /// replay and the report.
    #[arg(long)]
    record: bool,
    /// Serve a live view of the run to Foxglove (`throwcell-foxglove`) on ADDR (default
    /// 127.0.0.1:8765); the cell starts once the server listens. The view only looks on: the
    /// run is the same without it.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
    foxglove: Option<std::net::SocketAddr>,
    /// With --foxglove: start the cell only once a client has subscribed, so that a short
    /// lock-step run can be watched from its first tick.
    #[arg(long, requires = "foxglove")]
    foxglove_wait: bool,
    /// Where to write the run (default: runs/<time>-<scenario> under $THROWCELL_RUNS or ./runs).
    #[arg(long)]
    run_dir: Option<PathBuf>,
    /// Go on with the sort in RUN_DIR after its launcher was killed: with the run's own
    /// arguments and configuration (`launch.json`, `cell.toml`), from its journal and what it
    /// learned, each part already ended kept as it was.
    #[arg(long, value_name = "RUN_DIR", conflicts_with_all = [
        "scenario", "goal", "parts", "throws", "trials", "strategy", "state", "realtime", "seed",
        "chaos", "config", "record", "run_dir",
    ])]
    resume: Option<PathBuf>,
}

/// The arguments of the run in `dir` resumed: its own, its directory and configuration.
fn resumed(dir: &std::path::Path) -> Result<Args, String> {
    let run = RunDir::new(dir);
    let path = run.launch();
    let text = std::fs::read_to_string(&path).map_err(|e| format!("--resume: cannot read {}: {e}", path.display()))?;
    let argv: Vec<String> = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| serde_json::from_value(v["argv"].clone()).ok())
        .ok_or_else(|| format!("--resume: {} holds no argv", path.display()))?;
    let mut args = Args::try_parse_from(&argv).map_err(|e| format!("--resume: {}: {e}", path.display()))?;
    if args.scenario != Scenario::Sort {
        return Err(format!(
            "--resume: {} is a {} run: only a sort resumes",
            dir.display(),
            args.scenario.name()
        ));
    }
    if !run.journal().exists() {
        return Err(format!("--resume: {} has no journal", dir.display()));
    }
    args.run_dir = Some(dir.to_path_buf());
    args.config = Some(run.config());
    args.chaos = None;
    args.resume = Some(dir.to_path_buf());
    Ok(args)
}

/// The configuration a run uses, as a message names it.
fn config_source(args: &Args) -> String {
    args.config.as_ref().map_or_else(
        || "the built-in config".to_string(),
        |p| format!("config {}", p.display()),
    )
}

/// The arguments and the configuration checked together, before anything starts.
/// A sort's or an assembly's landing curves at its nests, traced by the check.
fn check(args: &Args, config: &CellConfig) -> Result<Option<TracedCurves>, String> {
    // The simulator's own section is checked too, whole.
    throwcell_plant::PlantParams::from_sim_table(&config.sim, &config.part.markers, Some(args.seed))
        .map_err(|e| format!("{}: [sim] {e}", config_source(args)))?;
    let scenario = args.scenario;
    if !scenario.sorting() && args.goal.len() != 4 {
        return Err(format!("--scenario {} needs --goal X Y PHI_DEG YDOT", scenario.name()));
    }
    if scenario.sorting() && !args.goal.is_empty() {
        return Err(format!(
            "--scenario {0} takes its goals from [{0}]: no --goal",
            scenario.name()
        ));
    }
    if !scenario.learning() && (args.strategy.is_some() || args.state.is_some()) {
        return Err("--strategy and --state belong to --scenario learn".into());
    }
    // A nest the cell cannot reach with its orientation stops a run before anything starts.
    let curves = match scenario.sorting() {
        true => Some(
            reach::check_nests(config, scenario.assembling())
                .map_err(|why| format!("{}: {why}", config_source(args)))?,
        ),
        false => None,
    };
    // So does a learning state that cannot be used.
    if let Some(path) = args.state.as_ref().filter(|p| p.exists()) {
        std::fs::read_to_string(path)
            .map_err(|e| e.to_string())
            .and_then(|text| throwcell_learn::Memory::from_json(&text).map_err(|e| e.to_string()))
            .map_err(|e| format!("--state {}: {e}", path.display()))?;
    }
    Ok(curves)
}

/// The run directory made (with `launch.json` for a new run) and the launcher's log started.
fn prepare(args: &Args) -> Result<RunDir, String> {
    let run = RunDir::new(args.run_dir.clone().unwrap_or_else(|| {
        // e.g. runs/2026-12-14T12-30-15Z-throw-4242 (UTC, sortable, no colons).
        let stamp = humantime::format_rfc3339_seconds(std::time::SystemTime::now())
            .to_string()
            .replace(':', "-");
        throwcell_rundir::runs_root().join(format!("{stamp}-{}-{}", args.scenario.name(), std::process::id()))
    }));
    if args.resume.is_none() {
        unused(run.root())?;
    }
    run.create().map_err(|e| e.to_string())?;
    if args.resume.is_none() {
        let argv: Vec<String> = std::env::args().collect();
        let text = serde_json::json!({ "argv": argv }).to_string();
        std::fs::write(run.launch(), text).map_err(|e| format!("cannot write {}: {e}", run.launch().display()))?;
    }
    // On a terminal the live view tells what the log's info lines would: only warnings go to stderr.
    let to_stderr = if std::io::IsTerminal::is_terminal(&std::io::stdout()) {
        throwcell_telemetry::Stderr::WarningsOnly
    } else {
        throwcell_telemetry::Stderr::Filtered
    };
    throwcell_telemetry::init_with(processes::LAUNCHER, Some(&run.log(processes::LAUNCHER)), to_stderr)
        .map_err(|e| e.to_string())?;
    Ok(run)
}

/// A new run's directory is new or empty: its processes would take another run's journal and
/// learning state for their own.
fn unused(dir: &std::path::Path) -> Result<(), String> {
    match std::fs::read_dir(dir).map(|mut entries| entries.next().is_some()) {
        Ok(true) => Err(format!(
            "--run-dir {0} already holds files (another run?): give a new or empty directory, \
             or go on with a sort run there with --resume {0}",
            dir.display()
        )),
        _ => Ok(()),
    }
}

fn main() -> ExitCode {
    main_of("throwcell-launch", try_main)
}

fn try_main() -> Result<(), Exit> {
    let mut args = Args::parse();
    if let Some(dir) = args.resume.clone() {
        // The live view is this launch's choice, not the run's.
        let (foxglove, foxglove_wait) = (args.foxglove, args.foxglove_wait);
        args = resumed(&dir).map_err(Exit::bad_input)?;
        (args.foxglove, args.foxglove_wait) = (foxglove, foxglove_wait);
    }
    let config = throwcell_process::load_config(args.config.as_deref()).map_err(Exit::bad_input)?;
    let curves = check(&args, &config).map_err(Exit::bad_input)?;
    let run = prepare(&args).map_err(Exit::bad_input)?;
    if let Some(curves) = &curves {
        throwcell_process::curves::write(&run.curves(), curves).map_err(Exit::failed)?;
    }
    let ended = follow::run(&args, &config, &run);
    println!("{}", run.root().display());
    match ended {
        Ok(follow::Ended::Completed) => Ok(()),
        Ok(follow::Ended::Failed) => Err(Exit::logged(FAILED)),
        Ok(follow::Ended::OutOfReach(why)) => Err(Exit::with_code(3, why)),
        Err(e) => {
            tracing::error!(error = %e, "launch failed");
            Err(Exit::failed(e))
        }
    }
}
