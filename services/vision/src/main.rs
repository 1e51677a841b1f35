//! `throwcell-vision`: fits each throw's flight from `camera/markers` and publishes the
//! measured z = (x, y, φ, ẏ) at the goal's time (from `throw/started`) on `throw/outcome`.
//! Which frames make a flight, and when it is over, is decided by [`Segmenter`] on the cell's
//! events and clock alone. After each frame it reads, vision says so on `camera/ack`, so that
//! the simulator in lock-step never sends faster than vision reads.
//!
//! A restarted vision is told the throws whose flight it lost (`--lost`): it reports each as
//! [`ThrowStatus::Lost`], and passes over their frames.

use clap::Parser;
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::time::Duration;
use throwcell_bus::topics::{CameraMarkers, FrameAck, Header, ProcessState, ThrowOutcome, ThrowStarted, ThrowStatus};
use throwcell_bus::{Bus, BusError, Publisher, Subscriber};
use throwcell_config::{CellConfig, Lying};
use throwcell_fit::{ClosedFlight, FitError, Segmenter};
use throwcell_process::{main_of, CommonArgs};

#[derive(Parser)]
#[command(name = "throwcell-vision", version, about = "Camera fitting of thrown parts")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Throws (their part ids) whose flight an earlier vision was measuring when it died.
    #[arg(long, value_delimiter = ',')]
    lost: Vec<u64>,
}

fn main() -> ExitCode {
    main_of("throwcell-vision", || {
        let args = Args::parse();
        let s = args.common.start("vision")?;
        run(&s.config, &s.cell, &args.lost).map_err(throwcell_process::failed("vision"))
    })
}

fn run(config: &CellConfig, cell_name: &str, lost: &[u64]) -> Result<(), BusError> {
    let bus = Bus::open(cell_name, "vision")?;
    let frames = bus.subscriber::<CameraMarkers>(config.bus.wait)?;
    let starts = bus.subscriber::<ThrowStarted>(config.bus.wait)?;
    let outcomes = bus.publisher::<ThrowOutcome>()?;
    let acks = bus.publisher::<FrameAck>()?;
    bus.announce(ProcessState::Ready)?;
    tracing::info!(cell = cell_name, markers = config.part.markers.len(), "vision ready");
    for &part in lost {
        tracing::warn!(event = "outcome", part, "flight lost to a restart: not measured");
        outcomes.send(&ThrowOutcome {
            header: Header::new(0, 0, part),
            status: ThrowStatus::Lost.code(),
            ..Default::default()
        })?;
    }
    // Each kind's markers lying each way on the arm (turned with it); a flight's are its
    // throw's (kind 0 as given until its start is read).
    let layouts: BTreeMap<Lying, Vec<[f64; 2]>> = config
        .lyings()
        .into_iter()
        .filter_map(|l| Some((l, config.lying_as(l).ok()?.0.markers)))
        .collect();
    let mut kinds: BTreeMap<u64, Lying> = BTreeMap::new();
    let mut segmenter = Segmenter::new();
    let mut closed = Vec::new();

    loop {
        let frame = match frames.recv_timeout(Duration::from_millis(20)) {
            Ok(f) => f,
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e),
        };
        // A throw's start is sent before any frame of its flight: read after the frame, it is
        // never missed.
        read_starts(&starts, &mut segmenter, &mut kinds)?;
        match frame {
            Some(f) => {
                let time = f.header.time_ns as f64 * 1e-9;
                let seen = f.valid_markers();
                let lying = kinds.get(&f.header.throw_id).copied().unwrap_or_default();
                let layout = layouts.get(&lying).map_or(&config.part.markers[..], |m| &m[..]);
                if !lost.contains(&f.header.throw_id) {
                    segmenter.frame(f.header.throw_id, time, layout, seen, &mut closed);
                }
                acks.send(&FrameAck {
                    header: Header::new(0, f.header.time_ns, f.header.throw_id),
                    frame: f.frame,
                })?;
            }
            None => outcomes.update_connections()?,
        }
        for flight in closed.drain(..) {
            publish(&outcomes, &flight, config)?;
        }
    }
    let _ = bus.announce(ProcessState::Stopping);
    tracing::info!("vision stopped");
    Ok(())
}

fn read_starts(
    starts: &Subscriber<ThrowStarted>,
    segmenter: &mut Segmenter,
    kinds: &mut BTreeMap<u64, Lying>,
) -> Result<(), BusError> {
    while let Some(s) = starts.try_recv()? {
        // Only the newest throws' kinds are needed: at most a few parts fly at once.
        while kinds.len() > 16 {
            kinds.pop_first();
        }
        kinds.insert(s.part_id, Lying::new(s.kind, s.presentation));
        segmenter.started(s.part_id, s.goal_ns as f64 * 1e-9)
    }
    Ok(())
}

fn publish(outcomes: &Publisher<ThrowOutcome>, closed: &ClosedFlight, config: &CellConfig) -> Result<(), BusError> {
    let part = closed.part;
    let goal_time = closed.goal_time.unwrap_or_else(|| {
        tracing::warn!(part, "no throw/started for this flight: measuring at its last frame");
        closed.last_time
    });
    let mut out = ThrowOutcome {
        header: Header::new(0, (goal_time * 1e9) as u64, part),
        samples: closed.flight.len() as u32,
        frames_received: closed.frames_received,
        ..Default::default()
    };
    match closed.flight.measure(goal_time, &config.vision) {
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
                x_dot = m.fit.vx,
                phi_dot = m.fit.omega,
                frames = closed.frames_received,
                samples = m.fit.samples,
                outliers = m.fit.outliers,
                residual_mm = m.fit.residual_pos * 1e3,
                noise_mm = m.fit.noise_sigma * 1e3,
                phi_sigma_deg = m.fit.sigma_at(goal_time)[2].to_degrees(),
                first_frame_ms = (m.fit.first_time - goal_time) * 1e3,
                last_frame_ms = (m.fit.last_time - goal_time) * 1e3,
                end = ?closed.end,
                "flight measured"
            );
        }
        Err(e) => {
            out.status = match e {
                FitError::TooFewSamples { .. } => ThrowStatus::TooFewSamples,
                FitError::NoTimeSpan => ThrowStatus::FitFailed,
            }
            .code();
            tracing::warn!(event = "outcome", part, frames = closed.frames_received, error = %e, "flight not measured");
        }
    }
    outcomes.send(&out)?;
    Ok(())
}
