//! `throwcell-replay DIR`: publishes the samples a run recorded (`DIR/recording.mcap`, or the
//! MCAP file DIR itself) again, byte for byte, in the order they were received: paced by the
//! cell clock of the samples (real time, as a real cell would have sent them; a lock-step run
//! went faster), by the times they were received (`--clock received`), `--speed` times
//! faster, or `--fast` without pauses. Waits until every replayed topic
//! has a subscriber first (up to `--wait` seconds), so that a process started for the replay
//! misses nothing.

use clap::Parser;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use throwcell_bus::registry::{topic_name, visit_topic, TopicVisitor};
use throwcell_bus::{Bus, BusError, Publisher, RawSample};
use throwcell_rundir::args;
use throwcell_rundir::recording::{Recording, TopicLayout};
use throwcell_telemetry::exit::{main_of, Exit};

#[derive(Parser)]
#[command(
    name = "throwcell-replay",
    version,
    about = "Publishes a recorded run's samples again"
)]
struct Args {
    /// The run directory (or its recording.mcap).
    dir: PathBuf,
    /// Replay only these topics (repeatable; default: every recorded one).
    #[arg(long = "topic", value_parser = topic_name)]
    topics: Vec<String>,
    /// The cell's bus name to publish on.
    #[arg(long, default_value = "replay")]
    cell: String,
    /// Publish as fast as possible. Newest-wins topics keep 8 samples per subscriber: a
    /// subscriber slower than the replay misses some.
    #[arg(long)]
    fast: bool,
    /// Pace factor, 0.001 to 1000: 2 replays twice as fast as recorded.
    #[arg(long, default_value_t = 1.0, value_parser = args::speed)]
    speed: f64,
    /// What paces the replay: `cell`, the samples' own cell time stamps (1 kHz for the arm and
    /// the camera), or `received`, the times the recorder received them.
    #[arg(long, value_parser = ["cell", "received"], default_value = "cell")]
    clock: String,
    /// Seconds to wait for a subscriber on every replayed topic (0: start at once).
    #[arg(long, default_value_t = 10.0, value_parser = args::seconds_or_zero)]
    wait: f64,
}

/// A publisher that takes raw sample bytes.
trait RawPublisher {
    fn send_bytes(&self, bytes: &[u8]) -> Result<(), BusError>;
    /// The cell time stamp of the sample in `bytes`, ns.
    fn cell_time_ns(&self, bytes: &[u8]) -> Option<u64>;
    fn subscribers(&self) -> usize;
}

impl<T: RawSample> RawPublisher for Publisher<T> {
    fn send_bytes(&self, bytes: &[u8]) -> Result<(), BusError> {
        match T::from_bytes(bytes) {
            // As recorded, its sequence number too.
            Some(sample) => self.send_as_is(&sample).map(|_| ()),
            None => Ok(()),
        }
    }
    fn subscribers(&self) -> usize {
        Publisher::subscribers(self)
    }
    fn cell_time_ns(&self, bytes: &[u8]) -> Option<u64> {
        T::from_bytes(bytes).map(|s| s.header().time_ns)
    }
}

struct Open<'a> {
    bus: &'a Bus,
}

impl<'a> TopicVisitor for Open<'a> {
    type Output = Result<(TopicLayout, Box<dyn RawPublisher>), BusError>;
    fn visit<T: RawSample + serde::Serialize>(self) -> Self::Output {
        Ok((TopicLayout::of::<T>(), Box::new(self.bus.publisher::<T>()?)))
    }
}

fn run(args: &Args) -> Result<u64, String> {
    let path = match args.dir.is_dir() {
        true => throwcell_rundir::RunDir::new(&args.dir).recording(),
        false => args.dir.clone(),
    };
    if !path.exists() {
        return Err(format!(
            "{} holds no recording (run the launcher with --record)",
            args.dir.display()
        ));
    }
    let recording = Recording::read(&path).map_err(|e| e.to_string())?;
    if recording.cut_short {
        eprintln!(
            "throwcell-replay: {} ends early (its recorder did not finish): replaying what it holds",
            path.display()
        );
    }
    let recorded: Vec<&str> = recording.channels.iter().map(|c| c.topic.as_str()).collect();
    let topics: Vec<String> = match args.topics.is_empty() {
        true => recorded.iter().map(|t| t.to_string()).collect(),
        false => args.topics.clone(),
    };
    if topics.is_empty() {
        return Err(format!("{} holds no topic", path.display()));
    }
    if let Some(missing) = topics.iter().find(|t| !recorded.contains(&t.as_str())) {
        return Err(format!("{} holds no {missing}", path.display()));
    }
    let bus = Bus::open(&args.cell, "replay").map_err(|e| e.to_string())?;
    let mut publishers: BTreeMap<String, Box<dyn RawPublisher>> = BTreeMap::new();
    for t in &topics {
        let (layout, p) = visit_topic(t, Open { bus: &bus })
            .map_err(|e| e.to_string())?
            .map_err(|e| e.to_string())?;
        let channel = &recording.channels[recording.channel(t).unwrap_or_default()];
        if (channel.type_name.as_str(), channel.size) != (layout.type_name.as_str(), layout.size) {
            return Err(format!(
                "{} holds {t} as {} of {} bytes, this build sends {} of {} bytes",
                path.display(),
                channel.type_name,
                channel.size,
                layout.type_name,
                layout.size
            ));
        }
        publishers.insert(t.clone(), p);
    }
    let records = recording.in_receive_order(|c| publishers.contains_key(&c.topic));
    let waited = Instant::now();
    while publishers.values().any(|p| p.subscribers() == 0) && waited.elapsed().as_secs_f64() < args.wait {
        if throwcell_bus::stop_requested() {
            return Ok(0);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    if args.wait > 0.0 {
        // Subscribers attach to a new publisher on their next receive.
        std::thread::sleep(Duration::from_millis(100));
    }
    let first = records.first().map_or(0, |r| r.log_time_ns);
    let start = Instant::now();
    let (mut sent, mut cell_origin, mut cell_last) = (0, None::<u64>, 0u64);
    for r in &records {
        if throwcell_bus::stop_requested() {
            break;
        }
        let Some(p) = publishers.get(&recording.channels[r.channel].topic) else {
            continue;
        };
        // When the sample is due, s after the start; samples whose cell time does not advance
        // (status, a repeated state) go at once.
        let due = match args.clock.as_str() {
            "received" => Some(r.log_time_ns.saturating_sub(first) as f64 * 1e-9),
            _ => p.cell_time_ns(&r.data).filter(|&t| t > cell_last).map(|t| {
                cell_last = t;
                t.saturating_sub(*cell_origin.get_or_insert(t)) as f64 * 1e-9
            }),
        };
        if let Some(due) = due.filter(|_| !args.fast) {
            let due = Duration::try_from_secs_f64(due / args.speed).unwrap_or(Duration::MAX);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        match p.send_bytes(&r.data) {
            Ok(()) => sent += 1,
            Err(BusError::StopRequested) => break,
            Err(e @ BusError::Undelivered { .. }) => eprintln!("throwcell-replay: {e}"),
            Err(e) => return Err(e.to_string()),
        }
    }
    // Lossless topics: late subscribers get the recent samples.
    std::thread::sleep(Duration::from_millis(200));
    Ok(sent)
}

fn main() -> ExitCode {
    main_of("throwcell-replay", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    let sent = run(&args).map_err(Exit::failed)?;
    eprintln!("throwcell-replay: {sent} samples published on cell {}", args.cell);
    Ok(())
}
