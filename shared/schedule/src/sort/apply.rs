//! Recording an event in the run: the part's next stage and its nest's state, or why the event
//! does not fit; and the replay of a whole journal.

use super::{Fate, Life, SortRun, SortSettings, Stage};
use crate::journal::{Event, JournalError, Reason};
use crate::layout::Layout;
use crate::nests::NestError;

impl SortRun {
    /// The run the journal's `events` describe.
    pub fn replay<'e>(
        layout: Layout,
        settings: SortSettings,
        events: impl IntoIterator<Item = &'e Event>,
    ) -> Result<Self, JournalError> {
        let mut run = SortRun::new(layout, settings)?;
        for e in events {
            run.apply(e)?;
        }
        Ok(run)
    }

    /// Records `event`; false if it was ignored as a repeat of its part's last event.
    pub fn apply(&mut self, event: &Event) -> Result<bool, JournalError> {
        let part = match (event, event.part()) {
            (Event::PalletSwapped { pallet, at_ns }, _) => {
                self.nests
                    .pallet_swapped(&self.layout, *pallet)
                    .map_err(JournalError::Pallet)?;
                self.swapped_at.insert((*pallet, *at_ns));
                return Ok(true);
            }
            (_, Some(p)) => p,
            (_, None) => unreachable!("every other event names its part"),
        };
        let ev = event.name();
        if let Event::Arrived { kind, presentation, .. } = event {
            return self.arrived(part, event, kind, *presentation);
        }
        let life = self
            .parts
            .get(&part)
            .ok_or(JournalError::UnknownPart { part, event: ev })?;
        if life.last == *event {
            return Ok(false);
        }
        let out_of_order = || match &life.stage {
            s @ Stage::Ended(_) if event.is_end() => JournalError::SecondEnd {
                part,
                event: ev,
                ended: s.name(),
            },
            s => JournalError::OutOfOrder {
                part,
                event: ev,
                stage: s.name(),
            },
        };
        let nest_err = |source: NestError| JournalError::Nest { part, source };
        let check_nest = |named: u32, assigned: u32| {
            (named == assigned).then_some(()).ok_or(JournalError::WrongNest {
                part,
                event: ev,
                nest: named,
                assigned,
            })
        };
        let stage = match (event, &life.stage) {
            (&Event::Assigned { nest, goal, .. }, Stage::Arrived) => {
                let wants = self.layout.nest(nest).map(|n| n.kind.clone());
                match wants {
                    Some(w) if w != life.kind => {
                        return Err(JournalError::WrongKind {
                            part,
                            nest,
                            kind: life.kind.clone(),
                            wants: w,
                        })
                    }
                    _ => self.nests.reserve(nest, part).map_err(nest_err)?,
                }
                Stage::Assigned { nest, goal }
            }
            (&Event::Planned { goal, .. }, &Stage::Assigned { nest, .. }) => Stage::Planned { nest, goal },
            (Event::Thrown { .. }, &Stage::Planned { nest, goal }) => Stage::Thrown { nest, goal },
            (&Event::Placed { nest, .. }, &Stage::Thrown { nest: n, .. }) => {
                check_nest(nest, n)?;
                self.nests.fill(nest, part).map_err(nest_err)?;
                Stage::Ended(Fate::Placed { nest })
            }
            (&Event::Missed { nest, pose, .. }, &Stage::Thrown { nest: n, .. }) => {
                check_nest(nest, n)?;
                self.missed(part, nest, pose).map_err(nest_err)?;
                Stage::Ended(Fate::Missed { nest })
            }
            (Event::Unmeasured { .. }, &Stage::Thrown { nest, .. }) => {
                self.nests.block(nest, part).map_err(nest_err)?;
                Stage::Ended(Fate::Unmeasured { nest })
            }
            (Event::Rejected { reason, .. }, s @ (Stage::Arrived | Stage::Assigned { .. } | Stage::Planned { .. })) => {
                self.rejected(part, s.nest(), reason).map_err(nest_err)?;
                Stage::Ended(Fate::Rejected(reason.clone()))
            }
            // Also after its route to be thrown: the conveyor takes off the line a part the arm
            // never took.
            (
                Event::Recirculated { .. },
                s @ (Stage::Arrived | Stage::Assigned { .. } | Stage::Planned { .. } | Stage::Thrown { .. }),
            ) => {
                if let Some(n) = s.nest() {
                    self.nests.release(n, part).map_err(nest_err)?;
                }
                Stage::Ended(Fate::Recirculated)
            }
            _ => return Err(out_of_order()),
        };
        let life = self.parts.get_mut(&part).expect("checked above");
        life.stage = stage;
        life.last = event.clone();
        Ok(true)
    }

    /// Records part `part`'s arrival `event` (of kind `kind`, presented turned by `presentation`).
    fn arrived(&mut self, part: u64, event: &Event, kind: &str, presentation: f64) -> Result<bool, JournalError> {
        match self.parts.get(&part) {
            Some(l) if l.last == *event => Ok(false),
            Some(l) => Err(JournalError::OutOfOrder {
                part,
                event: event.name(),
                stage: l.stage.name(),
            }),
            None => {
                let life = Life {
                    kind: kind.into(),
                    presentation,
                    stage: Stage::Arrived,
                    last: event.clone(),
                };
                self.parts.insert(part, life);
                Ok(true)
            }
        }
    }

    /// Part `part` missed `nest`, seen at `pose`.
    fn missed(&mut self, part: u64, nest: u32, pose: Option<[f64; 3]>) -> Result<(), NestError> {
        // A part seen arriving in the nest's mouth may rest in it all the same: the nest is not
        // used again until its pallet is swapped.
        let goal = self.layout.nest(nest).map(|n| n.pose);
        let near = pose
            .zip(goal)
            .is_some_and(|(p, g)| (p[0] - g[0]).hypot(p[1] - g[1]) <= self.settings.clearance.mouth);
        match near {
            true => self.nests.block(nest, part),
            false => self.nests.release(nest, part),
        }
    }

    /// Part `part`, which held `nest` if any, was rejected for `reason`.
    fn rejected(&mut self, part: u64, nest: Option<u32>, reason: &Reason) -> Result<(), NestError> {
        if let Some(n) = nest {
            // No throw reaches the nest: it is not tried again until its pallet is swapped.
            let unreachable = matches!(
                reason,
                Reason::OutOfReach { .. } | Reason::Unreachable { .. } | Reason::NoClearPath { .. }
            );
            match unreachable {
                true => self.nests.block(n, part),
                false => self.nests.release(n, part),
            }
        } else if let Reason::NoFreeNest { kind } = reason {
            // A nest of its kind waits for one that may hold its part but was never seen to:
            // the part gives it up, so that its pallet is swapped.
            match self.nests.stuck(&self.layout, kind).map(|n| n.id) {
                Some(n) => self.nests.give_up(n, part),
                None => Ok(()),
            }
        } else {
            Ok(())
        }
    }
}
