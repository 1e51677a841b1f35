//! Bus latency: round trips of the cell's real samples between two processes.
//!
//! `cargo bench --bench bus_latency` sends an `ArmState` and waits for the `ArmCommand` that
//! answers it, as the simulator does with the servo in lock-step: over iceoryx2 with each wait
//! strategy (both ends wait the same way), over a blocking Unix domain socket with the same
//! payload bytes, and over a crossbeam channel between two threads of one process (the floor).
//! The echo side is this executable started again with `--echo …`. Variants run interleaved in
//! rounds, each round with a fresh echo process, so that load from elsewhere on the machine
//! hits them alike. Prints a table and writes `target/bench/bus_latency.json`.
//!
//! `-- --sweep` also times spin-then-block with other spin times; `-- --verbose` prints each
//! round's median; `-- --only KEY,KEY…` times only those variants (for profiling one of them)
//! and then checks no target. Where the scheduler puts the two processes (each on its own core,
//! or both on one) changes every figure; `taskset -c 0 target/release/deps/bus_latency-*
//! --bench` shows the one-core case.

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::process::{Child, Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Map, Value};
use throwcell_bus::topics::{ArmCommand, ArmMode, ArmState, Header};
use throwcell_bus::{remove_cell_files, Bus, RawSample, WaitStrategy};
use throwcell_fit::median;

const ROUNDS: usize = 10;
const TRIPS_PER_ROUND: usize = 10_000;
const WARM_UP_TRIPS: usize = 1_000;
const REPLY_TIMEOUT: Duration = Duration::from_secs(2);
/// The tick that tells an echo process to end.
const STOP_TICK: u64 = u64::MAX;

type BenchResult<T> = Result<T, String>;

/// One way of doing a round trip.
#[derive(Clone, Copy, PartialEq)]
enum Transport {
    Iceoryx2(WaitStrategy),
    Uds,
    Crossbeam,
}

impl Transport {
    fn key(self) -> String {
        match self {
            Transport::Iceoryx2(WaitStrategy::SpinThenBlock { spin_us })
                if spin_us != throwcell_bus::DEFAULT_SPIN_US =>
            {
                format!("iceoryx2_spin_then_block_{spin_us}us")
            }
            Transport::Iceoryx2(s) => format!("iceoryx2_{}", s.name()),
            Transport::Uds => "uds".into(),
            Transport::Crossbeam => "crossbeam".into(),
        }
    }
}

fn state(seq: u64) -> ArmState {
    ArmState {
        header: Header::new(seq, seq * 1_000_000, 1),
        tick: seq,
        theta: 0.364,
        theta_dot: 9.32,
        tau_applied: 1.25,
    }
}

/// The servo's answer: a command for the state's tick.
fn answer(s: &ArmState) -> ArmCommand {
    ArmCommand {
        header: Header::new(s.header.seq, s.header.time_ns, s.header.throw_id),
        tick: s.tick,
        tau: -0.5 * s.theta_dot,
        mode: ArmMode::Tracking.code(),
        _pad: 0,
        sent_mono_ns: 0,
    }
}

/// An echo process that is always ended: killed unless it exited by itself.
struct EchoChild(Child);

impl EchoChild {
    fn spawn(args: &[&str]) -> BenchResult<Self> {
        let exe = std::env::current_exe().map_err(|e| format!("current_exe: {e}"))?;
        Command::new(exe)
            .arg("--echo")
            .args(args)
            .stdin(Stdio::null())
            .spawn()
            .map(EchoChild)
            .map_err(|e| format!("spawning the echo process: {e}"))
    }

    /// Waits up to 2 s for the child to exit by itself.
    fn finish(mut self) -> BenchResult<()> {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(2) {
            match self.0.try_wait() {
                Ok(Some(status)) if status.success() => return Ok(()),
                Ok(Some(status)) => return Err(format!("echo process ended with {status}")),
                Ok(None) => std::thread::sleep(Duration::from_millis(5)),
                Err(e) => return Err(format!("waiting for the echo process: {e}")),
            }
        }
        Err("echo process did not end".into())
    }
}

impl Drop for EchoChild {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
        }
        let _ = self.0.wait();
    }
}

/// `trips` round trips over iceoryx2, both ends waiting with `strategy`; ns per trip.
fn iceoryx2_trips(cell: &str, strategy: WaitStrategy, trips: usize) -> BenchResult<Vec<u64>> {
    let bus = Bus::open(cell, "bench").map_err(|e| e.to_string())?;
    let states = bus.publisher::<ArmState>().map_err(|e| e.to_string())?;
    let commands = bus.subscriber::<ArmCommand>(strategy).map_err(|e| e.to_string())?;
    let child = EchoChild::spawn(&["iceoryx2", &strategy_arg(strategy), cell])?;

    // Until the echo process has attached, a state may go unanswered: ask again.
    let start = Instant::now();
    let mut seq = 0;
    'handshake: loop {
        if start.elapsed() > Duration::from_secs(10) {
            return Err("the echo process never answered".into());
        }
        seq += 1;
        states.send(&state(seq)).map_err(|e| e.to_string())?;
        let asked = Instant::now();
        while let Some(reply) = commands
            .recv_timeout(Duration::from_millis(20))
            .map_err(|e| e.to_string())?
        {
            if reply.tick == seq {
                break 'handshake;
            }
            if asked.elapsed() > Duration::from_millis(20) {
                break;
            }
        }
    }

    let mut times = Vec::with_capacity(trips);
    for i in 0..WARM_UP_TRIPS + trips {
        seq += 1;
        let out = state(seq);
        let t0 = Instant::now();
        states.send(&out).map_err(|e| e.to_string())?;
        loop {
            match commands.recv_timeout(REPLY_TIMEOUT).map_err(|e| e.to_string())? {
                Some(reply) if reply.tick == seq => break,
                Some(_) => continue,
                None => return Err(format!("no answer to tick {seq}")),
            }
        }
        if i >= WARM_UP_TRIPS {
            times.push(t0.elapsed().as_nanos() as u64);
        }
    }
    states.send(&state(STOP_TICK)).map_err(|e| e.to_string())?;
    child.finish()?;
    Ok(times)
}

/// The strategy as the echo process's argument (`WaitStrategy`'s `FromStr` form).
fn strategy_arg(strategy: WaitStrategy) -> String {
    match strategy {
        WaitStrategy::SpinThenBlock { spin_us } => format!("spin_then_block:{spin_us}"),
        other => other.name().to_string(),
    }
}

/// The echo side over iceoryx2: answers every state until the stop tick or 5 s of silence.
fn iceoryx2_echo(strategy: WaitStrategy, cell: &str) -> BenchResult<()> {
    let bus = Bus::open(cell, "echo").map_err(|e| e.to_string())?;
    let states = bus.subscriber::<ArmState>(strategy).map_err(|e| e.to_string())?;
    let commands = bus.publisher::<ArmCommand>().map_err(|e| e.to_string())?;
    while let Some(s) = states.recv_timeout(Duration::from_secs(5)).map_err(|e| e.to_string())? {
        if s.tick == STOP_TICK {
            return Ok(());
        }
        commands.send(&answer(&s)).map_err(|e| e.to_string())?;
    }
    Err("echo: no state for 5 s".into())
}

/// `trips` round trips over a Unix domain socket with the samples' bytes; ns per trip.
fn uds_trips(trips: usize) -> BenchResult<Vec<u64>> {
    let path = std::env::temp_dir().join(format!("throwcell-bench-{}.sock", std::process::id()));
    let _ = std::fs::remove_file(&path);
    let listener = UnixListener::bind(&path).map_err(|e| format!("bind {}: {e}", path.display()))?;
    let child = EchoChild::spawn(&["uds", &path.to_string_lossy()])?;
    let accepted = listener.accept();
    let _ = std::fs::remove_file(&path);
    let (mut stream, _) = accepted.map_err(|e| format!("accept: {e}"))?;
    stream
        .set_read_timeout(Some(REPLY_TIMEOUT))
        .map_err(|e| e.to_string())?;
    let mut reply = [0u8; size_of::<ArmCommand>()];
    let mut times = Vec::with_capacity(trips);
    for i in 0..WARM_UP_TRIPS + trips {
        let out = state(i as u64);
        let t0 = Instant::now();
        stream
            .write_all(out.as_bytes())
            .map_err(|e| format!("uds write: {e}"))?;
        stream.read_exact(&mut reply).map_err(|e| format!("uds read: {e}"))?;
        let command = ArmCommand::from_bytes(&reply).ok_or("uds: short answer")?;
        if command.tick != out.tick {
            return Err(format!("uds: answer for tick {} to tick {}", command.tick, out.tick));
        }
        if i >= WARM_UP_TRIPS {
            times.push(t0.elapsed().as_nanos() as u64);
        }
    }
    drop(stream);
    child.finish()?;
    Ok(times)
}

/// The echo side over a Unix domain socket: answers until the socket closes.
fn uds_echo(path: &str) -> BenchResult<()> {
    let mut stream = UnixStream::connect(path).map_err(|e| format!("connect {path}: {e}"))?;
    let mut buf = [0u8; size_of::<ArmState>()];
    loop {
        match stream.read_exact(&mut buf) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(()),
            Err(e) => return Err(format!("uds echo read: {e}")),
        }
        let s = ArmState::from_bytes(&buf).ok_or("uds echo: short state")?;
        stream
            .write_all(answer(&s).as_bytes())
            .map_err(|e| format!("uds echo write: {e}"))?;
    }
}

/// `trips` round trips over crossbeam channels between two threads; ns per trip.
fn crossbeam_trips(trips: usize) -> BenchResult<Vec<u64>> {
    let (state_tx, state_rx) = crossbeam::channel::bounded::<ArmState>(1);
    let (command_tx, command_rx) = crossbeam::channel::bounded::<ArmCommand>(1);
    let echo = std::thread::spawn(move || {
        while let Ok(s) = state_rx.recv() {
            if command_tx.send(answer(&s)).is_err() {
                break;
            }
        }
    });
    let mut times = Vec::with_capacity(trips);
    for i in 0..WARM_UP_TRIPS + trips {
        let out = state(i as u64);
        let t0 = Instant::now();
        state_tx.send(out).map_err(|_| "crossbeam: echo thread gone")?;
        let command = command_rx
            .recv_timeout(REPLY_TIMEOUT)
            .map_err(|e| format!("crossbeam: {e}"))?;
        if command.tick != out.tick {
            return Err("crossbeam: answer to another tick".into());
        }
        if i >= WARM_UP_TRIPS {
            times.push(t0.elapsed().as_nanos() as u64);
        }
    }
    drop(state_tx);
    echo.join().map_err(|_| "crossbeam: echo thread panicked")?;
    Ok(times)
}

fn trips(transport: Transport, cell: &str, n: usize) -> BenchResult<Vec<u64>> {
    match transport {
        Transport::Iceoryx2(strategy) => iceoryx2_trips(cell, strategy, n),
        Transport::Uds => uds_trips(n),
        Transport::Crossbeam => crossbeam_trips(n),
    }
}

/// Percentiles of round-trip times (ns in, µs out).
struct Stats {
    p50: f64,
    p90: f64,
    p99: f64,
    p999: f64,
    max: f64,
    n: usize,
}

impl Stats {
    fn of(mut ns: Vec<u64>) -> Stats {
        ns.sort_unstable();
        let at = |q: f64| ns[((q * ns.len() as f64) as usize).min(ns.len() - 1)] as f64 / 1000.0;
        Stats {
            p50: at(0.50),
            p90: at(0.90),
            p99: at(0.99),
            p999: at(0.999),
            max: *ns.last().unwrap_or(&0) as f64 / 1000.0,
            n: ns.len(),
        }
    }

    fn json(&self) -> Value {
        let r = |v: f64| (v * 1000.0).round() / 1000.0;
        json!({
            "p50_us": r(self.p50), "p90_us": r(self.p90), "p99_us": r(self.p99),
            "p999_us": r(self.p999), "max_us": r(self.max), "round_trips": self.n,
        })
    }
}

/// The variants to time: every wait strategy, the socket and the channel, with `sweep` other
/// spin times, and with `only` just those keys.
fn transports(sweep: bool, only: Option<&str>) -> BenchResult<Vec<Transport>> {
    let mut transports = vec![
        Transport::Iceoryx2(WaitStrategy::Spin),
        Transport::Iceoryx2(WaitStrategy::Block),
        Transport::Iceoryx2(WaitStrategy::default()),
        Transport::Uds,
        Transport::Crossbeam,
    ];
    if sweep {
        for spin_us in [5, 20, 50, 200, 500] {
            transports.push(Transport::Iceoryx2(WaitStrategy::SpinThenBlock { spin_us }));
        }
    }
    if let Some(only) = only {
        let keys: Vec<&str> = only.split(',').collect();
        if let Some(unknown) = keys.iter().find(|k| !transports.iter().any(|t| t.key() == **k)) {
            let known: Vec<String> = transports.iter().map(|t| t.key()).collect();
            return Err(format!(
                "--only: no variant {unknown:?}; there are {}",
                known.join(", ")
            ));
        }
        transports.retain(|t| keys.contains(&t.key().as_str()));
    }
    Ok(transports)
}

/// The round-trip times (ns) of each transport over [`ROUNDS`] rounds, interleaved; the cell's
/// bus files are removed afterwards, whatever happened.
fn measure(transports: &[Transport], verbose: bool) -> BenchResult<Vec<Vec<u64>>> {
    let cell = format!("bench-{}", std::process::id());
    let mut times: Vec<Vec<u64>> = vec![Vec::new(); transports.len()];
    let result = (|| -> BenchResult<()> {
        for round in 0..ROUNDS {
            // Rotate the order each round: no variant always runs first or last.
            for k in 0..transports.len() {
                let i = (k + round) % transports.len();
                let mut block = trips(transports[i], &cell, TRIPS_PER_ROUND)?;
                if verbose {
                    let us: Vec<f64> = block.iter().map(|&ns| ns as f64 / 1e3).collect();
                    eprintln!(
                        "  round {round} {:<32} p50 {:>7.2} µs",
                        transports[i].key(),
                        median(&us).unwrap_or(f64::NAN)
                    );
                }
                times[i].append(&mut block);
            }
            eprintln!("round {}/{ROUNDS} done", round + 1);
        }
        Ok(())
    })();
    let _ = remove_cell_files(&cell);
    result.map(|()| times)
}

/// Prints the table; returns each transport's figures by key, and its statistics.
fn report(transports: &[Transport], times: Vec<Vec<u64>>) -> (Map<String, Value>, Vec<(Transport, Stats)>) {
    println!("\nround trip ArmState → ArmCommand, two processes (crossbeam: two threads), µs");
    println!(
        "{:<34} {:>8} {:>8} {:>8} {:>8} {:>9} {:>8}",
        "transport", "p50", "p90", "p99", "p99.9", "max", "trips"
    );
    let mut report = Map::new();
    let mut stats = Vec::new();
    for (t, ns) in transports.iter().zip(times) {
        let s = Stats::of(ns);
        println!(
            "{:<34} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>9.1} {:>8}",
            t.key(),
            s.p50,
            s.p90,
            s.p99,
            s.p999,
            s.max,
            s.n
        );
        report.insert(t.key(), s.json());
        stats.push((*t, s));
    }
    (report, stats)
}

/// Prints whether the default strategy beats the socket and spinning stays near the channel.
fn check_targets(stats: &[(Transport, Stats)]) -> BenchResult<()> {
    let default_key = Transport::Iceoryx2(WaitStrategy::default()).key();
    let find = |t: Transport| {
        stats
            .iter()
            .find(|(x, _)| *x == t)
            .map(|(_, s)| s)
            .ok_or("missing variant")
    };
    let default = find(Transport::Iceoryx2(WaitStrategy::default()))?;
    let uds = find(Transport::Uds)?;
    let spin = find(Transport::Iceoryx2(WaitStrategy::Spin))?;
    let crossbeam = find(Transport::Crossbeam)?;
    let met = |ok: bool| if ok { "met" } else { "NOT met" };
    println!(
        "\ntarget: default ({default_key}) p50 {:.2} ≤ uds p50 {:.2} and p99 {:.2} ≤ uds p99 {:.2}: {}",
        default.p50,
        uds.p50,
        default.p99,
        uds.p99,
        met(default.p50 <= uds.p50 && default.p99 <= uds.p99)
    );
    println!(
        "target: spin p50 {:.2} ≤ 2 × crossbeam p50 {:.2}: {}",
        spin.p50,
        crossbeam.p50,
        met(spin.p50 <= 2.0 * crossbeam.p50)
    );
    Ok(())
}

fn run(sweep: bool, verbose: bool, only: Option<&str>) -> BenchResult<()> {
    let transports = transports(sweep, only)?;
    let times = measure(&transports, verbose)?;
    let (mut report, stats) = report(&transports, times);
    if only.is_some() {
        return Ok(());
    }
    let default_key = Transport::Iceoryx2(WaitStrategy::default()).key();
    report.insert("default".into(), Value::String(default_key));
    check_targets(&stats)?;

    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/target/bench");
    std::fs::create_dir_all(dir).map_err(|e| format!("{dir}: {e}"))?;
    let path = format!("{dir}/bus_latency.json");
    let text = serde_json::to_string_pretty(&Value::Object(report)).map_err(|e| e.to_string())?;
    std::fs::write(&path, text + "\n").map_err(|e| format!("{path}: {e}"))?;
    println!("wrote {path}");
    Ok(())
}

fn echo(args: &[String]) -> BenchResult<()> {
    match args {
        [kind, strategy, cell] if kind == "iceoryx2" => iceoryx2_echo(strategy.parse()?, cell),
        [kind, path] if kind == "uds" => uds_echo(path),
        _ => Err(format!(
            "usage: --echo iceoryx2 <strategy> <cell> | --echo uds <path>, got {args:?}"
        )),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.iter().position(|a| a == "--echo") {
        Some(i) => echo(&args[i + 1..]),
        None => {
            let only = args.iter().position(|a| a == "--only").map(|i| {
                args.get(i + 1)
                    .map(String::as_str)
                    .ok_or("--only needs a list of variants")
            });
            match only.transpose() {
                Ok(only) => run(
                    args.iter().any(|a| a == "--sweep"),
                    args.iter().any(|a| a == "--verbose"),
                    only,
                ),
                Err(e) => Err(e.to_string()),
            }
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bus_latency: {e}");
            ExitCode::FAILURE
        }
    }
}
