//! `throwcell-sim`: stands where the arm, the camera and the conveyor would. Each tick it
//! publishes `arm/state`, takes the servo's `arm/command` for that tick (lock-step: it waits
//! for it; real-time: until the tick's deadline, else the previous command holds and a miss is
//! counted, the clock starting with the servo's first answer) and steps the plant. It places
//! parts on the arm when `arm/load` asks, publishes the camera's `camera/markers` while a part
//! flies, announces parts on `conveyor/part`, and reports where each part truly landed on
//! `cell/landing`. The cell itself is [`throwcell_simcell::SimCell`]; this process wires it to
//! the bus and the clock.

mod cell;
mod lockstep;

use clap::Parser;
use std::process::ExitCode;
use throwcell_process::{main_of, CommonArgs, Exit};
use throwcell_simcell::{Resumed, Scenario, Setup, SimCell};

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
    /// The sort scenario's cell: `[sort]`'s pallets, each nest a pocket that seats the part at
    /// its goal, in place of `[sim]`'s nests.
    #[arg(long, conflicts_with = "assemble")]
    sort: bool,
    /// The assemble scenario's cell: `[assemble]`'s base fixed on its stand, each step a site
    /// on the stack; the conveyor brings the steps' kinds in their order, over and over.
    #[arg(long)]
    assemble: bool,
    /// Go on with the sort journalled in FILE after the whole cell stopped (see
    /// [`throwcell_simcell::Resumed`]).
    #[arg(long, requires = "sort", value_name = "FILE")]
    resume_from: Option<std::path::PathBuf>,
}

fn main() -> ExitCode {
    main_of("throwcell-sim", try_main)
}

fn try_main() -> Result<(), Exit> {
    let args = Args::parse();
    let mut started = args.common.start("sim")?;
    let config = &started.config;
    let scenario = match (args.sort, args.assemble) {
        (true, _) => Scenario::Sort,
        (_, true) => Scenario::Assemble,
        _ => Scenario::Throw,
    };
    let resumed = args.resume_from.as_deref().map(|path| {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Resumed::from_journal(config, &text).map_err(|e| format!("{}: {e}", path.display()))
    });
    let built = Setup::from_config(config, scenario, args.parts, args.seed).map_err(|e| e.to_string());
    let (params, setup, resumed) = match (built, resumed.transpose()) {
        (Ok((params, setup)), Ok(resumed)) => (params, setup, resumed),
        (Err(message), _) | (_, Err(message)) => return Err(throwcell_process::bad_input(message)),
    };
    let options = cell::Options {
        realtime: args.realtime,
        parts: args.parts,
        wait: config.bus.wait,
        recorder: args.recorder,
        resumed,
        stats: started.stats.take(),
    };
    SimCell::new(&params, setup)
        .map_err(|e| e.to_string())
        .and_then(|mut sim| cell::serve(&started.cell, &mut sim, options).map_err(|e| e.to_string()))
        .map_err(throwcell_process::failed("simulator"))
}
