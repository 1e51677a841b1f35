//! `throwcell-servo`: the 1 kHz servo loop. Reads `arm/state`, answers every sample with an
//! `arm/command` (read → update → write); takes plans from `plan/trajectory`, moves the arm to
//! each plan's start, asks the feeder for the part (`arm/load`), announces the throw
//! (`throw/started`) and executes it. The control law lives in `throwcell-control`.

mod throws;

use clap::Parser;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{ArmCommand, ArmMode, ArmState, CellStatus, Header, PlanTrajectory, ProcessState};
use throwcell_bus::{Bus, BusError, Topic};
use throwcell_config::CellConfig;
use throwcell_control::{Mode, Servo};
use throwcell_process::CommonArgs;

#[derive(Parser)]
#[command(name = "throwcell-servo", version, about = "The throwing arm's servo loop")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// The arm runs on a wall clock: arm/state older than a few ticks is stale.
    #[arg(long)]
    realtime: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match args.common.start("servo") {
        Ok(s) => throwcell_process::finish("servo", run(&s.config, &s.cell, args.realtime)),
        Err(code) => code,
    }
}

fn run(config: &CellConfig, cell_name: &str, realtime: bool) -> Result<(), String> {
    let cell = config.cell().map_err(|e| e.to_string())?;
    serve(config, cell, cell_name, realtime).map_err(|e| e.to_string())
}

fn serve(config: &CellConfig, cell: throwcell_model::Cell, cell_name: &str, realtime: bool) -> Result<(), BusError> {
    let bus = Bus::open(cell_name, "servo")?;
    let states = bus.subscriber::<ArmState>(config.bus.wait)?;
    let plans = bus.subscriber::<PlanTrajectory>(config.bus.wait)?;
    let commands = bus.publisher::<ArmCommand>()?;
    let status = bus.publisher::<CellStatus>()?;
    let mut throws = throws::Throws::new(&bus, cell.clone())?;
    let mut servo = Servo::new(cell, config.servo);
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "servo", ProcessState::Ready) {
        status.send(&s)?;
    }
    tracing::info!(cell = cell_name, realtime, "servo ready");
    // Stale input: a few ticks on a wall clock; in lock-step only a stalled simulator.
    let stale_after = if realtime {
        Duration::from_millis(5)
    } else {
        Duration::from_secs(1)
    };
    let (mut ticks, mut stale_events, mut last) = (0u64, 0u64, Instant::now());
    let mut last_state: Option<ArmState> = None;
    loop {
        while let Some(plan) = plans.try_recv()? {
            throws.offer(plan);
        }
        let state = match states.recv_timeout(Duration::from_millis(1)) {
            Ok(Some(s)) => s,
            Ok(None) => {
                if let Some(s) = last_state.filter(|_| last.elapsed() > stale_after && !servo.is_idle()) {
                    stale_events += 1;
                    let c = servo.stale(s.theta, s.theta_dot);
                    tracing::warn!(
                        ticks_missed = last.elapsed().as_millis() as u64,
                        "arm/state is stale: safe stop"
                    );
                    commands.send(&ArmCommand {
                        header: Header::new(ticks, s.header.time_ns, 0),
                        tick: s.tick,
                        tau: c.tau,
                        mode: arm_mode(c.mode).code(),
                        _pad: 0,
                    })?;
                    last = Instant::now();
                }
                continue;
            }
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e),
        };
        last = Instant::now();
        if let Err(e) = state.validate() {
            tracing::warn!(error = %e, "bad arm/state sample");
            continue;
        }
        let now = state.header.time_ns as f64 * 1e-9;
        let throw_id = throws.step(&mut servo, now, &state)?;
        let c = servo.update(now, state.theta, state.theta_dot);
        ticks += 1;
        if ticks % 64 == 0 {
            throws.update_connections()?;
        }
        commands.send(&ArmCommand {
            header: Header::new(ticks, state.header.time_ns, throw_id),
            tick: state.tick,
            tau: c.tau,
            mode: arm_mode(c.mode).code(),
            _pad: 0,
        })?;
        last_state = Some(state);
    }
    tracing::info!(
        event = "servo_stats",
        ticks,
        stale_events,
        throws = servo.throws_done(),
        "servo stopped"
    );
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "servo", ProcessState::Stopping) {
        let _ = status.send(&s);
    }
    Ok(())
}

/// The servo's mode as the bus spells it.
fn arm_mode(m: Mode) -> ArmMode {
    match m {
        Mode::Holding => ArmMode::Hold,
        Mode::Tracking => ArmMode::Tracking,
        Mode::Braking => ArmMode::Braking,
        Mode::Returning => ArmMode::Returning,
        Mode::SafeStop => ArmMode::SafeStop,
    }
}
