//! `throwcell-foxglove`: a live view of a running cell in Foxglove. Joins the cell's bus as an
//! onlooker on every topic (the cell never waits for it and may drop samples for it when it
//! falls behind), tails the run's logs, and serves what `throwcell_foxglove::Bridge` makes of
//! them over the Foxglove WebSocket protocol. It ends when the cell ends (no other process is
//! left on `cell/status`) or on SIGINT/SIGTERM. An address in use, or a cell that is not
//! running: exit code 2.

use clap::Parser;
use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{Context, WebSocketServer};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use throwcell_bus::topics::*;
use throwcell_bus::{Bus, BusError, Subscriber, Topic, WaitStrategy};
use throwcell_foxglove::{Bridge, Geometry, Sample};
use throwcell_rundir::logline::LogTail;
use throwcell_rundir::RunDir;
use throwcell_telemetry::exit::{main_of, Exit};

#[derive(Parser)]
#[command(
    name = "throwcell-foxglove",
    version,
    about = "Serves a live view of a running cell to Foxglove (WebSocket)"
)]
struct Args {
    #[command(flatten)]
    at: throwcell_rundir::CellArgs,
    /// Where to listen, HOST:PORT (port 0: any free one, printed).
    #[arg(long, default_value = "127.0.0.1:8765")]
    addr: SocketAddr,
    /// The cell configuration (default: the run directory's cell.toml, else the built-in cell).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write this file once the server listens (with --wait-client: once a client subscribed).
    #[arg(long)]
    ready_file: Option<PathBuf>,
    /// Write --ready-file only once a client has subscribed to a channel.
    #[arg(long)]
    wait_client: bool,
    /// Write JSON-lines logs here.
    #[arg(long)]
    log: Option<PathBuf>,
}

/// Notes the first subscription of any client.
#[derive(Default)]
struct Subscribed(AtomicBool);

impl ServerListener for Subscribed {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.store(true, Ordering::Release);
    }
}

/// Something to take samples off: a topic's onlooker.
trait Poll {
    fn poll(&self, out: &mut Vec<Sample>) -> Result<(), BusError>;
}

impl<T: Topic + Into<Sample>> Poll for Subscriber<T> {
    fn poll(&self, out: &mut Vec<Sample>) -> Result<(), BusError> {
        while let Some(s) = self.try_recv()? {
            out.push(s.into());
        }
        Ok(())
    }
}

/// An onlooker on every topic.
fn onlookers(bus: &Bus) -> Result<Vec<Box<dyn Poll>>, BusError> {
    macro_rules! each {
        ($($ty:ty),*) => {
            vec![$(Box::new(bus.onlooker::<$ty>(WaitStrategy::Spin)?) as Box<dyn Poll>),*]
        };
    }
    Ok(throwcell_bus::with_topics!(each))
}

/// Whether a process other than this one is on `cell/status`: the cell is running.
fn cell_running(bus: &Bus) -> bool {
    let me = i32::try_from(std::process::id()).unwrap_or(0);
    match bus.peers::<CellStatus>() {
        Ok(Some(peers)) => peers.publishers.iter().chain(&peers.subscribers).any(|p| p.pid != me),
        Ok(None) => false,
        Err(_) => true,
    }
}

fn main() -> ExitCode {
    main_of("throwcell-foxglove", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    throwcell_telemetry::init("foxglove", args.log.as_deref()).map_err(Exit::failed)?;
    let cell = args.at.cell().map_err(Exit::bad_input)?;
    let run = args.at.run_dir.clone().map(RunDir::new);
    if throwcell_bus::cell_files(&cell).map_err(Exit::bad_input)?.is_empty() {
        return Err(Exit::bad_input(format!("no cell {cell:?} is running")));
    }
    let config_path = args
        .config
        .clone()
        .or_else(|| run.as_ref().map(RunDir::config).filter(|p| p.exists()));
    let config = throwcell_process::load_config(config_path.as_deref()).map_err(Exit::bad_input)?;
    let geo = Geometry::from_config(&config).map_err(Exit::bad_input)?;
    let bus = Bus::open(&cell, "foxglove").map_err(Exit::failed)?;
    let ctx = Context::new();
    let subscribed = Arc::new(Subscribed::default());
    let server = WebSocketServer::new()
        .name(format!("throwcell {cell}"))
        .bind(args.addr.ip().to_string(), args.addr.port())
        .capabilities([Capability::Time])
        .message_backlog_size(BACKLOG)
        .listener(subscribed.clone())
        .context(&ctx)
        .start_blocking()
        .map_err(|e| Exit::bad_input(format!("cannot listen on {}: {e}", args.addr)))?;
    println!("listening on ws://{}:{}", args.addr.ip(), server.port());
    let mut bridge = Bridge::new(&ctx, geo);
    let ports = onlookers(&bus).map_err(Exit::failed)?;
    let ready = Ready {
        file: args.ready_file.clone(),
        wait_client: args.wait_client,
        subscribed,
        written: false,
    };
    let logs = run.as_ref().map(RunDir::logs);
    let result = serve(&bus, &ports, &mut bridge, &server, logs.as_deref(), ready);
    if server.client_count() > 0 {
        // What the clients' queues still hold goes out before the server stops.
        std::thread::sleep(LINGER);
    }
    let _ = server.stop();
    result
}

/// Messages the server queues for a client that reads slower than the cell sends; past them
/// the oldest are dropped (a lock-step cell sends some 5,000 a second of cell time).
const BACKLOG: usize = 1 << 16;
/// How long the server goes on after the cell ended, for the clients' queues to empty.
const LINGER: Duration = Duration::from_secs(1);

/// How long a cell whose files exist may show no process before the bridge gives up.
const NO_CELL_AFTER: Duration = Duration::from_secs(10);

/// The ready file, written once.
struct Ready {
    file: Option<PathBuf>,
    wait_client: bool,
    subscribed: Arc<Subscribed>,
    written: bool,
}

impl Ready {
    fn check(&mut self) -> Result<(), Exit> {
        if self.written || (self.wait_client && !self.subscribed.0.load(Ordering::Acquire)) {
            return Ok(());
        }
        self.written = true;
        match &self.file {
            Some(f) => RunDir::write_whole(f, "ready\n").map_err(Exit::failed),
            None => Ok(()),
        }
    }
}

/// Takes samples and log lines until the cell ends or a stop is requested.
fn serve(
    bus: &Bus,
    ports: &[Box<dyn Poll>],
    bridge: &mut Bridge,
    server: &foxglove::WebSocketServerHandle,
    logs: Option<&Path>,
    mut ready: Ready,
) -> Result<(), Exit> {
    let mut tail = LogTail::default();
    let started = Instant::now();
    let (mut seen_cell, mut last_look) = (false, started);
    let mut newest_ns = 0u64;
    let mut batch = Vec::new();
    while !throwcell_bus::stop_requested() {
        ready.check()?;
        for p in ports {
            p.poll(&mut batch).map_err(Exit::failed)?;
        }
        batch.sort_by_key(Sample::time_ns);
        for s in batch.drain(..) {
            newest_ns = newest_ns.max(s.time_ns());
            bridge.take(&s);
        }
        if last_look.elapsed() >= Duration::from_millis(200) {
            last_look = Instant::now();
            server.broadcast_time(newest_ns);
            for line in logs.and_then(|d| tail.poll(d).ok()).unwrap_or_default() {
                bridge.log_line(&line, newest_ns);
            }
            match cell_running(bus) {
                true => seen_cell = true,
                false if seen_cell => break,
                false if started.elapsed() > NO_CELL_AFTER => {
                    return Err(Exit::bad_input("no process of the cell is running"));
                }
                false => {}
            }
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    tracing::info!("the cell ended");
    Ok(())
}
