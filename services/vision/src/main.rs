//! `throwcell-vision`: fits each throw's flight from `camera/markers` and publishes the
//! measured z = (x, y, φ, ẏ) at the goal's time (from `throw/started`) on `throw/outcome`.
//! A flight ends with the first frame that sees no marker, or after a quiet spell.

use clap::Parser;
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{CameraMarkers, CellStatus, Header, ProcessState, ThrowOutcome, ThrowStarted, ThrowStatus};
use throwcell_bus::{Bus, BusError, Publisher, Topic};
use throwcell_config::CellConfig;
use throwcell_fit::{FitError, Flight};
use throwcell_process::CommonArgs;

#[derive(Parser)]
#[command(name = "throwcell-vision", version, about = "Camera fitting of thrown parts")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
}

/// Wall time without frames after which an open flight is fitted anyway.
const QUIET: Duration = Duration::from_millis(300);

struct Open {
    flight: Flight,
    last_frame: Instant,
    last_time: f64,
}

fn main() -> ExitCode {
    match Args::parse().common.start("vision") {
        Ok(s) => throwcell_process::finish("vision", run(&s.config, &s.cell)),
        Err(code) => code,
    }
}

fn run(config: &CellConfig, cell_name: &str) -> Result<(), BusError> {
    let bus = Bus::open(cell_name, "vision")?;
    let frames = bus.subscriber::<CameraMarkers>(config.bus.wait)?;
    let starts = bus.subscriber::<ThrowStarted>(config.bus.wait)?;
    let outcomes = bus.publisher::<ThrowOutcome>()?;
    let status = bus.publisher::<CellStatus>()?;
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "vision", ProcessState::Ready) {
        status.send(&s)?;
    }
    tracing::info!(cell = cell_name, markers = config.part.markers.len(), "vision ready");
    let layout = &config.part.markers;
    let mut goal_times: BTreeMap<u64, f64> = BTreeMap::new();
    let mut open: BTreeMap<u64, Open> = BTreeMap::new();
    let mut seq = 0;
    loop {
        while let Some(s) = starts.try_recv()? {
            goal_times.insert(s.part_id, s.goal_ns as f64 * 1e-9);
        }
        let frame = match frames.recv_timeout(Duration::from_millis(20)) {
            Ok(None) => {
                outcomes.update_connections()?;
                None
            }
            Ok(f) => f,
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e),
        };
        if let Some(f) = frame {
            let id = f.header.throw_id;
            let time = f.header.time_ns as f64 * 1e-9;
            let markers = if f.validate().is_ok() { f.valid_markers() } else { None };
            match markers {
                Some(seen) if !seen.is_empty() && id != 0 => {
                    let o = open.entry(id).or_insert_with(|| Open {
                        flight: Flight::new(),
                        last_frame: Instant::now(),
                        last_time: time,
                    });
                    o.flight.push(time, layout, seen);
                    o.last_frame = Instant::now();
                    o.last_time = time;
                }
                _ => {
                    // A frame without markers ends the flight of its throw.
                    if let Some(o) = open.remove(&id) {
                        seq += 1;
                        publish(&outcomes, seq, id, &o, goal_times.remove(&id), config)?;
                    }
                }
            }
        }
        let quiet: Vec<u64> = open
            .iter()
            .filter(|(_, o)| o.last_frame.elapsed() > QUIET)
            .map(|(id, _)| *id)
            .collect();
        for id in quiet {
            if let Some(o) = open.remove(&id) {
                seq += 1;
                publish(&outcomes, seq, id, &o, goal_times.remove(&id), config)?;
            }
        }
    }
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "vision", ProcessState::Stopping) {
        let _ = status.send(&s);
    }
    tracing::info!("vision stopped");
    Ok(())
}

fn publish(
    outcomes: &Publisher<ThrowOutcome>,
    seq: u64,
    part: u64,
    open: &Open,
    goal_time: Option<f64>,
    config: &CellConfig,
) -> Result<(), BusError> {
    let goal_time = goal_time.unwrap_or_else(|| {
        tracing::warn!(part, "no throw/started for this flight: measuring at its last frame");
        open.last_time
    });
    let mut out = ThrowOutcome {
        header: Header::new(seq, (goal_time * 1e9) as u64, part),
        samples: open.flight.len() as u32,
        ..Default::default()
    };
    match open.flight.measure(goal_time, &config.vision) {
        Ok(m) => {
            out.z = m.z;
            out.residual_pos = m.fit.residual_pos;
            out.residual_phi = m.fit.residual_phi;
            out.samples = m.fit.samples as u32;
            out.status = ThrowStatus::Fitted.code();
            tracing::info!(
                event = "outcome",
                part,
                x = m.z[0],
                y = m.z[1],
                phi_deg = m.z[2].to_degrees(),
                y_dot = m.z[3],
                samples = m.fit.samples,
                outliers = m.fit.outliers,
                residual_mm = m.fit.residual_pos * 1e3,
                "flight measured"
            );
        }
        Err(e) => {
            out.status = match e {
                FitError::TooFewSamples { .. } => ThrowStatus::TooFewSamples,
                FitError::NoTimeSpan => ThrowStatus::FitFailed,
            }
            .code();
            tracing::warn!(event = "outcome", part, error = %e, "flight not measured");
        }
    }
    outcomes.send(&out)?;
    Ok(())
}
