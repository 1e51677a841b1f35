//! The sortation run (section VI-C): every arriving part is given a free nest of its kind, a
//! goal whose φ is reachable and whose ẏ clears the pallets and the parts already placed, is
//! thrown, and ends exactly once: placed, missed, rejected, unmeasured or recirculated.
//!
//! Each decision records its [`Event`] in the run and returns it; the service appends and
//! fsyncs the event to the journal before acting on it, and after a failed append or a crash
//! rebuilds the run with [`SortRun::replay`]. An event equal to the last one recorded for its
//! part (an append retried after a crash) is ignored; any other event out of a part's order is
//! a [`JournalError`] naming the part. A pallet swap names no part: it is applied again
//! when repeated, which right after itself (a retried append) changes nothing.
//!
//! A nest is reserved from a part's assignment to its end. A miss, a rejection or a
//! recirculation frees it; a placement fills it, and the part becomes an obstacle
//! ([`SortRun::obstacles`]) at the nest's pose, as it is from its throw until the camera's
//! verdict; a throw never seen blocks it (the part may be there) without making an obstacle.
//! Both last until the pallet is swapped.

use crate::clearance::{ClearanceOptions, Obstacle, Owner, PoseAt};
use crate::journal::{Event, JournalError, Reason};
use crate::layout::{Layout, LayoutError};
use crate::nests::{NestError, NestState, Occupancy};
use crate::symmetry::equivalent_in_band;
use crate::y_dot::{choose_y_dot, Preference, Scene, YDotCandidates, YDotError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use throwcell_model::{Goal, PhiInterval};

/// How the run chooses goals and judges landings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SortSettings {
    pub y_dot: YDotCandidates,
    /// Least clearance of a flight, m.
    pub margin: f64,
    pub preference: Preference,
    pub clearance: ClearanceOptions,
    /// How far a seated part's centre of mass may be from its nest's, m.
    pub position_tolerance: f64,
}

/// Where a part is.
#[derive(Debug, Clone, PartialEq)]
pub enum Stage {
    Arrived,
    Assigned { nest: u32, goal: Goal },
    Planned { nest: u32, goal: Goal },
    Thrown { nest: u32, goal: Goal },
    Ended(Fate),
}

/// How a part's life ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Fate {
    Placed { nest: u32 },
    Missed { nest: u32 },
    Rejected(Reason),
    Unmeasured { nest: u32 },
    Recirculated,
}

impl Stage {
    fn name(&self) -> &'static str {
        match self {
            Stage::Arrived => "arrived",
            Stage::Assigned { .. } => "assigned",
            Stage::Planned { .. } => "planned",
            Stage::Thrown { .. } => "thrown",
            Stage::Ended(Fate::Placed { .. }) => "placed",
            Stage::Ended(Fate::Missed { .. }) => "missed",
            Stage::Ended(Fate::Rejected(_)) => "rejected",
            Stage::Ended(Fate::Unmeasured { .. }) => "unmeasured",
            Stage::Ended(Fate::Recirculated) => "recirculated",
        }
    }

    fn nest(&self) -> Option<u32> {
        match *self {
            Stage::Assigned { nest, .. } | Stage::Planned { nest, .. } | Stage::Thrown { nest, .. } => Some(nest),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Life {
    kind: String,
    presentation: f64,
    stage: Stage,
    last: Event,
}

/// A decision that cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SortError {
    #[error("part {part}: {why} is not a finite number")]
    NonFinite { part: u64, why: &'static str },
    #[error("part {part} is {stage}, not {expected}")]
    NotAt {
        part: u64,
        stage: &'static str,
        expected: &'static str,
    },
    #[error("the ẏ choice: {0}")]
    YDot(YDotError),
    #[error("{0}")]
    Journal(#[from] JournalError),
}

/// Counts of the parts' fates.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Summary {
    pub arrived: usize,
    pub thrown: usize,
    pub placed: usize,
    pub missed: usize,
    pub rejected: usize,
    pub unmeasured: usize,
    pub recirculated: usize,
    /// Parts with no end yet.
    pub lost: usize,
    /// placed / thrown; every part is thrown at most once. `None` before the first throw.
    pub first_throw_success_rate: Option<f64>,
}

/// The sortation run's state: the layout, its nests and every part's life.
#[derive(Debug, Clone, PartialEq)]
pub struct SortRun {
    layout: Layout,
    settings: SortSettings,
    outlines: BTreeMap<String, Vec<[f64; 2]>>,
    nests: Occupancy,
    parts: BTreeMap<u64, Life>,
    /// Each swap journalled: the pallet and its cell time, ns.
    swapped_at: std::collections::BTreeSet<(u32, u64)>,
}

/// The goal at `nest` of a part presented turned by `presentation`, rad, of a kind with
/// rotational `symmetry`: the nest's pose, φ turned back by the presentation, ẏ 0 until it is
/// chosen. A turn by a multiple of the symmetry's period leaves φ as it is, exactly.
pub fn nest_goal(nest: &crate::layout::Nest, presentation: f64, symmetry: u32) -> Goal {
    let period = TAU / f64::from(symmetry.max(1));
    let mut turn = presentation - period * (presentation / period).round();
    if turn.abs() < 1e-12 {
        turn = 0.0;
    }
    Goal {
        x: nest.pose[0],
        y: nest.pose[1],
        phi: nest.pose[2] - turn,
        y_dot: 0.0,
    }
}

impl SortRun {
    /// A run with every nest free; the layout is validated.
    pub fn new(layout: Layout, settings: SortSettings) -> Result<Self, LayoutError> {
        layout.validate()?;
        let outlines = layout
            .kinds
            .iter()
            .map(|k| {
                Ok((
                    k.name.clone(),
                    k.outline().map_err(|source| LayoutError::Shape {
                        kind: k.name.clone(),
                        source,
                    })?,
                ))
            })
            .collect::<Result<_, LayoutError>>()?;
        let nests = Occupancy::new(&layout);
        Ok(SortRun {
            layout,
            settings,
            outlines,
            nests,
            parts: BTreeMap::new(),
            swapped_at: Default::default(),
        })
    }

    fn record(&mut self, event: Event) -> Result<Event, SortError> {
        self.apply(&event)?;
        Ok(event)
    }

    /// The part's life, for a decision that would record `event`.
    fn life_of(&self, part: u64, event: &'static str) -> Result<&Life, SortError> {
        Ok(self.parts.get(&part).ok_or(JournalError::UnknownPart { part, event })?)
    }

    fn not_at(&self, part: u64, expected: &'static str) -> SortError {
        SortError::NotAt {
            part,
            stage: self.parts.get(&part).map_or("unknown", |l| l.stage.name()),
            expected,
        }
    }

    /// A part of kind `kind` came down the conveyor, lying turned by `presentation` rad.
    pub fn arrive(&mut self, part: u64, kind: &str, presentation: f64) -> Result<Event, SortError> {
        if !presentation.is_finite() {
            return Err(SortError::NonFinite {
                part,
                why: "presentation",
            });
        }
        self.record(Event::Arrived {
            part,
            kind: kind.into(),
            presentation,
        })
    }

    /// The free nest of its kind (lowest pallet id, then nest id), or its rejection.
    pub fn assign(&mut self, part: u64) -> Result<Event, SortError> {
        self.assign_among(part, &[])
    }

    /// [`SortRun::assign`], preferring the first of the free nests `usable` (nest ids; see
    /// [`SortRun::choose`]): a nest that no flight can reach now is left for a later part
    /// while another of the kind can take this one. With none of them free, the first free
    /// nest, as [`SortRun::assign`].
    pub fn assign_among(&mut self, part: u64, usable: &[u32]) -> Result<Event, SortError> {
        let life = self.life_of(part, "assigned")?;
        if life.stage != Stage::Arrived {
            return Err(self.not_at(part, "arrived"));
        }
        let event = if self.layout.kind(&life.kind).is_none() {
            Event::Rejected {
                part,
                reason: Reason::UnknownKind {
                    kind: life.kind.clone(),
                },
            }
        } else if let Some(n) = {
            let mut free = self.nests.free_nests(&self.layout, &life.kind).peekable();
            let first = free.peek().copied();
            free.find(|n| usable.contains(&n.id)).or(first)
        } {
            let goal = nest_goal(n, life.presentation, self.symmetry_of(&life.kind));
            Event::Assigned { part, nest: n.id, goal }
        } else {
            Event::Rejected {
                part,
                reason: Reason::NoFreeNest {
                    kind: life.kind.clone(),
                },
            }
        };
        self.record(event)
    }

    /// The goal to throw to: φ turned by the kind's symmetry into `band` (the orientations the
    /// landing point is reachable with), ẏ by [`choose_y_dot`] with `predict`'s flights against
    /// [`SortRun::obstacles`]; or the part's rejection.
    pub fn plan(
        &mut self,
        part: u64,
        band: &[PhiInterval],
        predict: impl FnMut(&Goal) -> Option<Vec<PoseAt>>,
    ) -> Result<Event, SortError> {
        let life = self.life_of(part, "planned")?;
        let Stage::Assigned { goal, .. } = life.stage else {
            return Err(self.not_at(part, "assigned"));
        };
        let choice = self.choose(part, &goal, band, predict)?;
        self.planned(part, choice)
    }

    /// Records for the assigned part `part` what [`SortRun::choose`] decided for its nest's
    /// goal: the goal with its clearance, or its rejection.
    pub fn planned(&mut self, part: u64, choice: Result<(Goal, Option<f64>), Reason>) -> Result<Event, SortError> {
        if !matches!(self.life_of(part, "planned")?.stage, Stage::Assigned { .. }) {
            return Err(self.not_at(part, "assigned"));
        }
        let event = match choice {
            Ok((goal, clearance)) => Event::Planned { part, goal, clearance },
            Err(reason) => Event::Rejected { part, reason },
        };
        self.record(event)
    }

    /// The free nests that want part `part`'s kind, lowest pallet id, then nest id, first.
    pub fn free_nests(&self, part: u64) -> Vec<&crate::layout::Nest> {
        let Some(life) = self.parts.get(&part) else {
            return Vec::new();
        };
        self.nests.free_nests(&self.layout, &life.kind).collect()
    }

    /// The goal at nest `nest` for part `part` (arrived or assigned), as [`SortRun::assign`]
    /// gives it: the nest's pose turned by the part's presentation, ẏ 0.
    pub fn goal_at(&self, part: u64, nest: &crate::layout::Nest) -> Option<Goal> {
        Some(self.goal_lying(nest, self.parts.get(&part)?.presentation))
    }

    /// The goal at nest `nest` for a part of its kind presented turned by `presentation`, rad,
    /// as [`SortRun::goal_at`] gives it.
    pub fn goal_lying(&self, nest: &crate::layout::Nest, presentation: f64) -> Goal {
        nest_goal(nest, presentation, self.symmetry_of(&nest.kind))
    }

    /// What [`SortRun::plan`] would decide for part `part` thrown to `goal` (its nest's, with
    /// `band` and `predict` there), recording nothing: the goal and its clearance, or why not.
    pub fn choose(
        &self,
        part: u64,
        goal: &Goal,
        band: &[PhiInterval],
        predict: impl FnMut(&Goal) -> Option<Vec<PoseAt>>,
    ) -> Result<Result<(Goal, Option<f64>), Reason>, SortError> {
        let life = self.life_of(part, "planned")?;
        let kind = self
            .layout
            .kind(&life.kind)
            .ok_or_else(|| self.not_at(part, "assigned"))?;
        let Ok(phi) = equivalent_in_band(goal.phi, kind.symmetry, band) else {
            let band = band.iter().map(|i| [i.min, i.max]).collect();
            return Ok(Err(Reason::OutOfReach { band }));
        };
        // The outline in the arm's frame, whose angle the flight's φ is.
        let (s, c) = life.presentation.sin_cos();
        let outline: Vec<[f64; 2]> = self.outlines[&life.kind]
            .iter()
            .map(|&[u, v]| [c * u - s * v, s * u + c * v])
            .collect();
        let obstacles = self.obstacles();
        let scene = Scene {
            outline: &outline,
            obstacles: &obstacles,
            options: self.settings.clearance,
            margin: self.settings.margin,
            preference: self.settings.preference,
        };
        Ok(
            match choose_y_dot(&Goal { phi, ..*goal }, &self.settings.y_dot, predict, &scene) {
                Ok(choice) => {
                    let clearance = choice.clearance.distance;
                    Ok((choice.goal, clearance.is_finite().then_some(clearance)))
                }
                Err(YDotError::Unreachable { tried }) => Err(Reason::Unreachable { tried }),
                Err(YDotError::TooClose {
                    best, y_dot, obstacle, ..
                }) => Err(Reason::NoClearPath { best, y_dot, obstacle }),
                Err(e) => return Err(SortError::YDot(e)),
            },
        )
    }

    /// The planner refused the part's throw: it is taken off the line for `reason`.
    pub fn reject(&mut self, part: u64, reason: Reason) -> Result<Event, SortError> {
        self.record(Event::Rejected { part, reason })
    }

    /// The planned part was thrown.
    pub fn thrown(&mut self, part: u64) -> Result<Event, SortError> {
        self.record(Event::Thrown { part })
    }

    /// What the camera saw of a thrown part: its pose [x, y, φ] at rest, or nothing. Placed when
    /// within [`SortSettings::position_tolerance`] of its nest and its φ within the nest's
    /// tolerance, modulo the kind's symmetry.
    pub fn observed(&mut self, part: u64, pose: Option<[f64; 3]>) -> Result<Event, SortError> {
        let life = self.life_of(part, "placed")?;
        let Stage::Thrown { nest, .. } = life.stage else {
            return Err(self.not_at(part, "thrown"));
        };
        let Some(pose) = pose else {
            return self.record(Event::Unmeasured { part });
        };
        if !pose.iter().all(|v| v.is_finite()) {
            return Err(SortError::NonFinite {
                part,
                why: "the seen pose",
            });
        }
        let n = self.layout.nest(nest).expect("an assigned nest is in the layout");
        let order = self.layout.kind(&life.kind).map_or(1, |k| k.symmetry);
        let step = TAU / order as f64;
        let dphi = (pose[2] - n.pose[2]).rem_euclid(step);
        let seated = (pose[0] - n.pose[0]).hypot(pose[1] - n.pose[1]) <= self.settings.position_tolerance
            && dphi.min(step - dphi) <= n.tolerance_phi;
        self.record(if seated {
            Event::Placed { part, nest, pose }
        } else {
            Event::Missed {
                part,
                nest,
                pose: Some(pose),
            }
        })
    }

    /// The part stays on the conveyor unthrown.
    pub fn recirculate(&mut self, part: u64) -> Result<Event, SortError> {
        self.record(Event::Recirculated { part })
    }

    /// An empty pallet replaced `pallet` at cell time `at_ns`: its nests are free, its parts
    /// no obstacles. `None` for a swap told again (a restarted scheduler hears the latest
    /// swaps once more): one journalled at that very time. (A cell resumed after it stopped
    /// has a clock that starts again.)
    pub fn pallet_swapped(&mut self, pallet: u32, at_ns: u64) -> Result<Option<Event>, SortError> {
        if self.swapped_at.contains(&(pallet, at_ns)) {
            return Ok(None);
        }
        self.record(Event::PalletSwapped { pallet, at_ns }).map(Some)
    }

    /// Every nest of `pallet` holds a part (or may: thrown and never seen).
    pub fn pallet_full(&self, pallet: u32) -> Result<bool, NestError> {
        self.nests.pallet_full(&self.layout, pallet)
    }

    /// What a flight must clear: every pallet's body, every part seated in a nest, and every
    /// part thrown and not yet seen, at its nest (it lands there before a later flight).
    pub fn obstacles(&self) -> Vec<Obstacle> {
        let pallets = self.layout.pallets.iter().map(|p| Obstacle {
            polygon: p.outline.clone(),
            owner: Owner::Pallet(p.id),
        });
        let thrown = self.parts.iter().filter_map(|(&part, l)| match l.stage {
            Stage::Thrown { nest, .. } => Some((nest, part)),
            _ => None,
        });
        let placed = self.nests.filled().chain(thrown).filter_map(|(nest, part)| {
            let n = self.layout.nest(nest)?;
            Some(Obstacle::placed(part, &self.outlines[&n.kind], n.pose))
        });
        pallets.chain(placed).collect()
    }

    /// The nest part `part` left blocked: thrown and never seen, or given up as out of reach.
    pub fn nest_blocked_by(&self, part: u64) -> Option<u32> {
        self.nests.blocked_by(part)
    }

    /// The rotational symmetry of kind `kind` (1 for a kind the layout does not have).
    fn symmetry_of(&self, kind: &str) -> u32 {
        self.layout.kind(kind).map_or(1, |k| k.symmetry)
    }

    /// The pallets, nests and kinds of part the run sorts into.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The kind of part `part`, as it arrived.
    pub fn kind_of(&self, part: u64) -> Option<&str> {
        self.parts.get(&part).map(|l| l.kind.as_str())
    }

    pub fn stage(&self, part: u64) -> Option<&Stage> {
        self.parts.get(&part).map(|l| &l.stage)
    }

    pub fn nest_state(&self, nest: u32) -> Option<NestState> {
        self.nests.state(nest)
    }

    /// The parts that arrived and have not ended, by id.
    pub fn under_way(&self) -> Vec<u64> {
        self.parts
            .iter()
            .filter(|(_, l)| !matches!(l.stage, Stage::Ended(_)))
            .map(|(&p, _)| p)
            .collect()
    }

    /// Every ended part's fate, by part id.
    pub fn fates(&self) -> BTreeMap<u64, Fate> {
        self.parts
            .iter()
            .filter_map(|(&p, l)| match &l.stage {
                Stage::Ended(f) => Some((p, f.clone())),
                _ => None,
            })
            .collect()
    }

    pub fn summary(&self) -> Summary {
        let mut s = Summary {
            arrived: self.parts.len(),
            ..Summary::default()
        };
        for l in self.parts.values() {
            match &l.stage {
                Stage::Ended(Fate::Placed { .. }) => s.placed += 1,
                Stage::Ended(Fate::Missed { .. }) => s.missed += 1,
                Stage::Ended(Fate::Rejected(_)) => s.rejected += 1,
                Stage::Ended(Fate::Unmeasured { .. }) => s.unmeasured += 1,
                Stage::Ended(Fate::Recirculated) => s.recirculated += 1,
                Stage::Thrown { .. } => {
                    s.thrown += 1;
                    s.lost += 1;
                }
                _ => s.lost += 1,
            }
        }
        s.thrown += s.placed + s.missed + s.unmeasured;
        s.first_throw_success_rate = (s.thrown > 0).then(|| s.placed as f64 / s.thrown as f64);
        s
    }
}

mod apply;

#[cfg(test)]
mod tests;
