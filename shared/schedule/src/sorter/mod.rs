//! The sort's decisions part by part, over a [`SortRun`]: the nest, goal and virtual goal of
//! each arriving part, what to do with the planner's answer, and what the camera's outcome
//! teaches: each goal is learned with the loop of section V-B ([`Lessons`]). Every event decided is a [`Note`] for the caller to journal (and
//! sync) before it acts on the call's [`Action`]; the prediction cache of landing curves and
//! flights is kept for the run.

mod kinds;
mod predictions;

pub use kinds::Presented;
pub use predictions::PredictionOptions;

use std::collections::BTreeMap;
use throwcell_learn::{Lessons, Measurement, Memory, PhiBand, BAND_INSET};
use throwcell_model::{Goal, Lying};

use crate::journal::{Event, Reason};
use crate::schedule::{Action, Note, Reply, Request, Routing, Schedule};
use crate::sort::{Fate, SortError, SortRun, Stage};
use kinds::Kind;
use predictions::Predictions;

/// A throw on its way: the goal the planner was asked for (the virtual goal) and the nest's.
struct Aimed {
    kind: usize,
    goal: Goal,
    virtual_goal: Goal,
    /// The release state of the plan thrown.
    release: Option<[f64; 4]>,
}

/// The sort of a run's parts.
pub struct Sorter<'a> {
    run: SortRun,
    parts: u64,
    /// The cell's kinds of part as they may lie, by the conveyor's (kind, presentation) order.
    kinds: Vec<Kind<'a>>,
    cache: Predictions<'a>,
    lessons: Lessons,
    aimed: BTreeMap<u64, Aimed>,
    /// Each part's index into `kinds`: its kind lying as it came.
    lying: BTreeMap<u64, usize>,
    notes: Vec<Note>,
}

impl<'a> Sorter<'a> {
    /// The sort of `parts` parts on `run` (new, or replayed from its journal), of the kinds
    /// `presented`, aimed with what `lessons` holds.
    pub fn new(
        run: SortRun,
        parts: u64,
        presented: Vec<Presented<'a>>,
        options: PredictionOptions,
        lessons: Lessons,
    ) -> Self {
        Sorter {
            run,
            parts,
            kinds: Kind::group(presented),
            cache: Predictions::new(options),
            lessons,
            aimed: BTreeMap::new(),
            lying: BTreeMap::new(),
            notes: Vec::new(),
        }
    }

    /// The same sort, taking the landing curves `traced` has instead of tracing them.
    pub fn with_traced(self, traced: throwcell_model::TracedCurves) -> Self {
        Sorter {
            cache: self.cache.with_traced(traced),
            ..self
        }
    }

    /// The notes of the decisions made since the last call, oldest first.
    pub fn take_notes(&mut self) -> Vec<Note> {
        std::mem::take(&mut self.notes)
    }

    pub fn run(&self) -> &SortRun {
        &self.run
    }

    pub fn lessons(&self) -> &Lessons {
        &self.lessons
    }

    /// Every part the conveyor brings has come to an end.
    pub fn done(&self) -> bool {
        let s = self.run.summary();
        s.arrived as u64 >= self.parts && s.lost == 0
    }

    /// Notes a decision's event, or its refusal.
    fn decided(&mut self, event: Result<Event, SortError>) -> Option<Event> {
        match event {
            Ok(e) => {
                self.notes.push(Note::Event(e.clone()));
                Some(e)
            }
            Err(e) => {
                self.notes.push(Note::Refused(e));
                None
            }
        }
    }

    /// The nest, the goal and the plan request (or the route) of part `id`, of the conveyor's
    /// kind lying as `lying` says.
    pub fn part(&mut self, id: u64, lying: Lying) -> Action {
        let known = (self.kinds.iter()).position(|k| k.presented.lying == lying);
        if let Some(stage) = self.run.stage(id).cloned() {
            // Seen before: a resumed run whose journal already holds this part.
            if let Some(h) = known {
                self.lying.insert(id, h);
            }
            return self.resume(id, &stage);
        }
        // A kind (or presentation) the cell does not know arrives by its number: no nest wants it.
        let (name, turn) = match known {
            Some(h) => {
                self.lying.insert(id, h);
                (self.kinds[h].presented.name.clone(), self.kinds[h].presented.turn)
            }
            None => (lying.to_string(), 0.0),
        };
        let e = self.run.arrive(id, &name, turn);
        self.decided(e);
        let usable = self.usable_nest(id);
        let e = self.run.assign_among(id, usable.as_ref().map(|(n, _)| *n).as_slice());
        match self.decided(e) {
            Some(Event::Assigned { nest, .. }) => {
                let chosen = usable.filter(|(n, _)| *n == nest).map(|(_, c)| c);
                self.plan(id, chosen)
            }
            Some(other) => self.ended_before_throw(id, &other),
            None => Action::route(Routing::Reject),
        }
    }

    /// A part of a resumed run that arrives again.
    fn resume(&mut self, id: u64, stage: &Stage) -> Action {
        match stage {
            Stage::Arrived => {
                let e = self.run.assign(id);
                match self.decided(e) {
                    Some(Event::Assigned { .. }) => self.plan(id, None),
                    Some(other) => self.ended_before_throw(id, &other),
                    None => Action::route(Routing::Reject),
                }
            }
            Stage::Assigned { .. } => self.plan(id, None),
            Stage::Planned { goal, .. } => match self.lying.get(&id).copied() {
                Some(k) => self.aim(id, k, *goal),
                None => Action::route(Routing::Reject),
            },
            // Its route may not have been sent: the conveyor passes over a route for a part
            // it no longer holds.
            Stage::Thrown { nest, .. } => Action::Route {
                route: Routing::Throw,
                nest: Some(*nest),
            },
            Stage::Ended(Fate::Placed { .. } | Fate::Missed { .. } | Fate::Unmeasured { .. }) => {
                self.passed_over(Some(id), "a part thrown before arrived again");
                Action::None
            }
            Stage::Ended(Fate::Rejected(_)) => Action::route(Routing::Reject),
            Stage::Ended(Fate::Recirculated) => Action::route(Routing::Recirculate),
        }
    }

    fn passed_over(&mut self, part: Option<u64>, what: &'static str) {
        self.notes.push(Note::PassedOver { part, what });
    }

    fn ended_before_throw(&self, id: u64, event: &Event) -> Action {
        match event {
            Event::Rejected { .. } => self.reject(id),
            _ => Action::route(Routing::Recirculate),
        }
    }

    /// The first free nest for part `id` that a flight can reach now, with the goal and
    /// clearance [`SortRun::choose`] gives there.
    fn usable_nest(&mut self, id: u64) -> Option<(u32, (Goal, Option<f64>))> {
        let k = self.lying.get(&id).copied()?;
        let nests: Vec<(u32, Goal)> = (self.run.free_nests(id).into_iter())
            .filter_map(|n| Some((n.id, self.run.goal_at(id, n)?)))
            .collect();
        for (nest, goal) in nests {
            let band = self.cache.prepare(&self.kinds, self.run.layout(), k, &goal);
            let cache = &self.cache;
            if let Ok(Ok(choice)) = self.run.choose(id, &goal, &band, |g: &Goal| cache.flight(k, g)) {
                return Some((nest, choice));
            }
        }
        None
    }

    /// Chooses the goal's orientation and ẏ (unless `chosen` already holds them, from
    /// [`Sorter::usable_nest`]), then aims the throw.
    fn plan(&mut self, id: u64, chosen: Option<(Goal, Option<f64>)>) -> Action {
        let Some(Stage::Assigned { goal, .. }) = self.run.stage(id).cloned() else {
            return Action::route(Routing::Reject);
        };
        let Some(k) = self.lying.get(&id).copied() else {
            return Action::route(Routing::Reject);
        };
        let band = self.cache.prepare(&self.kinds, self.run.layout(), k, &goal);
        let cache = &self.cache;
        let event = match chosen {
            Some(choice) => self.run.planned(id, Ok(choice)),
            None => self.run.plan(id, &band, |g: &Goal| cache.flight(k, g)),
        };
        match self.decided(event) {
            Some(Event::Planned { goal, .. }) => self.aim(id, k, goal),
            Some(other) => self.ended_before_throw(id, &other),
            None => Action::route(Routing::Reject),
        }
    }

    /// Prepares every nest of the layout for its kinds, so that no part waits for a landing
    /// curve to be traced.
    pub fn prepare_nests(&mut self) {
        while self.prepare_one() {}
    }

    /// Prepares the next nest not prepared yet for one of its kinds; false when all are. A
    /// restarted scheduler serves at once and prepares the nests between parts: a part that
    /// comes first waits only for its own nest's curves.
    pub fn prepare_one(&mut self) -> bool {
        // Every way its kind may lie: the goal's φ turned back by the presentation.
        let next = (self.run.layout().nests())
            .flat_map(|n| {
                let kinds = self
                    .kinds
                    .iter()
                    .enumerate()
                    .filter(|(_, k)| k.presented.name == n.kind);
                kinds.map(|(k, kind)| (k, self.run.goal_lying(n, kind.presented.turn)))
            })
            .find(|(k, g)| !self.cache.is_prepared(*k, g));
        match next {
            Some((k, goal)) => {
                self.cache.prepare(&self.kinds, self.run.layout(), k, &goal);
                true
            }
            None => false,
        }
    }

    /// The plan request for the throw of kind `k` to `goal`, aimed at the virtual goal its own
    /// throws taught; at a goal not thrown to yet, at the one that what was learned at other
    /// goals gives ([`Sorter::transferred`]).
    fn aim(&mut self, id: u64, k: usize, goal: Goal) -> Action {
        let mut braking = self.cache.braking(k, &goal);
        let (virtual_goal, learned_throws) = match self.lessons.aim(&self.kinds[k].learned_as(), &goal) {
            Some((virtual_goal, throws)) => {
                let at = Goal {
                    phi: virtual_goal.phi,
                    ..goal
                };
                if let Some((b, _)) = self.cache.curve_release(&self.kinds, k, &at) {
                    braking = b.or(braking);
                }
                (virtual_goal, throws as usize)
            }
            None => self.transferred(k, &goal, &mut braking),
        };
        self.aimed.insert(
            id,
            Aimed {
                kind: k,
                goal,
                virtual_goal,
                release: None,
            },
        );
        let presented = &self.kinds[k].presented;
        Action::Request(Request {
            lying: presented.lying,
            goal,
            virtual_goal,
            braking,
            learned_throws,
            preview: false,
        })
    }

    /// The virtual goal of kind `k`'s first throw to `goal`, and the throws it was learned from:
    /// the transfer's correction looked up at the goal's predicted release state, then again at
    /// the release state that the nest's landing curves give for the orientation the first
    /// look-up aims at (the throw's own but for the few mm and cm/s the virtual goal also
    /// moves, so no plan is made to find it), with the braking found there.
    fn transferred(&self, k: usize, goal: &Goal, braking: &mut Option<f64>) -> (Goal, usize) {
        let transfer = self.lessons.transfer(&self.kinds[k].learned_as());
        let learned_throws = transfer.as_ref().map_or(0, |t| t.throws());
        let (Some(transfer), Some(u)) = (transfer, self.cache.release(k, goal)) else {
            return (*goal, learned_throws);
        };
        let first = transfer.start(goal, &u);
        let at = Goal {
            phi: first.virtual_goal.phi,
            ..*goal
        };
        let virtual_goal = match self.cache.curve_release(&self.kinds, k, &at) {
            Some((b, u)) => {
                *braking = b.or(*braking);
                transfer.refine(goal, &first, &u).unwrap_or(first).virtual_goal
            }
            None => first.virtual_goal,
        };
        (virtual_goal, learned_throws)
    }

    /// The conveyor took part `id` off the line unthrown (the arm never took it): a part still
    /// on its way is recirculated, its nest free again.
    pub fn off_the_line(&mut self, id: u64) {
        if matches!(self.run.stage(id), None | Some(Stage::Ended(_))) {
            return;
        }
        self.aimed.remove(&id);
        let e = self.run.recirculate(id);
        self.decided(e);
    }

    /// An empty pallet replaced `pallet` at cell time `at_ns`.
    pub fn pallet_swapped(&mut self, pallet: u32, at_ns: u64) {
        let e = match self.run.pallet_swapped(pallet, at_ns) {
            Ok(None) => return self.passed_over(None, "a pallet swap heard before"),
            Ok(Some(e)) => Ok(e),
            Err(e) => Err(e),
        };
        self.decided(e);
    }

    /// The planner's answer for part `id`: the release state of its plan, or the band of
    /// orientations [min, max] it named in refusing.
    pub fn plan_reply(&mut self, id: u64, plan: Result<[f64; 4], Vec<[f64; 2]>>) -> Action {
        match plan {
            Ok(release) => {
                if let Some(aimed) = self.aimed.get_mut(&id) {
                    aimed.release = Some(release);
                }
                let e = self.run.thrown(id);
                self.decided(e);
                match self.run.stage(id) {
                    Some(Stage::Thrown { nest, .. }) => Action::Route {
                        route: Routing::Throw,
                        nest: Some(*nest),
                    },
                    _ => Action::route(Routing::Throw),
                }
            }
            Err(band) => {
                self.aimed.remove(&id);
                let event = self.run.reject(id, Reason::OutOfReach { band });
                self.decided(event);
                self.reject(id)
            }
        }
    }

    /// Routes a rejected part off the line, naming the nest it gave up, if it blocked one.
    fn reject(&self, id: u64) -> Action {
        Action::Route {
            route: Routing::Reject,
            nest: self.run.nest_blocked_by(id),
        }
    }

    /// What the camera measured of part `id`'s throw at its goal's time, if it did.
    pub fn outcome(&mut self, id: u64, m: Option<&Measurement>) {
        if let Some(Stage::Ended(_)) = self.run.stage(id) {
            return self.passed_over(Some(id), "an outcome heard before");
        }
        let event = self.run.observed(id, m.map(|m| [m.z.x, m.z.y, m.z.phi]));
        self.decided(event);
        if let (Some(m), Some(aimed)) = (m, self.aimed.remove(&id)) {
            // The loop's reachable set: the orientations the nest's landing curves reach.
            let band = self
                .cache
                .band(&self.kinds, aimed.kind, &aimed.goal)
                .unwrap_or_default();
            let reach = PhiBand::new(band, BAND_INSET);
            let kind = self.kinds[aimed.kind].learned_as();
            let goals = (&aimed.goal, &aimed.virtual_goal);
            let outcome = self.lessons.learn(&kind, goals, m, aimed.release, &reach);
            self.notes.push(Note::Learned {
                part: id,
                kind,
                outcome,
            });
        }
    }
}

impl Schedule for Sorter<'_> {
    fn part(&mut self, id: u64, lying: Lying) -> Action {
        Sorter::part(self, id, lying)
    }

    fn plan(&mut self, id: u64, reply: &Reply) -> Action {
        let reply = match reply {
            Reply::Planned { release } => Ok(*release),
            Reply::Refused { band, .. } => Err(band.iter().map(|i| [i.min, i.max]).collect()),
        };
        self.plan_reply(id, reply)
    }

    fn outcome(&mut self, id: u64, measured: Option<&Measurement>) {
        Sorter::outcome(self, id, measured)
    }

    fn done(&self) -> bool {
        Sorter::done(self)
    }

    fn take_notes(&mut self) -> Vec<Note> {
        Sorter::take_notes(self)
    }

    fn memory(&self) -> Option<&Memory> {
        Some(self.lessons.memory())
    }

    fn pallet_swapped(&mut self, pallet: u32, at_ns: u64) {
        Sorter::pallet_swapped(self, pallet, at_ns)
    }

    fn off_the_line(&mut self, id: u64) {
        Sorter::off_the_line(self, id)
    }

    /// Prepares a nest's landing curves and flights (see [`Sorter::prepare_one`]).
    fn prepare(&mut self) -> bool {
        self.prepare_one()
    }
}

#[cfg(test)]
mod tests;
