//! `throwcell-echo TOPIC`: prints the samples of a topic as they pass, as indented text or
//! (`--json`) one JSON object a line. An ordinary subscriber: the cell does not notice it.

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};
use throwcell_bus::registry::{topic_name, visit_topic, TopicVisitor};
use throwcell_bus::RawSample;
use throwcell_bustools::{bus_tap, sample_view};
use throwcell_rundir::args;
use throwcell_telemetry::exit::{main_of, Exit};

#[derive(Parser)]
#[command(
    name = "throwcell-echo",
    version,
    about = "Prints the samples of a topic of a running cell"
)]
struct Args {
    /// The topic, e.g. arm/state or throw/outcome.
    #[arg(value_parser = topic_name)]
    topic: String,
    /// One JSON object per sample and line.
    #[arg(long)]
    json: bool,
    /// Stop after this many samples (at least 1).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    count: Option<u64>,
    /// Stop when no sample came for this many seconds, above 0 (exit code 1 if none came at
    /// all).
    #[arg(long, value_parser = args::seconds)]
    timeout: Option<f64>,
    #[command(flatten)]
    at: throwcell_rundir::CellArgs,
}

struct Echo<'a> {
    args: &'a Args,
    cell: String,
}

impl TopicVisitor for Echo<'_> {
    type Output = Result<u64, String>;

    fn visit<T: RawSample + serde::Serialize>(self) -> Result<u64, String> {
        let rx = bus_tap::tap::<T>(&self.cell, "echo");
        let quiet = self.args.timeout.map(args::duration);
        let mut stdout = std::io::stdout().lock();
        let mut seen = 0u64;
        let mut last = Instant::now();
        while self.args.count.is_none_or(|c| seen < c) {
            let tapped = match rx.recv_timeout(Duration::from_millis(100)) {
                Ok(Ok(t)) => t,
                Ok(Err(e)) => return Err(e.to_string()),
                Err(RecvTimeoutError::Timeout) => match quiet {
                    Some(q) if last.elapsed() > q => break,
                    _ => continue,
                },
                Err(RecvTimeoutError::Disconnected) => break,
            };
            last = Instant::now();
            seen += 1;
            let text = match self.args.json {
                true => format!("{}\n", sample_view::to_json(&tapped.sample)),
                false => format!("{}---\n", sample_view::to_text(&tapped.sample)),
            };
            if stdout.write_all(text.as_bytes()).and_then(|_| stdout.flush()).is_err() {
                break; // the reader went away (e.g. `| head`)
            }
        }
        Ok(seen)
    }
}

fn main() -> ExitCode {
    main_of("throwcell-echo", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    let cell = args.at.cell().map_err(Exit::bad_input)?;
    let topic = args.topic.clone();
    match visit_topic(&topic, Echo { args: &args, cell }).map_err(Exit::bad_input)? {
        Ok(0) if args.timeout.is_some() => Err(Exit::failed(format!("no sample on {topic}"))),
        Ok(_) => Ok(()),
        Err(e) => Err(Exit::failed(e)),
    }
}
