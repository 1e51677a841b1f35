//! A sort run drawn as the paper's Fig. 10: the pallets of the run's `[sort]` with their nests
//! (or an assemble run's base and stack, Fig. 11), and every thrown part's flight as a swept polygon — its outline every [`STEP`] from release
//! to its goal — with where it came to rest, by the part's fate. The flights are predicted:
//! the run files keep each throw's planned release state u, not the simulator's trajectory, so
//! each is g(u) of the run's flight model (eq 11) at the times along it.

use crate::scene::{self, Polygon};
use throwcell_config::CellConfig;
use throwcell_fit::Pose;
use throwcell_model::{FlightModel, FlightParams};
use throwcell_plan::Planner;
use throwcell_rundir::summary::{Fate, ThrowRecord};
use throwcell_schedule::sample_flight;

/// The time between two outlines of a flight, s (at most: the flight's time divided evenly).
pub const STEP: f64 = 0.01;

/// A nest: its id, the pose of the part seated in it (x, y, φ) and that part's outline.
#[derive(Debug, Clone, PartialEq)]
pub struct NestMark {
    pub id: u32,
    pub pose: [f64; 3],
    pub seated: Polygon,
}

/// One thrown part.
#[derive(Debug, Clone, PartialEq)]
pub struct SortFlight {
    pub part: u64,
    pub fate: Fate,
    /// The arm's top surface at release, from −reach to +reach through the pivot.
    pub arm: [[f64; 2]; 2],
    /// The outline at release and every [`STEP`] after, to the goal time.
    pub swept: Vec<Polygon>,
    /// The outline where it came to rest, by the simulator's truth.
    pub rest: Option<Polygon>,
}

/// What the sort figure shows, cell frame (the pivot at the origin), m.
#[derive(Debug, Clone, PartialEq)]
pub struct SortScene {
    /// Each pallet's id and outline (its slab with the nests' backstops).
    pub pallets: Vec<(u32, Polygon)>,
    pub nests: Vec<NestMark>,
    pub flights: Vec<SortFlight>,
    /// The flight model's name (`FlightModel::name`).
    pub model: &'static str,
}

impl SortScene {
    /// The flights of parts with fate `fate`.
    pub fn count(&self, fate: Fate) -> usize {
        self.flights.iter().filter(|f| f.fate == fate).count()
    }

    /// Every point drawn.
    pub fn points(&self) -> impl Iterator<Item = &[f64; 2]> {
        let flights = self.flights.iter().flat_map(|f| {
            f.arm
                .iter()
                .chain(f.swept.iter().flatten())
                .chain(f.rest.iter().flatten())
        });
        self.pallets
            .iter()
            .flat_map(|(_, p)| p)
            .chain(self.nests.iter().flat_map(|n| &n.seated))
            .chain(flights)
    }
}

/// One kind of part lying one way as drawn: its outline about its centre of mass as it lay on
/// the arm (the frame of its flight's φ) and the flight model at each of the planner's
/// brakings.
struct Drawn {
    outline: Vec<[f64; 2]>,
    models: Vec<Box<dyn FlightModel>>,
    /// The angle from the arm's u axis to the kind's, rad: a part at rest is drawn as its kind.
    turn: f64,
}

impl Drawn {
    fn of(config: &CellConfig, kind: usize, presentation: usize) -> Result<Drawn, String> {
        let (p, turn) = config.presented(kind, presentation).map_err(|e| e.to_string())?;
        let outline = p.shape.outline_about_com().map_err(|e| e.to_string())?;
        let cell = config.cell_presented(kind, presentation).map_err(|e| e.to_string())?;
        let model = config
            .flight_model_presented(kind, presentation, &cell)
            .map_err(|e| e.to_string())?;
        let planner = Planner::new(&cell, model.as_ref(), config.planner.clone()).map_err(|e| e.to_string())?;
        let braked: Vec<Box<dyn FlightModel>> = planner.brakings().into_iter().filter_map(|(_, m)| m).collect();
        Ok(Drawn {
            outline,
            models: std::iter::once(model).chain(braked).collect(),
            turn,
        })
    }
}

/// The scene of a sort run (`assemble` false; `[sort]`'s pallets) or an assemble run
/// (`[assemble]`'s base and stack) with configuration `config` and records `records`: the
/// flights of the parts thrown (placed, misplaced, dropped) from their planned release states,
/// each part drawn as the kind its nest holds.
pub fn sort_scene<'r>(
    config: &CellConfig,
    assemble: bool,
    records: impl IntoIterator<Item = &'r ThrowRecord>,
) -> Result<SortScene, String> {
    let layout = match assemble {
        true => config.assembly(),
        false => config.layout(),
    }
    .map_err(|e| e.to_string())?;
    // By kind, then presentation.
    let kinds = (0..config.parts().count())
        .map(|k| {
            (0..config.presentations(k))
                .map(|p| Drawn::of(config, k, p))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<Vec<_>, _>>()?;
    // A part of no nest is drawn as the first kind.
    let drawn_for = |nest: Option<u32>, presentation: u32| {
        let kind = nest
            .and_then(|n| layout.nest(n))
            .and_then(|n| config.kind_index(&n.kind))
            .unwrap_or(0);
        kinds[kind].get(presentation as usize).unwrap_or(&kinds[kind][0])
    };
    let reach = config.cell().map_err(|e| e.to_string())?.arm.reach;
    let at = |p: [f64; 3]| Pose {
        x: p[0],
        y: p[1],
        phi: p[2],
    };
    let nests = layout
        .nests()
        .map(|n| NestMark {
            id: n.id,
            pose: n.pose,
            seated: {
                let kind = drawn_for(Some(n.id), 0);
                scene::placed(&kind.outline, &at([n.pose[0], n.pose[1], n.pose[2] - kind.turn]))
            },
        })
        .collect();
    let flights = records
        .into_iter()
        .filter(|r| matches!(r.fate(), Fate::Placed | Fate::Misplaced | Fate::Dropped))
        .filter_map(|r| {
            let u = r.planned_release?;
            let kind = drawn_for(r.assigned_nest.or(r.nest), r.presentation);
            let models: Vec<&dyn FlightModel> = kind.models.iter().map(|m| m.as_ref()).collect();
            let model = flown_by(&models, &u, [r.goal[0], r.goal[1]])?;
            let samples = (u.flight_time / STEP).ceil().max(1.0) as usize;
            let swept = sample_flight(model, &u, samples)
                .iter()
                .map(|p| scene::placed(&kind.outline, &at([p.x, p.y, p.phi])))
                .collect();
            Some(SortFlight {
                part: r.part,
                fate: r.fate(),
                arm: scene::arm_at(u.theta, reach),
                swept,
                // The rest pose is the kind's frame's: turned back into the arm's it lay in.
                rest: r
                    .rest
                    .map(|[x, y, phi]| scene::placed(&kind.outline, &at([x, y, phi.to_radians() - kind.turn]))),
            })
        })
        .collect();
    Ok(SortScene {
        pallets: layout.pallets.iter().map(|p| (p.id, p.outline.clone())).collect(),
        nests,
        flights,
        model: kinds[0][0].models[0].name(),
    })
}

/// Of the models at the planner's brakings, the one whose flight from `u` ends nearest `goal`
/// (x, y): the braking the plan was made at, which the run files do not keep.
fn flown_by<'m>(models: &[&'m dyn FlightModel], u: &FlightParams, goal: [f64; 2]) -> Option<&'m dyn FlightModel> {
    let miss = |m: &&dyn FlightModel| {
        let z = m.value(u);
        (z[0] - goal[0]).hypot(z[1] - goal[1])
    };
    models
        .iter()
        .map(|m| (miss(m), *m))
        .filter(|(d, _)| d.is_finite())
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, m)| m)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use throwcell_model::{release_states, Goal, SearchOptions};

    /// A record of a part thrown to `nest` of `config`'s layout from a release state that
    /// reaches it (at the first of `[sort]`'s ẏ, of the block's two φ and of the planner's
    /// brakings that one does, as the scheduler looks), caught there or dropped beside it.
    pub(crate) fn thrown_to(config: &CellConfig, part: u64, nest: u32, caught: bool) -> ThrowRecord {
        let layout = config.layout().unwrap();
        let [x, y, phi] = layout.nest(nest).unwrap().pose;
        let cell = config.cell().unwrap();
        let model = config.flight_model(&cell).unwrap();
        let planner = Planner::new(&cell, model.as_ref(), config.planner.clone()).unwrap();
        let brakings = planner.brakings();
        let search = SearchOptions::default();
        let reach = |g: &Goal| {
            brakings.iter().find_map(|(_, m)| {
                let m = m.as_deref().unwrap_or(model.as_ref());
                Some(release_states(m, &cell, g, &search).ok()?[0].u)
            })
        };
        let (goal, u) = config
            .sort
            .y_dot
            .values()
            .unwrap()
            .into_iter()
            .flat_map(|y_dot| [phi, phi + std::f64::consts::PI].map(|phi| Goal { x, y, phi, y_dot }))
            .find_map(|g| Some((g, reach(&g)?)))
            .expect("the shipped nests are reachable");
        let (x, y, phi) = (goal.x, goal.y, goal.phi);
        let mut r = ThrowRecord::new(part, [x, y, phi, goal.y_dot], Some(u), None, None);
        r.caught = caught;
        r.nest = caught.then_some(nest);
        r.rest = Some(match caught {
            true => [x, y, phi.to_degrees()],
            false => [x - 0.05, 0.0, 90.0],
        });
        r
    }

    #[test]
    fn each_thrown_part_sweeps_from_the_arm_to_its_goal() {
        let config = CellConfig::default();
        let placed = thrown_to(&config, 1, 1, true);
        let dropped = thrown_to(&config, 2, 2, false);
        let rejected = ThrowRecord::new(3, [0.0; 4], None, None, None);
        let s = sort_scene(&config, false, &[placed.clone(), dropped, rejected]).unwrap();
        assert_eq!(s.pallets.len(), 9);
        assert_eq!(
            s.nests.iter().map(|n| n.id).collect::<Vec<_>>(),
            [1, 2, 3, 4, 5, 6, 7, 8, 9]
        );
        assert_eq!(s.flights.len(), 2, "the rejected part has no flight");
        assert_eq!((s.count(Fate::Placed), s.count(Fate::Dropped)), (1, 1));
        let f = &s.flights[0];
        let u = placed.planned_release.unwrap();
        // An outline at release and at most STEP apart after it.
        assert_eq!(f.swept.len(), (u.flight_time / STEP).ceil() as usize + 1);
        let centre = |p: &Polygon| {
            let n = p.len() as f64;
            [
                p.iter().map(|q| q[0]).sum::<f64>() / n,
                p.iter().map(|q| q[1]).sum::<f64>() / n,
            ]
        };
        // The block's centre of mass is its middle: the first outline is by the arm's end
        // at release, the last on the nest's seated part, the rest pose there too.
        let [x0, y0] = centre(&f.swept[0]);
        let r = u.radius.hypot(config.cell().unwrap().part.d);
        assert!((x0.hypot(y0) - r).abs() < 0.005, "{x0}, {y0}");
        let [x1, y1] = centre(f.swept.last().unwrap());
        let nest = s.nests[0].pose;
        assert!((x1 - nest[0]).hypot(y1 - nest[1]) < 1e-3, "{x1}, {y1} against {nest:?}");
        let rest = centre(f.rest.as_ref().unwrap());
        assert!((rest[0] - nest[0]).hypot(rest[1] - nest[1]) < 1e-9);
        assert!(s.points().all(|p| p[0].is_finite() && p[1].is_finite()));
    }
}
