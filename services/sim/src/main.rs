//! `throwcell-sim`: stands where the arm, the camera and the conveyor would. Each tick it
//! publishes `arm/state`, takes the servo's `arm/command` for that tick (lock-step: it waits
//! for it; real-time: until the tick's deadline, else the previous command holds and a miss is
//! counted) and steps the plant. It places parts on the arm when `arm/load` asks, publishes
//! the camera's `camera/markers` while a part flies, announces parts on `conveyor/part`, and
//! reports where each part truly landed on `cell/landing`.

mod cell;
mod lockstep;

use clap::Parser;
use std::collections::BTreeMap;
use std::process::ExitCode;
use throwcell_config::CellConfig;
use throwcell_plant::{NestParams, PalletParams, PartParams, PlantParams, Presentation};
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
    /// The sort scenario's cell: `[sort]`'s pallets, each nest a pocket that seats the part at
    /// its goal, in place of `[sim]`'s nests.
    #[arg(long)]
    sort: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let started = match args.common.start("sim") {
        Ok(s) => s,
        Err(code) => return code,
    };
    let config = &started.config;
    let mut params = match PlantParams::from_sim_table(&config.sim, &config.part.markers, args.seed) {
        Ok(p) => p,
        Err(e) => {
            let message = format!("sim: {e}");
            tracing::error!(%message, "bad [sim] configuration");
            return ExitCode::from(throwcell_process::EXIT_BAD_INPUT);
        }
    };
    let (mut nests, mut ids) = (BTreeMap::new(), Vec::new());
    if args.sort {
        match pallets(config, &params.part) {
            Ok((pallets, index, pallet_ids)) => {
                params.nests.clear();
                params.pallets = pallets;
                nests = index;
                ids = pallet_ids;
            }
            Err(message) => {
                tracing::error!(%message, "bad [sort] layout");
                eprintln!("throwcell-sim: {message}");
                return ExitCode::from(throwcell_process::EXIT_BAD_INPUT);
            }
        }
    }
    let options = cell::Options {
        realtime: args.realtime,
        parts: args.parts,
        home: config.servo.home,
        wait: config.bus.wait,
        recorder: args.recorder,
        nests,
        pallets: ids,
        swap_time: config.sort.swap_time,
    };
    throwcell_process::finish("simulator", cell::run(&started.cell, params, options))
}

/// The plant's pallets and nests: each pallet's id and nest ids, in the plant's order.
type PalletIds = Vec<(u32, Vec<u32>)>;

/// The plant's pallets for `[sort]`'s layout, each nest a pocket seating `part` at its goal,
/// the plant's flat index of each nest id (pallets and nests in the layout's id order), and
/// each pallet's id and nest ids in that order.
fn pallets(
    config: &CellConfig,
    part: &PartParams,
) -> Result<(Vec<PalletParams>, BTreeMap<u32, usize>, PalletIds), String> {
    let mut layout = config.layout().map_err(|e| e.to_string())?;
    layout.pallets.sort_by_key(|p| p.id);
    let (mut pallets, mut index) = (Vec::new(), BTreeMap::new());
    let ids = layout
        .pallets
        .iter()
        .map(|p| {
            let mut nests: Vec<u32> = p.nests.iter().map(|n| n.id).collect();
            nests.sort();
            (p.id, nests)
        })
        .collect();
    for p in &mut layout.pallets {
        p.nests.sort_by_key(|n| n.id);
        let mut nests = Vec::new();
        for n in &p.nests {
            let nest = NestParams::seated(n.pose, part, Presentation::Upright)
                .map_err(|e| format!("sort: pallet {}, nest {}: {e}", p.id, n.id))?;
            index.insert(n.id, index.len());
            nests.push(nest);
        }
        // The plant's pallet is the slab; its nests' backstops are the pockets' own.
        let slab = config.sort.pallets.iter().find(|c| c.id == p.id).map(|c| c.slab());
        pallets.push(PalletParams {
            outline: slab.unwrap_or_default(),
            nests,
        });
    }
    Ok((pallets, index, ids))
}
