//! `throwcell-record`: writes every sample of the cell's topics, with the time it was received
//! and its cell time, to one MCAP file (see `throwcell_rundir::recording`). An ordinary
//! subscriber: one sleeping thread per topic, woken by each sample, hands it to the writer's
//! thread, so that it neither spins nor keeps a lossless publisher waiting. Announces itself
//! ready on `cell/status` as `record` once every topic is subscribed; stops on SIGINT/SIGTERM,
//! finishing the file.
//!
//! After each sample of a fast topic (`arm/state`, `arm/command`, `camera/markers`,
//! `camera/ack`) it reports on `record/ack` how far it has read them, so that a lock-step
//! simulator started with `--recorder` never gets far enough ahead for a sample to be lost.
//! Its own `record/ack` it does not record.
//!
//! Started again after it died (`--restarted`), it keeps what the file holds, up to the last
//! whole chunk its predecessor wrote, and records on after it; the samples the one that died
//! had not yet written are lost.

use clap::Parser;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant, SystemTime};
use throwcell_bus::registry::{topic_name, visit_topic, TopicVisitor, TOPIC_NAMES};
use throwcell_bus::topics::{ArmCommand, ArmState, CameraMarkers, FrameAck, Header, ProcessState, RecordAck};
use throwcell_bus::{Bus, BusError, RawSample, Topic, WaitStrategy};
use throwcell_rundir::recording::{ChannelId, Recording, RecordingWriter, TopicLayout};
use throwcell_telemetry::exit::{main_of, Exit};

#[derive(Parser)]
#[command(
    name = "throwcell-record",
    version,
    about = "Records every sample of a cell's topics into an MCAP file"
)]
struct Args {
    #[command(flatten)]
    at: throwcell_rundir::CellArgs,
    /// Write JSON-lines logs here.
    #[arg(long)]
    log: Option<PathBuf>,
    /// The MCAP file to write (its directory is created), e.g. `<run>/recording.mcap`.
    #[arg(long)]
    out: PathBuf,
    /// Record only these topics (repeatable; default: all).
    #[arg(long = "topic", value_parser = topic_name)]
    topics: Vec<String>,
    /// Started again after the recorder died: keep what `--out` holds and record on after it.
    #[arg(long)]
    restarted: bool,
}

/// A sample taken off the bus by a topic's thread.
struct Taken {
    channel: ChannelId,
    log_time_ns: u64,
    cell_time_ns: u64,
    bytes: Vec<u8>,
}

/// What a topic's thread hands the writer.
enum Event {
    Subscribed,
    Sample(Taken),
    Done { topic: &'static str, seq_gaps: u64 },
    Failed(String),
}

/// The time base of `log_time`: wall-clock nanoseconds at the start, advanced by the
/// monotonic clock.
#[derive(Clone, Copy)]
struct Clock {
    origin: Instant,
    start_unix_ns: u64,
}

impl Clock {
    fn now_ns(&self) -> u64 {
        let since = u64::try_from(self.origin.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.start_unix_ns.saturating_add(since)
    }
}

struct Listener {
    cell: String,
    channel: ChannelId,
    clock: Clock,
    events: mpsc::Sender<Event>,
    progress: Arc<Progress>,
}

/// The fast topics whose progress `record/ack` reports, in its order.
const FAST: [&str; 4] = [ArmState::NAME, ArmCommand::NAME, CameraMarkers::NAME, FrameAck::NAME];

/// The cell time of the newest sample taken of each fast topic, ns.
#[derive(Default)]
struct Progress([AtomicU64; 4]);

impl Progress {
    fn ack(&self) -> RecordAck {
        let t = |i: usize| self.0[i].load(Ordering::Acquire);
        RecordAck {
            header: Header::new(0, t(0), 0),
            state_ns: t(0),
            command_ns: t(1),
            markers_ns: t(2),
            frame_ack_ns: t(3),
        }
    }
}

impl TopicVisitor for Listener {
    type Output = std::thread::JoinHandle<()>;

    fn visit<T: RawSample + serde::Serialize>(self) -> Self::Output {
        std::thread::spawn(move || {
            let event = match listen::<T>(&self) {
                Ok(seq_gaps) => Event::Done {
                    topic: T::NAME,
                    seq_gaps,
                },
                Err(e) => Event::Failed(format!("{}: {e}", T::NAME)),
            };
            let _ = self.events.send(event);
        })
    }
}

/// Takes every sample of `T` until a stop is requested; the sequence numbers skipped.
fn listen<T: RawSample>(l: &Listener) -> Result<u64, BusError> {
    let bus = Bus::open(&l.cell, "record")?;
    let sub = bus.subscriber::<T>(WaitStrategy::Block)?;
    // A fast topic's thread reports its progress.
    let fast = FAST.iter().position(|&name| name == T::NAME);
    let acks = match fast {
        Some(_) => Some(bus.publisher::<RecordAck>()?),
        None => None,
    };
    let _ = l.events.send(Event::Subscribed);
    let (mut last_seq, mut gaps) = (None::<u64>, 0u64);
    let mut take = |sample: T| -> Result<(), BusError> {
        let seq = sample.header().seq;
        if let Some(prev) = last_seq.filter(|p| seq > p.saturating_add(1)) {
            gaps += seq - prev - 1;
        }
        last_seq = Some(seq);
        let _ = l.events.send(Event::Sample(Taken {
            channel: l.channel,
            log_time_ns: l.clock.now_ns(),
            cell_time_ns: sample.header().time_ns,
            bytes: sample.as_bytes().to_vec(),
        }));
        if let (Some(i), Some(acks)) = (fast, &acks) {
            l.progress.0[i].fetch_max(sample.header().time_ns, Ordering::AcqRel);
            acks.send(&l.progress.ack())?;
        }
        Ok(())
    };
    loop {
        match sub.recv_timeout(Duration::from_millis(100)) {
            Ok(Some(sample)) => take(sample)?,
            Ok(None) => {}
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e),
        }
    }
    // What arrived while stopping.
    while let Ok(Some(sample)) = sub.try_recv() {
        take(sample)?;
    }
    Ok(gaps)
}

struct Layout;

impl TopicVisitor for Layout {
    type Output = TopicLayout;
    fn visit<T: RawSample + serde::Serialize>(self) -> TopicLayout {
        TopicLayout::of::<T>()
    }
}

/// The topics to record: those named, else every topic but the recorder's own acks.
fn topics_of(args: &Args) -> Vec<&str> {
    match args.topics.is_empty() {
        true => TOPIC_NAMES.iter().copied().filter(|&t| t != RecordAck::NAME).collect(),
        false => args.topics.iter().map(String::as_str).collect(),
    }
}

fn run(args: &Args, cell: &str) -> Result<(), String> {
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let topics = topics_of(args);
    let earlier = match args.restarted && args.out.exists() {
        true => earlier_recording(&args.out)?,
        false => None,
    };
    let mut writer = RecordingWriter::create(&args.out).map_err(|e| e.to_string())?;
    let clock = Clock {
        origin: Instant::now(),
        start_unix_ns: SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)),
    };
    let (events, received) = mpsc::channel();
    let progress = Arc::new(Progress::default());
    let mut threads = Vec::new();
    let mut channels = BTreeMap::new();
    for topic in &topics {
        let layout = visit_topic(topic, Layout).map_err(|e| e.to_string())?;
        let channel = writer.add_topic(&layout).map_err(|e| e.to_string())?;
        channels.insert(topic.to_string(), channel);
        let listener = Listener {
            cell: cell.into(),
            channel,
            clock,
            events: events.clone(),
            progress: progress.clone(),
        };
        threads.push(visit_topic(topic, listener).map_err(|e| e.to_string())?);
    }
    drop(events);
    // The samples come to this thread only, and only below: what was recorded before goes first.
    if let Some(r) = earlier {
        let (kept, passed) = carry_over(&mut writer, &r, &channels).map_err(|e| e.to_string())?;
        tracing::info!(
            kept,
            passed_over = passed,
            "the samples recorded before the restart are kept"
        );
    }
    // Kept open to the end: a subscriber that attaches late still gets the newest status.
    let bus = Bus::open(cell, "record").map_err(|e| e.to_string())?;
    let (mut subscribed, mut done) = (0, 0);
    let mut seq_gaps = BTreeMap::new();
    let mut samples = 0u64;
    let mut last_flush = Instant::now();
    let started = Instant::now();
    let mut failure = None;
    while done < topics.len() {
        match received.recv_timeout(Duration::from_millis(100)) {
            Ok(Event::Subscribed) => {
                subscribed += 1;
                if subscribed == topics.len() {
                    bus.announce(ProcessState::Ready).map_err(|e| e.to_string())?;
                    tracing::info!(cell, topics = topics.len(), out = %args.out.display(), "recorder ready");
                }
            }
            Ok(Event::Sample(t)) => {
                writer
                    .write(t.channel, t.log_time_ns, t.cell_time_ns, &t.bytes)
                    .map_err(|e| e.to_string())?;
                samples += 1;
            }
            Ok(Event::Done { topic, seq_gaps: g }) => {
                done += 1;
                seq_gaps.insert(topic, g);
            }
            Ok(Event::Failed(e)) => {
                done += 1;
                failure.get_or_insert(e);
                throwcell_bus::request_stop();
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
        if subscribed < topics.len() && started.elapsed() > Duration::from_secs(30) {
            throwcell_bus::request_stop();
            failure.get_or_insert_with(|| "the topics' subscribers did not start".to_string());
        }
        if last_flush.elapsed() > Duration::from_millis(500) {
            writer.flush().map_err(|e| e.to_string())?;
            last_flush = Instant::now();
        }
    }
    for t in threads {
        t.join().map_err(|_| "a recording thread panicked".to_string())?;
    }
    let mut entries = BTreeMap::from([("cell".to_string(), cell.to_string())]);
    for (topic, gaps) in &seq_gaps {
        tracing::info!(event = "recorded", topic = %topic, seq_gaps = gaps, "recorded");
        entries.insert(format!("seq_gaps/{topic}"), gaps.to_string());
    }
    writer.finish(entries).map_err(|e| e.to_string())?;
    tracing::info!(samples, out = %args.out.display(), "recording written");
    failure.map_or(Ok(()), Err)
}

/// What the recorder that died wrote to `path`, up to its last whole chunk. An unreadable file
/// is moved aside (to `<path>.unreadable`) rather than overwritten.
fn earlier_recording(path: &std::path::Path) -> Result<Option<Recording>, String> {
    match Recording::read(path) {
        Ok(r) => Ok(Some(r)),
        Err(e) => {
            let aside = path.with_extension("mcap.unreadable");
            std::fs::rename(path, &aside).map_err(|r| format!("cannot move {} aside: {r}", path.display()))?;
            tracing::warn!(error = %e, aside = %aside.display(), "the earlier recording cannot be read: moved aside");
            Ok(None)
        }
    }
}

/// Writes the samples of `earlier` to the channels of their topics; those of a topic not
/// recorded now, or of another size, are passed over. How many were kept and passed over.
fn carry_over(
    writer: &mut RecordingWriter,
    earlier: &Recording,
    channels: &BTreeMap<String, ChannelId>,
) -> Result<(u64, u64), throwcell_rundir::recording::RecordingError> {
    let (mut kept, mut passed) = (0, 0);
    for m in &earlier.messages {
        let channel = earlier.channels.get(m.channel).and_then(|c| channels.get(&c.topic));
        let Some(&channel) = channel else {
            passed += 1;
            continue;
        };
        match writer.write(channel, m.log_time_ns, m.publish_time_ns, &m.data) {
            Ok(()) => kept += 1,
            Err(throwcell_rundir::recording::RecordingError::SampleSize { .. }) => passed += 1,
            Err(e) => return Err(e),
        }
    }
    Ok((kept, passed))
}

fn main() -> ExitCode {
    main_of("throwcell-record", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    let cell = args.at.cell().map_err(Exit::bad_input)?;
    throwcell_telemetry::init("record", args.log.as_deref()).map_err(Exit::bad_input)?;
    run(&args, &cell).map_err(|e| {
        tracing::error!(error = %e, "recorder stopped");
        Exit::logged(throwcell_telemetry::exit::FAILED)
    })
}
