//! `throwcell-hz TOPIC`: the rate of a topic's samples and the statistics of their periods,
//! on the wall clock and on the cell clock (the samples' own time stamps), once a second. An
//! ordinary subscriber: the cell does not notice it.

use clap::Parser;
use std::process::ExitCode;
use std::sync::mpsc::RecvTimeoutError;
use std::time::Instant;
use throwcell_bus::registry::{topic_name, visit_topic, TopicVisitor};
use throwcell_bus::RawSample;
use throwcell_bustools::bus_tap;
use throwcell_bustools::rate::RateWindow;
use throwcell_rundir::args;
use throwcell_telemetry::exit::{main_of, Exit};

#[derive(Parser)]
#[command(
    name = "throwcell-hz",
    version,
    about = "Rate and period statistics of a topic of a running cell"
)]
struct Args {
    /// The topic, e.g. arm/state.
    #[arg(value_parser = topic_name)]
    topic: String,
    /// Samples the statistics are taken over.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(2..=1_000_000))]
    window: u64,
    /// Seconds between two reports (above 0, at most a year).
    #[arg(long, default_value_t = 1.0, value_parser = args::seconds)]
    interval: f64,
    /// Stop after this many seconds (above 0, at most a year).
    #[arg(long, value_parser = args::seconds)]
    duration: Option<f64>,
    #[command(flatten)]
    at: throwcell_rundir::CellArgs,
}

struct Hz<'a> {
    args: &'a Args,
    cell: String,
}

impl TopicVisitor for Hz<'_> {
    type Output = Result<u64, String>;

    fn visit<T: RawSample + serde::Serialize>(self) -> Result<u64, String> {
        let rx = bus_tap::tap::<T>(&self.cell, "hz");
        let start = Instant::now();
        let end = self.args.duration.and_then(|d| start.checked_add(args::duration(d)));
        let interval = args::duration(self.args.interval);
        let mut wall = RateWindow::new(self.args.window as usize);
        let mut cell_clock = RateWindow::new(self.args.window as usize);
        let (mut last_seq, mut missed) = (None::<u64>, 0u64);
        let mut next_report = start.checked_add(interval).unwrap_or(start);
        loop {
            let now = Instant::now();
            if end.is_some_and(|e| now >= e) {
                break;
            }
            if now >= next_report {
                next_report = next_report.checked_add(interval).unwrap_or(next_report);
                match wall.stats() {
                    Some(s) => {
                        println!("{s}");
                        if let Some(c) = cell_clock.stats() {
                            println!("\tcell clock: {:.1} Hz, mean period {:.6} s", c.rate_hz, c.mean_s);
                        }
                        println!("\tsequence gaps: {missed} samples (missed, or never sent)");
                    }
                    None => println!("no new samples on {}", self.args.topic),
                }
            }
            match rx.recv_timeout(next_report.saturating_duration_since(Instant::now())) {
                Ok(Ok(t)) => {
                    let header = t.sample.header();
                    // Repeated samples (a resend) do not count as arrivals.
                    if last_seq == Some(header.seq) {
                        continue;
                    }
                    if let Some(prev) = last_seq.filter(|p| header.seq > p + 1) {
                        missed += header.seq - prev - 1;
                    }
                    last_seq = Some(header.seq);
                    wall.push(t.at.duration_since(start).as_nanos() as u64);
                    cell_clock.push(header.time_ns);
                }
                Ok(Err(e)) => return Err(e.to_string()),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }
        Ok(wall.stats().map_or(0, |s| s.total))
    }
}

fn main() -> ExitCode {
    main_of("throwcell-hz", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    let cell = args.at.cell().map_err(Exit::bad_input)?;
    let topic = args.topic.clone();
    visit_topic(&topic, Hz { args: &args, cell })
        .map_err(Exit::bad_input)?
        .map_err(Exit::failed)
        .map(drop)
}
