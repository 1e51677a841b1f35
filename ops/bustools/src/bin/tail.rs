//! `throwcell-tail`: every process's log of a run, merged in time order, readable, coloured on
//! a terminal, optionally following new lines as they come.

use clap::Parser;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;
use throwcell_rundir::logline::{Filter, Level, LogTail};
use throwcell_rundir::{newest_run, runs_root, RunDir};
use throwcell_telemetry::exit::{main_of, Exit};

#[derive(Parser)]
#[command(name = "throwcell-tail", version, about = "Merged, readable logs of a throwcell run")]
struct Args {
    /// The run directory (default: the newest under $THROWCELL_RUNS or ./runs).
    #[arg(long)]
    run_dir: Option<PathBuf>,
    /// Keep printing new lines as they are written.
    #[arg(long, short)]
    follow: bool,
    /// Only this process (e.g. servo or throwcell-servo).
    #[arg(long)]
    service: Option<String>,
    /// Only this level and above: trace, debug, info, warn, error.
    #[arg(long, value_parser = parse_level)]
    level: Option<Level>,
    /// Only lines about this part (parts are numbered from 1).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    part: Option<u64>,
}

fn parse_level(s: &str) -> Result<Level, String> {
    Level::parse(s).ok_or_else(|| format!("`{s}` is not one of trace, debug, info, warn, error"))
}

fn main() -> ExitCode {
    main_of("throwcell-tail", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    let Some(run) = args.run_dir.clone().or_else(|| newest_run(&runs_root())) else {
        let root = runs_root();
        return Err(Exit::bad_input(format!(
            "no run directory under {} (give --run-dir)",
            root.display()
        )));
    };
    let dir = RunDir::new(&run).logs();
    if !dir.is_dir() {
        return Err(Exit::bad_input(format!("{} has no logs/ directory", run.display())));
    }
    let filter = Filter {
        service: args.service,
        level: args.level,
        part: args.part,
    };
    let color = std::io::stdout().is_terminal();
    let mut reader = LogTail::default();
    let mut stdout = std::io::stdout().lock();
    loop {
        match reader.poll(&dir) {
            Ok(lines) => {
                for l in lines.iter().filter(|l| filter.accepts(l)) {
                    if writeln!(stdout, "{}", l.render(color)).is_err() {
                        return Ok(()); // the reader went away (e.g. `| head`)
                    }
                }
                let _ = stdout.flush();
            }
            Err(e) => return Err(Exit::failed(format!("cannot read {}: {e}", dir.display()))),
        }
        if !args.follow {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}
