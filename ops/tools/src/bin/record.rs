//! `throwcell-record`: writes every sample of the cell's topics, with the time it was
//! received, to one file per topic (see `throwcell_ops::recording::format`). An ordinary
//! subscriber: one sleeping thread per topic, woken by each sample, so it neither spins nor
//! keeps a lossless publisher waiting. Announces itself ready on `cell/status` as `record`
//! once every topic is subscribed; stops on SIGINT/SIGTERM, writing `recorder.json`.

use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::mpsc;
use std::time::{Duration, Instant, SystemTime};
use throwcell_bus::topics::{CellStatus, Header, ProcessState};
use throwcell_bus::{Bus, BusError, RawSample, WaitStrategy};
use throwcell_ops::recording::format::{FileHeader, RecordWriter};
use throwcell_ops::recording::topic_file;
use throwcell_ops::topic_registry::{topic_name, visit_topic, TopicVisitor, TOPIC_NAMES};
use throwcell_process::CommonArgs;

#[derive(Parser)]
#[command(
    name = "throwcell-record",
    version,
    about = "Records every sample of a cell's topics"
)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// The directory to write `<topic>.rec` files to (created).
    #[arg(long)]
    out: PathBuf,
    /// Record only these topics (repeatable; default: all).
    #[arg(long = "topic", value_parser = topic_name)]
    topics: Vec<String>,
}

/// What one topic's thread recorded.
#[derive(serde::Serialize)]
struct TopicStats {
    topic: String,
    records: u64,
    /// Samples whose sequence number skipped ahead of the previous one's + 1, summed.
    seq_gaps: u64,
}

struct Recorder {
    cell: String,
    out: PathBuf,
    origin: Instant,
    start_unix_ns: u64,
    ready: mpsc::Sender<Result<(), String>>,
}

impl TopicVisitor for Recorder {
    type Output = std::thread::JoinHandle<Result<TopicStats, String>>;

    fn visit<T: RawSample + serde::Serialize>(self) -> Self::Output {
        std::thread::spawn(move || {
            let result = record::<T>(&self);
            if let Err(e) = &result {
                let _ = self.ready.send(Err(e.clone()));
            }
            result
        })
    }
}

fn record<T: RawSample>(r: &Recorder) -> Result<TopicStats, String> {
    let path = topic_file(&r.out, T::NAME);
    let header = FileHeader {
        topic: T::NAME.into(),
        type_name: T::type_name_on_bus().into(),
        sample_size: size_of::<T>() as u32,
        start_unix_ns: r.start_unix_ns,
    };
    let mut writer = RecordWriter::create(&path, &header).map_err(|e| e.to_string())?;
    let bus = Bus::open(&r.cell, "record").map_err(|e| e.to_string())?;
    let sub = bus.subscriber::<T>(WaitStrategy::Block).map_err(|e| e.to_string())?;
    let _ = r.ready.send(Ok(()));
    let (mut last_seq, mut gaps) = (None::<u64>, 0u64);
    let mut last_flush = Instant::now();
    let mut take = |sample: T, writer: &mut RecordWriter| -> Result<(), String> {
        let recv_ns = r.origin.elapsed().as_nanos() as u64;
        let seq = sample.header().seq;
        if let Some(prev) = last_seq.filter(|p| seq > p + 1) {
            gaps += seq - prev - 1;
        }
        last_seq = Some(seq);
        writer.append(recv_ns, sample.as_bytes()).map_err(|e| e.to_string())
    };
    loop {
        match sub.recv_timeout(Duration::from_millis(100)) {
            Ok(Some(sample)) => take(sample, &mut writer)?,
            Ok(None) => {}
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e.to_string()),
        }
        if last_flush.elapsed() > Duration::from_millis(500) {
            writer.flush().map_err(|e| e.to_string())?;
            last_flush = Instant::now();
        }
    }
    // What arrived while stopping.
    while let Ok(Some(sample)) = sub.try_recv() {
        take(sample, &mut writer)?;
    }
    writer.flush().map_err(|e| e.to_string())?;
    Ok(TopicStats {
        topic: T::NAME.into(),
        records: writer.records(),
        seq_gaps: gaps,
    })
}

fn run(args: &Args, cell: &str) -> Result<(), String> {
    std::fs::create_dir_all(&args.out).map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let topics: Vec<&str> = match args.topics.is_empty() {
        true => TOPIC_NAMES.to_vec(),
        false => args.topics.iter().map(String::as_str).collect(),
    };
    let start_unix_ns = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let origin = Instant::now();
    let (ready_tx, ready_rx) = mpsc::channel();
    let mut threads = Vec::new();
    for topic in &topics {
        let recorder = Recorder {
            cell: cell.into(),
            out: args.out.clone(),
            origin,
            start_unix_ns,
            ready: ready_tx.clone(),
        };
        threads.push(visit_topic(topic, recorder).map_err(|e| e.to_string())?);
    }
    for _ in &topics {
        ready_rx
            .recv_timeout(Duration::from_secs(30))
            .map_err(|_| "the topics' subscribers did not start".to_string())??;
    }
    let bus = Bus::open(cell, "record").map_err(|e| e.to_string())?;
    let status = bus.publisher::<CellStatus>().map_err(|e| e.to_string())?;
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "record", ProcessState::Ready) {
        status.send(&s).map_err(|e| e.to_string())?;
    }
    tracing::info!(cell, topics = topics.len(), out = %args.out.display(), "recorder ready");
    let mut stats = Vec::new();
    for t in threads {
        stats.push(t.join().map_err(|_| "a recording thread panicked".to_string())??);
    }
    for s in &stats {
        tracing::info!(event = "recorded", topic = %s.topic, records = s.records, seq_gaps = s.seq_gaps, "recorded");
    }
    write_stats(&args.out, &stats)
}

fn write_stats(out: &Path, stats: &[TopicStats]) -> Result<(), String> {
    let text = serde_json::to_string_pretty(stats).map_err(|e| e.to_string())?;
    std::fs::write(out.join("recorder.json"), text).map_err(|e| format!("cannot write recorder.json: {e}"))
}

fn main() -> ExitCode {
    let args = Args::parse();
    match args.common.start("record") {
        Ok(s) => throwcell_process::finish("recorder", run(&args, &s.cell)),
        Err(code) => code,
    }
}
