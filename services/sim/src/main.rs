//! `throwcell-sim`: stands where the arm, the camera and the conveyor would. Each tick it
//! publishes `arm/state`, takes the servo's `arm/command` for that tick (lock-step: it waits
//! for it; real-time: until the tick's deadline, else the previous command holds and a miss is
//! counted, the clock starting with the servo's first answer) and steps the plant. It places parts on the arm when `arm/load` asks, publishes
//! the camera's `camera/markers` while a part flies, announces parts on `conveyor/part`, and
//! reports where each part truly landed on `cell/landing`.

mod cell;
mod clock;
mod lockstep;
mod resume;

use clap::Parser;
use std::collections::BTreeMap;
use std::process::ExitCode;
use throwcell_config::CellConfig;
use throwcell_plant::{NestParams, PalletParams, PartParams, PlantParams, Presentation};
use throwcell_process::CommonArgs;
use throwcell_schedule::Layout;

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
    /// Go on with the sort journalled in FILE after the whole cell stopped (see `resume`).
    #[arg(long, requires = "sort", value_name = "FILE")]
    resume_from: Option<std::path::PathBuf>,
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
    let resumed = match args
        .resume_from
        .as_deref()
        .map(|path| resume::from_journal(config, path))
    {
        Some(Ok(r)) => Some(r),
        Some(Err(message)) => {
            tracing::error!(%message, "cannot resume");
            eprintln!("throwcell-sim: {message}");
            return ExitCode::from(throwcell_process::EXIT_BAD_INPUT);
        }
        None => None,
    };
    let kinds = match part_kinds(config, &params.part) {
        Ok(k) => k,
        Err(message) => {
            tracing::error!(%message, "bad part presentations");
            eprintln!("throwcell-sim: {message}");
            return ExitCode::from(throwcell_process::EXIT_BAD_INPUT);
        }
    };
    let (mut nests, mut ids) = (BTreeMap::new(), Vec::new());
    let layout = match (args.sort, args.assemble) {
        (true, _) => Some(config.layout()),
        (_, true) => Some(config.assembly()),
        _ => None,
    };
    if let Some(layout) = layout {
        let plant = layout
            .map_err(|e| e.to_string())
            .and_then(|layout| match args.assemble {
                true => Ok(sites(config, layout)),
                false => pallets(config, layout, &kinds),
            });
        match plant {
            Ok(SortPlant {
                pallets,
                index,
                ids: pallet_ids,
            }) => {
                params.nests.clear();
                params.pallets = pallets;
                nests = index;
                ids = pallet_ids;
            }
            Err(message) => {
                tracing::error!(%message, "bad layout");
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
        nest_kinds: match args.assemble {
            true => config.assembly(),
            false => config.layout(),
        }
        .map(|l| {
            l.nests()
                .filter_map(|n| Some((n.id, config.kind_index(&n.kind)? as u32)))
                .collect()
        })
        .unwrap_or_default(),
        swap_time: config.sort.swap_time,
        mix: match (args.sort, args.assemble) {
            (true, _) => config
                .sort
                .mix
                .iter()
                .filter_map(|n| config.kind_index(n))
                .map(|k| k as u32)
                .collect(),
            (_, true) => config
                .assemble
                .steps
                .iter()
                .filter_map(|s| config.kind_index(&s.kind))
                .map(|k| k as u32)
                .collect(),
            _ => vec![0],
        },
        in_order: args.assemble,
        presentations: args.sort || args.assemble,
        arrivals: match args.sort {
            true => config.sort.arrivals,
            false => throwcell_config::Arrivals::OnDemand,
        },
        kinds,
        seed: params.seed,
        feed_in_flight: args.sort,
        resumed,
        stats: started.stats,
    };
    throwcell_process::finish("simulator", cell::run(&started.cell, params, options))
}

/// The sort scenario's plant: its pallets, the plant's flat index of each nest id, and each
/// pallet's id and nest ids in the plant's order.
struct SortPlant {
    pallets: Vec<PalletParams>,
    index: BTreeMap<u32, usize>,
    ids: Vec<(u32, Vec<u32>)>,
}

/// The plant's pallets for `[sort]`'s layout, each nest a pocket seating `part` at its goal,
/// the plant's flat index of each nest id (pallets and nests in the layout's id order), and
/// each pallet's id and nest ids in that order.
fn pallets(config: &CellConfig, mut layout: Layout, kinds: &[Vec<cell::PartKind>]) -> Result<SortPlant, String> {
    layout.pallets.sort_by_key(|p| p.id);
    let (mut pallets, mut index) = (Vec::new(), BTreeMap::new());
    let ids = pallet_ids(&layout);
    for p in &mut layout.pallets {
        let configured = config.sort.pallets.iter().find(|c| c.id == p.id);
        p.nests.sort_by_key(|n| n.id);
        let mut nests = Vec::new();
        for n in &p.nests {
            let part = config
                .kind_index(&n.kind)
                .and_then(|k| kinds.get(k))
                .map_or(&kinds[0][0].part, |k| &k[0].part);
            let mut nest = NestParams::seated(n.pose, part, Presentation::Upright)
                .map_err(|e| format!("sort: pallet {}, nest {}: {e}", p.id, n.id))?;
            // The backstop is as high as the pallet's `wall`, which the scheduler keeps clear.
            if let Some(c) = configured {
                nest.backstop_height = c.wall;
            }
            index.insert(n.id, index.len());
            nests.push(nest);
        }
        // The plant's pallet is the slab; its nests' backstops are the pockets' own.
        let slab = configured.map(|c| c.slab());
        pallets.push(PalletParams {
            outline: slab.unwrap_or_default(),
            nests,
        });
    }
    Ok(SortPlant { pallets, index, ids })
}

/// Each pallet's id and its nests' ids, in id order.
fn pallet_ids(layout: &Layout) -> Vec<(u32, Vec<u32>)> {
    layout
        .pallets
        .iter()
        .map(|p| {
            let mut nests: Vec<u32> = p.nests.iter().map(|n| n.id).collect();
            nests.sort();
            (p.id, nests)
        })
        .collect()
}

/// The assemble scenario's plant: the base, fixed, as the pallet's body, and each step's place
/// a site on it that holds a part at rest within `[assemble] capture` of its goal, its mouth
/// `[sort] mouth` wide as the scheduler's clearance check.
fn sites(config: &CellConfig, mut layout: Layout) -> SortPlant {
    layout.pallets.sort_by_key(|p| p.id);
    let ids = pallet_ids(&layout);
    let mut index = BTreeMap::new();
    let pallets = layout
        .pallets
        .iter_mut()
        .map(|p| {
            p.nests.sort_by_key(|n| n.id);
            let nests = p
                .nests
                .iter()
                .map(|n| {
                    index.insert(n.id, index.len());
                    NestParams::site(n.pose, config.assemble.capture, config.sort.mouth)
                })
                .collect();
            PalletParams {
                outline: p.outline.clone(),
                nests,
            }
        })
        .collect();
    SortPlant { pallets, index, ids }
}

/// The plant's kinds of part, by kind index: kind 0 is `[sim]`'s part (which differs from the
/// nominal `[part]` on purpose), each further kind the nominal `[[kinds]]` polygon and mass with
/// `[sim]`'s part's material; each with its camera markers, and each lying every way its
/// presentations say (its outline and markers mirrored and turned as the cell's config turns
/// the nominal part's).
fn part_kinds(config: &CellConfig, sim_part: &PartParams) -> Result<Vec<Vec<cell::PartKind>>, String> {
    let as_given = |k: usize| match k {
        0 => sim_part.clone(),
        _ => {
            let c = &config.kinds[k - 1];
            PartParams {
                restitution: sim_part.restitution,
                ..PartParams::polygon(c.mass, c.shape.vertices(), c.symmetry)
            }
        }
    };
    (0..config.parts().count())
        .map(|k| {
            let part = as_given(k);
            (0..config.presentations(k))
                .map(|p| {
                    let (lying, turn) = config.presented(k, p).map_err(|e| e.to_string())?;
                    let mirrored = config
                        .part_kind(k)
                        .and_then(|c| c.presentations.get(p))
                        .is_some_and(|how| how.mirrored);
                    Ok(cell::PartKind {
                        part: lying_as(&part, mirrored, turn),
                        markers: lying.markers,
                        turn,
                    })
                })
                .collect()
        })
        .collect()
}

/// `part` mirrored (u → −u) if `mirrored`, then turned by `turn`, rad; itself when that is
/// its outline as given ([`throwcell_config::lying_outline`]).
fn lying_as(part: &PartParams, mirrored: bool, turn: f64) -> PartParams {
    let vertices = match part.outline.is_empty() {
        true => {
            let (u, v) = (0.5 * part.length, 0.5 * part.height);
            vec![[-u, -v], [u, -v], [u, v], [-u, v]]
        }
        false => part.outline.clone(),
    };
    let Some(turned) = throwcell_config::lying_outline(&vertices, mirrored, turn) else {
        return part.clone();
    };
    let lying = PartParams::polygon(part.mass, turned, part.symmetry);
    PartParams {
        length: lying.length,
        height: lying.height,
        outline: lying.outline,
        ..part.clone()
    }
}
