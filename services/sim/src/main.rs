//! `throwcell-sim`: stands where the arm, the camera and the conveyor would. Each tick it
//! publishes `arm/state`, takes the servo's `arm/command` for that tick (lock-step: it waits
//! for it; real-time: until the tick's deadline, else the previous command holds and a miss is
//! counted) and steps the plant. It places parts on the arm when `arm/load` asks, publishes
//! the camera's `camera/markers` while a part flies, announces parts on `conveyor/part`, and
//! reports where each part truly landed on `cell/landing`.

mod cell;
mod lockstep;

use clap::Parser;
use std::process::ExitCode;
use throwcell_plant::PlantParams;
use throwcell_process::CommonArgs;

#[derive(Parser)]
#[command(name = "throwcell-sim", version, about = "The simulated throwing cell")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Step on a 1 kHz wall clock instead of lock-step with the servo.
    #[arg(long)]
    realtime: bool,
    /// Random seed of the plant's noise (overrides sim.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Parts the conveyor brings, one after the other.
    #[arg(long, default_value_t = 1)]
    parts: u64,
    /// A recorder records the run: in lock-step, wait for its `record/ack` so that it misses
    /// no sample.
    #[arg(long)]
    recorder: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let started = match args.common.start("sim") {
        Ok(s) => s,
        Err(code) => return code,
    };
    let config = &started.config;
    let params = match PlantParams::from_sim_table(&config.sim, &config.part.markers, args.seed) {
        Ok(p) => p,
        Err(e) => {
            let message = format!("sim: {e}");
            tracing::error!(%message, "bad [sim] configuration");
            return ExitCode::from(throwcell_process::EXIT_BAD_INPUT);
        }
    };
    let options = cell::Options {
        realtime: args.realtime,
        parts: args.parts,
        home: config.servo.home,
        wait: config.bus.wait,
        recorder: args.recorder,
    };
    throwcell_process::finish("simulator", cell::run(&started.cell, params, options))
}
