//! The simulated cell of a scenario, from the cell's configuration: the plant's parameters, its
//! kinds of part as each may lie, the pallets and nests a route may aim at, and how the
//! conveyor brings parts.

use std::collections::BTreeMap;
use throwcell_config::{Arrivals, CellConfig};
use throwcell_plant::{NestParams, PalletParams, PartParams, PlantParams, Presentation};
use throwcell_schedule::Layout;

/// The cell the simulator stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scenario {
    /// `[sim]`'s nests, one kind of part brought on demand.
    Throw,
    /// `[sort]`'s pallets, each nest a pocket that seats the part at its goal, in place of
    /// `[sim]`'s nests.
    Sort,
    /// `[assemble]`'s base fixed on its stand, each step a site on the stack; the conveyor
    /// brings the steps' kinds in their order, over and over.
    Assemble,
}

/// Why the simulated cell cannot be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error("bad [sim] configuration: sim: {0}")]
    Sim(#[from] throwcell_plant::PlantError),
    #[error("bad part presentations: {0}")]
    Presentations(throwcell_config::ConfigError),
    #[error("bad layout: {0}")]
    Layout(String),
}

/// What the simulated cell does, besides its plant's parameters.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Parts the conveyor brings, one after the other.
    pub parts: u64,
    /// Where the arm rests at start, rad.
    pub home: f64,
    /// The plant's flat index of each nest id a route may aim at (the sort scenario's).
    pub nests: BTreeMap<u32, usize>,
    /// The sort scenario's pallets in the plant's order: each one's id and its nests' ids.
    pub pallets: Vec<(u32, Vec<u32>)>,
    /// The kind (index into `kinds`) each nest id wants.
    pub nest_kinds: BTreeMap<u32, u32>,
    /// How long replacing a full pallet by an empty one takes, s of cell time.
    pub swap_time: f64,
    /// The kinds the conveyor brings (indices into `kinds`), each part's drawn at random.
    pub mix: Vec<u32>,
    /// The conveyor brings `mix` in its order, over and over, instead.
    pub in_order: bool,
    /// When parts come onto the conveyor.
    pub arrivals: Arrivals,
    /// Parts the conveyor holds in the arm's reach, oldest first: the arm gets the first whose
    /// kind may be fed (see `Feeder::may_feed`); 1: every part in the order it came.
    pub buffer: usize,
    /// Parts come lying each way their kind's presentations say, drawn at random; otherwise
    /// as their outline is given.
    pub presentations: bool,
    /// The plant's kinds of part, by kind index, each lying each way it may come (by
    /// presentation index, at least one).
    pub kinds: Vec<Vec<PartKind>>,
    /// Seed of the conveyor's stream.
    pub seed: u64,
    /// The conveyor brings the next part as soon as the last one left the arm, so that it is
    /// planned while the last one flies (the sort scenario); otherwise once the last one landed.
    pub feed_in_flight: bool,
}

/// One kind of part as the plant simulates it, with the markers the camera sees on it.
#[derive(Debug, Clone)]
pub struct PartKind {
    pub part: PartParams,
    pub markers: Vec<[f64; 2]>,
    /// The angle from the arm's u axis to the kind's as it lies so, rad.
    pub turn: f64,
}

impl Setup {
    /// The plant and the cell of `scenario` as `config` describes them, bringing `parts`
    /// parts; `seed` in place of `[sim] seed` if given.
    pub fn from_config(
        config: &CellConfig,
        scenario: Scenario,
        parts: u64,
        seed: Option<u64>,
    ) -> Result<(PlantParams, Setup), SetupError> {
        let mut params = PlantParams::from_sim_table(&config.sim, &config.part.markers, seed)?;
        let kinds = part_kinds(config, &params.part).map_err(SetupError::Presentations)?;
        let (mut nests, mut pallet_ids) = (BTreeMap::new(), Vec::new());
        let layout = match scenario {
            Scenario::Throw => None,
            Scenario::Sort => Some(config.layout()),
            Scenario::Assemble => Some(config.assembly()),
        };
        if let Some(layout) = layout {
            let layout = layout.map_err(|e| SetupError::Layout(e.to_string()))?;
            let plant = match scenario {
                Scenario::Assemble => sites(config, layout),
                _ => pallets(config, layout, &kinds).map_err(SetupError::Layout)?,
            };
            params.nests.clear();
            params.pallets = plant.pallets;
            nests = plant.index;
            pallet_ids = plant.ids;
        }
        let setup = Setup {
            parts,
            home: config.servo.home,
            nests,
            pallets: pallet_ids,
            nest_kinds: nest_kinds(config, scenario),
            swap_time: config.sort.swap_time,
            mix: mix(config, scenario),
            in_order: scenario == Scenario::Assemble,
            presentations: scenario != Scenario::Throw,
            arrivals: match scenario {
                Scenario::Sort => config.sort.arrivals,
                _ => Arrivals::OnDemand,
            },
            buffer: match scenario {
                Scenario::Sort => config.sort.buffer,
                _ => 1,
            },
            kinds,
            seed: params.seed,
            feed_in_flight: scenario == Scenario::Sort,
        };
        Ok((params, setup))
    }
}

/// The kind (index) each nest id of the scenario's layout wants (the sort's layout outside
/// the assembly).
fn nest_kinds(config: &CellConfig, scenario: Scenario) -> BTreeMap<u32, u32> {
    match scenario {
        Scenario::Assemble => config.assembly(),
        _ => config.layout(),
    }
    .map(|l| {
        l.nests()
            .filter_map(|n| Some((n.id, config.kind_index(&n.kind)? as u32)))
            .collect()
    })
    .unwrap_or_default()
}

/// The kinds the conveyor brings: the sort's mix, the assembly's steps, or kind 0.
fn mix(config: &CellConfig, scenario: Scenario) -> Vec<u32> {
    let indices = |names: &mut dyn Iterator<Item = &String>| {
        names.filter_map(|n| config.kind_index(n)).map(|k| k as u32).collect()
    };
    match scenario {
        Scenario::Sort => indices(&mut config.sort.mix.iter()),
        Scenario::Assemble => indices(&mut config.assemble.steps.iter().map(|s| &s.kind)),
        Scenario::Throw => vec![0],
    }
}

/// The sort scenario's plant: its pallets, the plant's flat index of each nest id, and each
/// pallet's id and nest ids in the plant's order.
struct SortPlant {
    pallets: Vec<PalletParams>,
    index: BTreeMap<u32, usize>,
    ids: Vec<(u32, Vec<u32>)>,
}

/// The plant's pallets for `[sort]`'s layout, each nest a pocket seating its kind's part
/// (kind 0's if it names none of `kinds`) at its goal, the plant's flat index of each nest id
/// (pallets and nests in the layout's id order), and each pallet's id and nest ids in that
/// order.
fn pallets(config: &CellConfig, mut layout: Layout, kinds: &[Vec<PartKind>]) -> Result<SortPlant, String> {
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
                .or(kinds.first())
                .and_then(|k| k.first())
                .map(|k| &k.part)
                .ok_or_else(|| "sort: the plant has no kind of part".to_string())?;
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
fn part_kinds(config: &CellConfig, sim_part: &PartParams) -> Result<Vec<Vec<PartKind>>, throwcell_config::ConfigError> {
    let as_given = |k: usize| match k.checked_sub(1).and_then(|k| config.kinds.get(k)) {
        None => sim_part.clone(),
        Some(c) => PartParams {
            restitution: sim_part.restitution,
            ..PartParams::polygon(c.mass, c.shape.vertices(), c.symmetry)
        },
    };
    (0..config.parts().count())
        .map(|k| {
            let part = as_given(k);
            (0..config.presentations(k))
                .map(|p| {
                    let (lying, turn) = config.presented(k, p)?;
                    let mirrored = config
                        .part_kind(k)
                        .and_then(|c| c.presentations.get(p))
                        .is_some_and(|how| how.mirrored);
                    Ok(PartKind {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sort_cell_has_the_layouts_pallets_and_nests_in_id_order() {
        let config = CellConfig::default();
        let (params, setup) = Setup::from_config(&config, Scenario::Sort, 3, Some(7)).unwrap();
        assert_eq!((setup.parts, setup.seed), (3, 7));
        assert!(setup.feed_in_flight && setup.presentations && !setup.in_order);
        assert!(params.nests.is_empty());
        assert_eq!(params.pallets.len(), setup.pallets.len());
        let ids: Vec<u32> = setup.pallets.iter().flat_map(|(_, n)| n.clone()).collect();
        let flat: Vec<usize> = ids.iter().map(|id| setup.nests[id]).collect();
        assert_eq!(flat, (0..ids.len()).collect::<Vec<_>>());
        assert!(ids.iter().all(|id| setup.nest_kinds.contains_key(id)));
        assert!(!setup.mix.is_empty() && setup.kinds.iter().all(|k| !k.is_empty()));
        let (_, throw) = Setup::from_config(&config, Scenario::Throw, 1, None).unwrap();
        assert!(throw.nests.is_empty() && throw.pallets.is_empty());
        assert_eq!(throw.mix, vec![0]);
    }
}
