//! The scene of the cell, kept from the samples as they pass: the arm at the measured θ with
//! its plate and stoppers, the part on it or in flight where the camera's markers put it, the
//! simulator's truth of each landing, the pallets with their nests and backstops, the parts
//! placed in them, and each planned flight as the release model predicts it (eq 11),
//! coloured by its fate once known.

use crate::draw::{block, dot, entity, line, rgba, stamp, turn, ARM_FRAME, CELL_FRAME};
use crate::geometry::{fit_pose, placed, Geometry};
use crate::sample::Sample;
use foxglove::messages::scene_entity_deletion::Type as DeletionType;
use foxglove::messages::{
    Color, FrameTransform, FrameTransforms, SceneEntity, SceneEntityDeletion, SceneUpdate, Vector3,
};
use std::collections::BTreeMap;
use throwcell_bus::topics::{CellLanding, PlanStatus, PlanTrajectory, ThrowStatus};
use throwcell_model::{FlightModel, FlightParams, IdealFlight};

/// The arm and the part on it move at most this often in the scene, cell time, ns (50 Hz).
const MOVE_EVERY_NS: u64 = 20_000_000;
/// Every entity is sent again this often, for viewers that joined late, ns.
const ALL_EVERY_NS: u64 = 1_000_000_000;
/// Points of a drawn flight.
const FLIGHT_POINTS: usize = 32;

const ARM: Color = rgba(0.55, 0.57, 0.6, 1.0);
const STOPPER: Color = rgba(0.2, 0.2, 0.22, 1.0);
const PART: Color = rgba(1.0, 0.6, 0.1, 1.0);
const MARKER: Color = rgba(1.0, 1.0, 1.0, 1.0);
const TRUTH: Color = rgba(0.2, 0.85, 0.4, 0.8);
const PALLET: Color = rgba(0.6, 0.45, 0.3, 1.0);
const NEST: Color = rgba(0.6, 0.45, 0.3, 0.35);
const PLACED: Color = rgba(0.3, 0.6, 1.0, 0.9);

/// What became of a planned flight, as its colour shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fate {
    /// Planned; not thrown yet or not yet measured.
    Planned,
    /// The camera fitted its flight.
    Measured,
    /// The camera could not fit it.
    Unmeasured,
    /// It came to rest in a nest.
    Caught,
    /// It missed.
    Missed,
}

impl Fate {
    fn color(self) -> Color {
        match self {
            Fate::Planned => rgba(0.8, 0.8, 0.8, 0.6),
            Fate::Measured => rgba(0.3, 0.6, 1.0, 0.9),
            Fate::Unmeasured => rgba(0.9, 0.8, 0.2, 0.9),
            Fate::Caught => rgba(0.2, 0.85, 0.4, 0.9),
            Fate::Missed => rgba(0.95, 0.25, 0.2, 0.9),
        }
    }
}

/// What the scene knows of one part.
#[derive(Debug, Clone, Copy)]
struct Part {
    kind: u32,
    presentation: u32,
    plan: Option<PlanTrajectory>,
    fate: Fate,
    release_ns: Option<u64>,
    landing: Option<CellLanding>,
}

impl Part {
    fn new(kind: u32, presentation: u32) -> Part {
        Part {
            kind,
            presentation,
            plan: None,
            fate: Fate::Planned,
            release_ns: None,
            landing: None,
        }
    }
}

/// The scene, updated sample by sample.
#[derive(Debug)]
pub struct Scene {
    geo: Geometry,
    theta: f64,
    /// The part on the arm and its radius, m.
    load: Option<(u64, f64)>,
    parts: BTreeMap<u64, Part>,
    /// The newest markers seen, with the throw they belong to.
    markers: Option<(u64, Vec<[f64; 2]>)>,
    /// The parts resting in nests, by nest's pallet.
    placed: BTreeMap<u64, u32>,
    last_move_ns: Option<u64>,
    last_all_ns: Option<u64>,
}

/// One message of the scene channels.
#[derive(Debug, Clone, PartialEq)]
pub enum SceneMessage {
    Update(SceneUpdate),
    Transforms(FrameTransforms),
}

impl Scene {
    pub fn new(geo: Geometry) -> Scene {
        Scene {
            geo,
            theta: 0.0,
            load: None,
            parts: BTreeMap::new(),
            markers: None,
            placed: BTreeMap::new(),
            last_move_ns: None,
            last_all_ns: None,
        }
    }

    /// Takes `sample` in; what the scene channels are to carry now (cell time of the sample).
    pub fn take(&mut self, sample: &Sample) -> Vec<SceneMessage> {
        let ns = sample.time_ns();
        let mut changed: Vec<SceneEntity> = Vec::new();
        let mut deletions = Vec::new();
        match sample {
            Sample::ArmState(s) => self.theta = s.theta,
            Sample::ArmLoad(s) => self.load = Some((s.part_id, s.radius)),
            Sample::ConveyorPart(s) => {
                self.parts.insert(s.part_id, Part::new(s.kind, s.presentation));
            }
            Sample::CameraMarkers(s) => {
                let seen = s.valid_markers().unwrap_or_default().to_vec();
                self.markers = (!seen.is_empty()).then_some((s.header.throw_id, seen));
            }
            Sample::PlanTrajectory(p) if p.status() == Some(PlanStatus::Planned) && p.intent == 0 => {
                let part = self.part(p.part_id, p.kind, p.presentation);
                part.plan = Some(*p);
                changed.extend(self.flight(p.part_id, ns));
            }
            Sample::ThrowStarted(s) => {
                self.part(s.part_id, s.kind, s.presentation).release_ns = Some(s.release_ns);
            }
            Sample::ThrowOutcome(o) => {
                let part = self.part(o.header.throw_id, 0, 0);
                if part.fate == Fate::Planned {
                    part.fate = match o.status() == Some(ThrowStatus::Fitted) {
                        true => Fate::Measured,
                        false => Fate::Unmeasured,
                    };
                }
                changed.extend(self.flight(o.header.throw_id, ns));
            }
            Sample::CellLanding(l) => changed.extend(self.landed(l, ns)),
            Sample::PalletSwapped(s) => deletions = self.emptied(s.pallet_id, ns),
            _ => {}
        }
        let all_due = self.last_all_ns.is_none_or(|t| ns >= t.saturating_add(ALL_EVERY_NS));
        let move_due = self.last_move_ns.is_none_or(|t| ns >= t.saturating_add(MOVE_EVERY_NS));
        let mut out = Vec::new();
        if all_due {
            self.last_all_ns = Some(ns);
            changed = self.everything(ns);
        }
        if all_due || move_due && matches!(sample, Sample::ArmState(_)) {
            self.last_move_ns = Some(ns);
            if !all_due {
                changed.extend([self.arm(ns), self.on_arm_or_flying(ns)]);
            }
            out.push(SceneMessage::Transforms(self.transforms(ns)));
        }
        if !changed.is_empty() || !deletions.is_empty() {
            out.push(SceneMessage::Update(SceneUpdate {
                deletions,
                entities: changed,
            }));
        }
        out
    }

    /// Part `id`, known from now on (of `kind` and `presentation` if it was not).
    fn part(&mut self, id: u64, kind: u32, presentation: u32) -> &mut Part {
        self.parts.entry(id).or_insert_with(|| Part::new(kind, presentation))
    }

    /// The frames: the cell, and the arm turned by θ about the pivot.
    pub fn transforms(&self, ns: u64) -> FrameTransforms {
        FrameTransforms {
            transforms: vec![FrameTransform {
                timestamp: Some(stamp(ns)),
                parent_frame_id: CELL_FRAME.to_owned(),
                child_frame_id: ARM_FRAME.to_owned(),
                translation: Some(Vector3::default()),
                rotation: Some(turn(self.theta)),
            }],
        }
    }

    /// Every entity there is.
    fn everything(&self, ns: u64) -> Vec<SceneEntity> {
        let mut all = vec![self.arm(ns), self.on_arm_or_flying(ns), self.truth(ns)];
        all.extend(self.pallets(ns));
        all.extend(self.parts.keys().filter_map(|&id| self.flight(id, ns)));
        all.extend(self.placed.keys().filter_map(|&id| self.placed_part(id, ns)));
        all
    }

    /// `arm`: the plate from the pivot to its reach, in the arm's frame, with the stoppers at
    /// the loaded part's outer and inner vertex.
    fn arm(&self, ns: u64) -> SceneEntity {
        let mut e = entity("arm", ARM_FRAME, ns);
        let a = &self.geo.cell.arm;
        let thick = 0.006;
        e.cubes
            .push(block([0.5 * a.reach, -0.5 * thick], 0.0, [a.reach, thick], ARM));
        e.spheres.push(dot([0.0, 0.0], 0.02, STOPPER));
        let [h, w] = self.geo.stopper;
        if let (Some((id, r)), true) = (self.load, h > 0.0 && w > 0.0) {
            if let Some(p) = self
                .parts
                .get(&id)
                .and_then(|p| self.geo.presented(p.kind, p.presentation))
            {
                for u in [r + p.cell.part.l_a + 0.5 * w, r - p.cell.part.l_b - 0.5 * w] {
                    e.cubes.push(block([u, 0.5 * h], 0.0, [w, h], STOPPER));
                }
            }
        }
        e
    }

    /// `part`: the part on the arm until its release, then where the camera's markers put it.
    fn on_arm_or_flying(&self, ns: u64) -> SceneEntity {
        let Some((id, r)) = self.load else {
            return entity("part", CELL_FRAME, ns);
        };
        let part = self.parts.get(&id).copied().unwrap_or(Part::new(0, 0));
        let Some(p) = self.geo.presented(part.kind, part.presentation) else {
            return entity("part", CELL_FRAME, ns);
        };
        if part.landing.is_some() {
            return entity("part", CELL_FRAME, ns);
        }
        if part.release_ns.is_none_or(|t| ns < t) {
            let mut e = entity("part", ARM_FRAME, ns);
            e.lines
                .push(line(&placed(&p.outline, [r, p.cell.part.d, 0.0]), true, 0.002, PART));
            return e;
        }
        let mut e = entity("part", CELL_FRAME, ns);
        if let Some((_, seen)) = self.markers.as_ref().filter(|(t, _)| *t == id) {
            e.spheres.extend(seen.iter().map(|&m| dot(m, 0.004, MARKER)));
            if let Some(pose) = fit_pose(&p.markers, seen) {
                e.lines.push(line(&placed(&p.outline, pose), true, 0.002, PART));
            }
        }
        e
    }

    /// `part/truth`: the simulator's truth of the newest landing: where the part rests, and
    /// where it truly was at the goal time.
    fn truth(&self, ns: u64) -> SceneEntity {
        let mut e = entity("part/truth", CELL_FRAME, ns);
        let newest = self
            .parts
            .values()
            .filter_map(|p| Some((p, p.landing?)))
            .max_by_key(|(_, l)| l.header.time_ns);
        if let Some((part, l)) = newest.filter(|(_, l)| l.was_thrown()) {
            if let Some(k) = self.geo.kind(part.kind) {
                e.lines.push(line(&placed(&k.outline, l.rest_pose), true, 0.002, TRUTH));
            }
            if let (Some(z), Some(p)) = (l.truth(), self.geo.presented(part.kind, part.presentation)) {
                e.lines
                    .push(line(&placed(&p.outline, [z[0], z[1], z[2]]), true, 0.001, TRUTH));
            }
        }
        e
    }

    /// `pallet/<id>`: each pallet's body with its backstops, and the outline of the part each
    /// nest holds, faint.
    fn pallets(&self, ns: u64) -> Vec<SceneEntity> {
        let geo = &self.geo;
        geo.pallets
            .iter()
            .map(|p| {
                let mut e = entity(&format!("pallet/{}", p.id), CELL_FRAME, ns);
                e.lines.push(line(&p.outline, true, 0.002, PALLET));
                for n in &p.nests {
                    let kind = geo.kinds.iter().find(|k| k.name == n.kind);
                    if let Some(k) = kind {
                        e.lines.push(line(&placed(&k.outline, n.pose), true, 0.001, NEST));
                    }
                }
                e
            })
            .collect()
    }

    /// `flight/<part>`: the planned flight of part `id` from release to the goal (eq 11).
    fn flight(&self, id: u64, ns: u64) -> Option<SceneEntity> {
        let part = self.parts.get(&id)?;
        let plan = part.plan?;
        let cell = &self.geo.presented(part.kind, part.presentation)?.cell;
        let model = IdealFlight::new(cell);
        let [theta, theta_dot, radius, t_f] = plan.release;
        let points: Vec<[f64; 2]> = (0..=FLIGHT_POINTS)
            .map(|k| {
                let flight_time = t_f * k as f64 / FLIGHT_POINTS as f64;
                let z = model.value(&FlightParams {
                    theta,
                    theta_dot,
                    radius,
                    flight_time,
                });
                [z[0], z[1]]
            })
            .filter(|p| p.iter().all(|v| v.is_finite()))
            .collect();
        let mut e = entity(&format!("flight/{id}"), CELL_FRAME, ns);
        e.lines.push(line(&points, false, 0.0015, part.fate.color()));
        Some(e)
    }

    /// A landing: the flight's fate, the part placed if it was caught, the truth drawn.
    fn landed(&mut self, l: &CellLanding, ns: u64) -> Vec<SceneEntity> {
        let part = self.part(l.part_id, 0, 0);
        part.landing = Some(*l);
        if l.was_thrown() {
            part.fate = match l.is_caught() {
                true => Fate::Caught,
                false => Fate::Missed,
            };
        }
        if l.is_caught() {
            if let Some(&pallet) = self.geo.nest_pallet.get(&l.nest) {
                self.placed.insert(l.part_id, pallet);
            }
        }
        let mut out: Vec<SceneEntity> = self.flight(l.part_id, ns).into_iter().collect();
        out.extend(self.placed_part(l.part_id, ns));
        out.push(self.truth(ns));
        out
    }

    /// `placed/<part>`: a part resting in a nest.
    fn placed_part(&self, id: u64, ns: u64) -> Option<SceneEntity> {
        self.placed.get(&id)?;
        let part = self.parts.get(&id)?;
        let l = part.landing?;
        let k = self.geo.kind(part.kind)?;
        let mut e = entity(&format!("placed/{id}"), CELL_FRAME, ns);
        e.lines
            .push(line(&placed(&k.outline, l.rest_pose), true, 0.002, PLACED));
        Some(e)
    }

    /// A pallet replaced: the parts it held are gone.
    fn emptied(&mut self, pallet: u32, ns: u64) -> Vec<SceneEntityDeletion> {
        let gone: Vec<u64> = self
            .placed
            .iter()
            .filter(|(_, p)| **p == pallet)
            .map(|(id, _)| *id)
            .collect();
        gone.iter()
            .map(|id| {
                self.placed.remove(id);
                SceneEntityDeletion {
                    timestamp: Some(stamp(ns)),
                    r#type: DeletionType::MatchingId as i32,
                    id: format!("placed/{id}"),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_bus::topics::{ArmLoad, ArmState, ConveyorPart, Header, PalletSwapped, ThrowStarted};
    use throwcell_config::CellConfig;

    fn scene() -> Scene {
        Scene::new(Geometry::from_config(&CellConfig::default()).unwrap())
    }

    fn ids(messages: &[SceneMessage]) -> Vec<String> {
        messages
            .iter()
            .filter_map(|m| match m {
                SceneMessage::Update(u) => Some(u.entities.iter().map(|e| e.id.clone())),
                SceneMessage::Transforms(_) => None,
            })
            .flatten()
            .collect()
    }

    fn state(ns: u64, theta: f64) -> Sample {
        Sample::ArmState(ArmState {
            header: Header::new(1, ns, 0),
            theta,
            ..ArmState::default()
        })
    }

    #[test]
    fn the_first_sample_draws_everything_and_the_arm_moves_at_50_hz() {
        let mut s = scene();
        let first = s.take(&state(0, 0.1));
        let all = ids(&first);
        for id in ["arm", "part", "part/truth", "pallet/1", "pallet/6"] {
            assert!(all.iter().any(|i| i == id), "{id} in {all:?}");
        }
        assert!(first.iter().any(|m| matches!(m, SceneMessage::Transforms(_))));
        assert!(s.take(&state(10_000_000, 0.2)).is_empty(), "10 ms later: nothing");
        let moved = s.take(&state(20_000_000, 0.3));
        assert_eq!(ids(&moved), ["arm", "part"]);
        let SceneMessage::Transforms(t) = &moved[0] else {
            panic!("{moved:?}")
        };
        assert_eq!(t.transforms[0].rotation, Some(turn(0.3)));
    }

    #[test]
    fn a_planned_flight_is_coloured_by_its_fate_and_a_swap_empties_the_pallet() {
        let mut s = scene();
        s.take(&state(0, 0.0));
        let h = |ns| Header::new(1, ns, 7);
        s.take(&Sample::ConveyorPart(ConveyorPart {
            header: h(1),
            part_id: 7,
            ..ConveyorPart::default()
        }));
        s.take(&Sample::ArmLoad(ArmLoad {
            header: h(2),
            part_id: 7,
            radius: 0.24,
        }));
        let mut plan = PlanTrajectory {
            header: h(3),
            part_id: 7,
            release: [0.5, 11.5, 0.24, 0.47],
            dt: 0.05,
            ..PlanTrajectory::default()
        };
        assert!(plan.set_control_points(&[0.0, 0.1, 0.2, 0.3, 0.5]));
        let out = s.take(&Sample::PlanTrajectory(plan));
        let SceneMessage::Update(u) = &out[0] else {
            panic!("{out:?}")
        };
        assert_eq!(u.entities[0].id, "flight/7");
        let flight = &u.entities[0].lines[0];
        assert_eq!(flight.points.len(), FLIGHT_POINTS + 1);
        assert_eq!(flight.color, Some(Fate::Planned.color()));
        // The flight ends where eq 11 puts the part after t_f: left of the pivot, coming down.
        let end = flight.points.last().unwrap();
        assert!(end.x < 0.0, "{end:?}");
        s.take(&Sample::ThrowStarted(ThrowStarted {
            header: h(4),
            part_id: 7,
            release_ns: 5,
            goal_ns: 6,
            ..ThrowStarted::default()
        }));
        let nest = s.geo.pallets[0].nests[0].clone();
        let landing = CellLanding {
            header: h(10),
            part_id: 7,
            caught: 1,
            thrown: 1,
            nest: nest.id,
            rest_pose: nest.pose,
            ..CellLanding::default()
        };
        let out = s.take(&Sample::CellLanding(landing));
        let landed = ids(&out);
        assert_eq!(landed, ["flight/7", "placed/7", "part/truth"]);
        let SceneMessage::Update(u) = &out[0] else {
            panic!("{out:?}")
        };
        assert_eq!(u.entities[0].lines[0].color, Some(Fate::Caught.color()));
        let out = s.take(&Sample::PalletSwapped(PalletSwapped {
            header: h(11),
            pallet_id: nest.pallet,
            _pad: 0,
        }));
        let SceneMessage::Update(u) = &out[0] else {
            panic!("{out:?}")
        };
        assert_eq!(u.deletions.len(), 1);
        assert_eq!(u.deletions[0].id, "placed/7");
    }
}
