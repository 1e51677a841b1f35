//! `throwcell-foxglove-export RUN_DIR`: writes `RUN_DIR/foxglove.mcap` from the run's
//! `recording.mcap`, its logs and its `cell.toml`, with the channels and schemas of the live
//! view (`throwcell-foxglove`), each message's log time its cell time. The recording is only
//! read.

use clap::Parser;
use foxglove::Context;
use std::path::PathBuf;
use std::process::ExitCode;
use throwcell_foxglove::logs::{wall_ns, CellClock};
use throwcell_foxglove::{Bridge, Geometry, Sample};
use throwcell_rundir::logline::{LogLine, LogTail};
use throwcell_rundir::recording::Recording;
use throwcell_rundir::RunDir;
use throwcell_telemetry::exit::{main_of, Exit};

#[derive(Parser)]
#[command(
    name = "throwcell-foxglove-export",
    version,
    about = "Writes RUN_DIR/foxglove.mcap, a recording Foxglove opens, from the run's recording and logs"
)]
struct Args {
    /// The run directory (recorded with --record).
    run_dir: PathBuf,
    /// The file to write (default: RUN_DIR/foxglove.mcap).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// What goes into the file, at its cell time.
enum Event {
    Sample(Box<Sample>),
    Line(LogLine),
}

/// Every log line of the run, with the cell time `clock` gives its host time.
fn log_lines(run: &RunDir, clock: &CellClock) -> Vec<(u64, Event)> {
    let lines = LogTail::default().poll(&run.logs()).unwrap_or_default();
    lines
        .into_iter()
        .map(|line| (wall_ns(&line).map_or(0, |w| clock.cell_ns(w)), Event::Line(line)))
        .collect()
}

fn main() -> ExitCode {
    main_of("throwcell-foxglove-export", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    let run = RunDir::new(&args.run_dir);
    if !run.recording().exists() {
        return Err(Exit::bad_input(format!(
            "{} has no recording (run it with --record)",
            run.root().display()
        )));
    }
    let recording = Recording::read(&run.recording()).map_err(Exit::bad_input)?;
    let config_path = Some(run.config()).filter(|p| p.exists());
    let config = throwcell_process::load_config(config_path.as_deref()).map_err(Exit::bad_input)?;
    let geo = Geometry::from_config(&config).map_err(Exit::bad_input)?;
    let clock = CellClock::new(
        recording
            .messages
            .iter()
            .map(|m| (m.log_time_ns, m.publish_time_ns))
            .collect(),
    );
    let mut events: Vec<(u64, Event)> = recording
        .in_receive_order(|_| true)
        .into_iter()
        .filter_map(|m| Sample::decode(&recording.channels[m.channel].topic, &m.data))
        .map(|s| (s.time_ns(), Event::Sample(Box::new(s))))
        .collect();
    events.extend(log_lines(&run, &clock));
    events.sort_by_key(|(ns, _)| *ns);

    let out = args.out.unwrap_or_else(|| run.root().join("foxglove.mcap"));
    if out.exists() {
        std::fs::remove_file(&out).map_err(|e| Exit::failed(format!("cannot replace {}: {e}", out.display())))?;
    }
    let ctx = Context::new();
    let writer = ctx
        .mcap_writer()
        .create_new_buffered_file(&out)
        .map_err(|e| Exit::failed(format!("cannot write {}: {e}", out.display())))?;
    let mut bridge = Bridge::new(&ctx, geo);
    let count = events.len();
    for (ns, event) in events {
        match event {
            Event::Sample(s) => bridge.take(&s),
            Event::Line(l) => bridge.log_line(&l, ns),
        }
    }
    writer
        .close()
        .map_err(|e| Exit::failed(format!("cannot finish {}: {e}", out.display())))?;
    eprintln!("throwcell-foxglove-export: {count} samples and log lines");
    println!("{}", out.display());
    Ok(())
}
