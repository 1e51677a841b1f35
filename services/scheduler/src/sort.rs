//! The sort schedule on the bus: [`SortRun`] decides, this keeps its journal and the learned
//! corrections, and asks the model for the flights and reachable bands it decides on.
//!
//! Every event is appended to the journal and synced to disk before the scheduler acts on it
//! (sends a plan request or a route). A scheduler started on an existing journal replays it
//! and goes on from there.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::path::PathBuf;
use throwcell_bus::topics::{ConveyorPart, PlanIntent, PlanStatus, PlanTrajectory, Route, ThrowOutcome};
use throwcell_config::CellConfig;
use throwcell_learn::{Learned, Memory, SameGoal, Sample};
use throwcell_model::{Cell, FlightModel, Goal, PhiInterval, SearchOptions};
use throwcell_plan::Planner;
use throwcell_schedule::{
    descent_angle, equivalent_in_band, parse_journal, sample_flight, Curves, Event, Fate, PoseAt, Reason, SortRun,
    Stage,
};

use crate::{band, refusal_name, Failure, Out};

/// A throw on its way: the goal the planner was asked for (the virtual goal) and the nest's.
struct Aimed {
    kind: usize,
    goal: Goal,
    virtual_goal: Goal,
    /// The release state of the plan thrown.
    release: Option<[f64; 4]>,
}

/// A goal's release state (θ_t, θ̇_t, l_t, t_f), its flight when it comes down steeply enough
/// into its nest, and the braking that reaches it, rad/s²; `None`s when none does.
type Prediction = (Option<[f64; 4]>, Option<Vec<PoseAt>>, Option<f64>);

/// One kind of part lying one way on the arm (a presentation), as the scheduler plans for it:
/// the cell throwing it and the flight model of each braking the planner may use, in the
/// order it tries them. Built once at the start and kept for the process's life, as the
/// landing curves traced with them are.
struct Kind {
    name: String,
    /// Its kind and presentation indices, and the presentation's turn, rad.
    kind: u32,
    presentation: u32,
    turn: f64,
    cell: &'static Cell,
    brakings: Vec<(f64, &'static dyn FlightModel)>,
    symmetry: u32,
    /// Its outline about its centre of mass as it lies.
    outline: Vec<[f64; 2]>,
    /// The first presentation of its kind lying the same shape (turned round onto a face its
    /// symmetry makes the same, or turned over if it is mirror-symmetric): the throws are the
    /// same, so it learns with it.
    learns_with: u32,
    /// The index into the scheduler's kinds of that presentation: its landing curves are this
    /// one's.
    traced_as: usize,
}

impl Kind {
    /// The braking (rad/s²) whose flight model `model` is.
    fn braking_of(&self, model: &dyn FlightModel) -> Option<f64> {
        self.brakings
            .iter()
            .find(|(_, m)| std::ptr::addr_eq(*m, model))
            .map(|(b, _)| *b)
    }

    /// Kind `kind` of `config` lying as its presentation `presentation` says.
    fn new(config: &CellConfig, kind: usize, presentation: usize) -> Result<Kind, String> {
        let (lying, turn) = config.presented(kind, presentation).map_err(|e| e.to_string())?;
        let cell = config.cell_presented(kind, presentation).map_err(|e| e.to_string())?;
        let model = config
            .flight_model_presented(kind, presentation, &cell)
            .map_err(|e| e.to_string())?;
        let planner = &config.planner;
        let cell: &'static Cell = Box::leak(Box::new(cell));
        let model: &'static dyn FlightModel = Box::leak(model);
        let planner = Planner::new(cell, model, planner.clone()).map_err(|e| format!("planner settings: {e}"))?;
        let brakings = planner
            .brakings()
            .into_iter()
            .map(|(b, m)| (b, m.map_or(model, |m| &*Box::leak(m))))
            .collect();
        Ok(Kind {
            name: lying.name,
            kind: kind as u32,
            presentation: presentation as u32,
            turn,
            cell,
            brakings,
            symmetry: lying.symmetry,
            outline: lying.shape.outline_about_com().map_err(|e| e.to_string())?,
            learns_with: presentation as u32,
            // Set by the scheduler once it knows the kinds before it.
            traced_as: usize::MAX,
        })
    }

    /// Is its outline `other`'s, as a set of vertices?
    fn same_shape(&self, other: &Kind) -> bool {
        let near = |p: &[f64; 2], q: &[f64; 2]| (p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9;
        self.outline.len() == other.outline.len()
            && self.outline.iter().all(|p| other.outline.iter().any(|q| near(p, q)))
    }

    /// What it learns under: a kind lying another way flies otherwise.
    fn learned_as(&self) -> String {
        match self.learns_with {
            0 => self.name.clone(),
            p => format!("{}@{p}", self.name),
        }
    }
}

pub struct Sorting {
    run: SortRun,
    journal: File,
    journal_path: PathBuf,
    parts: u64,
    /// The cell's kinds of part, by the conveyor's kind index.
    kinds: Vec<Kind>,
    search: SearchOptions,
    samples: usize,
    approach: f64,
    y_dots: Vec<f64>,
    memory: Memory,
    /// Where `memory` is kept after every throw it learned from.
    state: Option<PathBuf>,
    /// The landing curves at each (kind traced, nest point x, y bits) planned for, and their
    /// band; and each (kind, x, y bits) whose goals' flights are predicted.
    curves: BTreeMap<(usize, u64, u64), (Curves<'static>, Vec<PhiInterval>)>,
    prepared: std::collections::BTreeSet<(usize, u64, u64)>,
    /// Each (kind, goal bits) predicted: its release state, and its flight if it comes down
    /// steeply enough into its nest.
    predictions: BTreeMap<(usize, [u64; 4]), Prediction>,
    /// A throw off by more than this is not learned from.
    max_error: Goal,
    aimed: BTreeMap<u64, Aimed>,
    /// Each part's index into `kinds`: its kind lying as it came.
    lying: BTreeMap<u64, usize>,
}

/// Which layout the parts go into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LayoutChoice {
    /// `[sort]`'s pallets, the largest clearance preferred.
    Sort,
    /// `[assemble]`'s stack, the steepest final approach preferred.
    Assemble,
}

impl Sorting {
    /// The sort of `parts` parts into the config's `layout`, journalled at `journal` (resumed
    /// from it when it exists), what the throws teach kept at `state` (read back when it exists).
    pub fn start(
        config: &CellConfig,
        layout: LayoutChoice,
        parts: u64,
        journal: PathBuf,
        state: Option<PathBuf>,
    ) -> Result<Sorting, String> {
        let (layout, settings) = match layout {
            LayoutChoice::Sort => (config.layout(), config.sort.settings()),
            LayoutChoice::Assemble => (config.assembly(), config.assembly_settings()),
        };
        let layout = layout.map_err(|e| e.to_string())?;
        let y_dots = settings.y_dot.values().map_err(|e| e.to_string())?;
        let run = match std::fs::read_to_string(&journal) {
            Ok(text) => {
                let events = parse_journal(&text).map_err(|e| format!("{}: {e}", journal.display()))?;
                tracing::info!(events = events.len(), path = %journal.display(), "resuming from the journal");
                SortRun::replay(layout, settings, &events).map_err(|e| format!("{}: {e}", journal.display()))?
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                SortRun::new(layout, settings).map_err(|e| e.to_string())?
            }
            Err(e) => return Err(format!("cannot read {}: {e}", journal.display())),
        };
        let file = File::options()
            .create(true)
            .append(true)
            .open(&journal)
            .map_err(|e| format!("cannot open {}: {e}", journal.display()))?;
        let mut kinds = Vec::new();
        for k in 0..config.parts().count() {
            for presentation in 0..config.presentations(k) {
                let mut lying = Kind::new(config, k, presentation)?;
                lying.traced_as = kinds.len();
                if let Some((i, first)) = (kinds.iter().enumerate())
                    .find(|(_, o): &(usize, &Kind)| o.kind == lying.kind && o.same_shape(&lying))
                {
                    lying.learns_with = first.presentation;
                    lying.traced_as = i;
                }
                kinds.push(lying);
            }
        }
        Ok(Sorting {
            run,
            journal: file,
            journal_path: journal,
            parts,
            kinds,
            search: SearchOptions::default(),
            samples: config.sort.flight_samples,
            approach: config.sort.approach,
            y_dots,
            memory: match &state {
                Some(path) => crate::state::read(path)?,
                None => Memory::default(),
            },
            state,
            curves: BTreeMap::new(),
            prepared: Default::default(),
            predictions: BTreeMap::new(),
            max_error: config.learn.settings(None).map_err(|e| e.to_string())?.max_error,
            aimed: BTreeMap::new(),
            lying: BTreeMap::new(),
        })
    }

    /// Every part the conveyor brings has come to an end.
    pub fn done(&self) -> bool {
        let s = self.run.summary();
        s.arrived as u64 >= self.parts && s.lost == 0
    }

    /// Appends `event` to the journal and syncs it.
    fn journal(&mut self, event: &Event) -> Result<(), Failure> {
        let line = event.to_line();
        writeln!(self.journal, "{line}")
            .and_then(|_| self.journal.sync_data())
            .map_err(|e| Failure::Journal(format!("cannot write {}: {e}", self.journal_path.display())))
    }

    /// Records the outcome of a decision.
    fn decided(&mut self, event: Result<Event, throwcell_schedule::SortError>) -> Result<Option<Event>, Failure> {
        match event {
            Ok(e) => {
                self.journal(&e)?;
                Ok(Some(e))
            }
            Err(e) => {
                tracing::warn!(error = %e, "decision refused");
                Ok(None)
            }
        }
    }

    pub fn part(&mut self, part: &ConveyorPart, out: &mut Out) -> Result<(), Failure> {
        // Timed for the summary's `planner_ms` only: nothing is decided by it.
        let started = std::time::Instant::now();
        let result = self.decide(part, out);
        let decide_ms = started.elapsed().as_secs_f64() * 1e3;
        tracing::info!(event = "decided", part = part.part_id, decide_ms, "part decided");
        result
    }

    /// The nest, the goal and the plan request (or the route) of an arriving part.
    fn decide(&mut self, part: &ConveyorPart, out: &mut Out) -> Result<(), Failure> {
        let (id, t) = (part.part_id, part.header.time_ns);
        if let Some(stage) = self.run.stage(id).cloned() {
            // Seen before: a resumed run whose journal already holds this part.
            if let Some(h) = self.lying_of(part) {
                self.lying.insert(id, h);
            }
            return self.resume(id, t, &stage, out);
        }
        // A kind (or presentation) the cell does not know arrives by its number: no nest wants it.
        let (kind, turn) = match self.lying_of(part) {
            Some(h) => {
                self.lying.insert(id, h);
                (self.kinds[h].name.clone(), self.kinds[h].turn)
            }
            None => (format!("#{}/{}", part.kind, part.presentation), 0.0),
        };
        let e = self.run.arrive(id, &kind, turn);
        self.decided(e)?;
        let usable = self.usable_nest(id);
        let e = self.run.assign_among(id, usable.as_ref().map(|(n, _)| *n).as_slice());
        let Some(event) = self.decided(e)? else {
            return route(out, id, t, Route::Reject);
        };
        match event {
            Event::Assigned { nest, goal, .. } => {
                tracing::info!(
                    event = "assigned",
                    part = id,
                    nest,
                    x = goal.x,
                    y = goal.y,
                    phi_deg = goal.phi.to_degrees(),
                    "part assigned to a nest"
                );
                let chosen = usable.filter(|(n, _)| *n == nest).map(|(_, c)| c);
                self.plan(id, t, chosen, out)
            }
            other => self.ended_before_throw(id, t, &other, out),
        }
    }

    /// A part of a resumed run that arrives again.
    fn resume(&mut self, id: u64, t: u64, stage: &Stage, out: &mut Out) -> Result<(), Failure> {
        match stage {
            Stage::Arrived => {
                let e = self.run.assign(id);
                match self.decided(e)? {
                    Some(Event::Assigned { .. }) => self.plan(id, t, None, out),
                    Some(other) => self.ended_before_throw(id, t, &other, out),
                    None => route(out, id, t, Route::Reject),
                }
            }
            Stage::Assigned { .. } => self.plan(id, t, None, out),
            Stage::Planned { goal, .. } => {
                let goal = *goal;
                let Some(k) = self.kind_index(id) else {
                    return route(out, id, t, Route::Reject);
                };
                let release = self.predictions.get(&goal_key(k, &goal)).and_then(|(u, ..)| *u);
                self.aim(id, t, k, goal, release, out)
            }
            // Its route may not have been sent: the conveyor passes over a route for a part
            // it no longer holds.
            Stage::Thrown { nest, .. } => Ok(out.throw_to(id, t, *nest)?),
            Stage::Ended(Fate::Placed { .. } | Fate::Missed { .. } | Fate::Unmeasured { .. }) => {
                tracing::info!(part = id, "a part thrown before arrived again: passed over");
                Ok(())
            }
            Stage::Ended(Fate::Rejected(_)) => route(out, id, t, Route::Reject),
            Stage::Ended(Fate::Recirculated) => route(out, id, t, Route::Recirculate),
        }
    }

    fn ended_before_throw(&mut self, id: u64, t: u64, event: &Event, out: &mut Out) -> Result<(), Failure> {
        match event {
            Event::Rejected { reason, .. } => {
                tracing::warn!(event = "rejected", part = id, reason = %describe(reason), "part rejected");
                self.reject(out, id, t)
            }
            _ => {
                tracing::info!(event = "recirculated", part = id, "part recirculated");
                route(out, id, t, Route::Recirculate)
            }
        }
    }

    /// The first free nest for part `id` that a flight can reach now, with the goal and
    /// clearance [`SortRun::choose`] gives there.
    fn usable_nest(&mut self, id: u64) -> Option<(u32, (Goal, Option<f64>))> {
        let k = self.kind_index(id)?;
        let nests: Vec<(u32, Goal)> = self
            .run
            .free_nests(id)
            .into_iter()
            .filter_map(|n| Some((n.id, self.run.goal_at(id, n)?)))
            .collect();
        for (nest, goal) in nests {
            let Some(band) = self.prepare(k, &goal) else {
                continue;
            };
            let predictions = &self.predictions;
            let predict = |g: &Goal| {
                predictions
                    .get(&goal_key(k, g))
                    .and_then(|(_, flight, _)| flight.clone())
            };
            if let Ok(Ok(choice)) = self.run.choose(id, &goal, &band, predict) {
                return Some((nest, choice));
            }
        }
        None
    }

    /// The index into `kinds` of part `id` (its kind lying as it came), if the cell knows it.
    fn kind_index(&self, id: u64) -> Option<usize> {
        self.lying.get(&id).copied()
    }

    /// The index into `kinds` of `part`'s kind lying as it does, if the cell knows it.
    fn lying_of(&self, part: &ConveyorPart) -> Option<usize> {
        self.kinds
            .iter()
            .position(|k| k.kind == part.kind && k.presentation == part.presentation)
    }

    /// Chooses the goal's orientation and ẏ (unless `chosen` already holds them, from
    /// [`Sorting::usable_nest`]), then asks for the throw.
    fn plan(&mut self, id: u64, t: u64, chosen: Option<(Goal, Option<f64>)>, out: &mut Out) -> Result<(), Failure> {
        let Some(Stage::Assigned { goal, .. }) = self.run.stage(id).cloned() else {
            return route(out, id, t, Route::Reject);
        };
        let Some(k) = self.kind_index(id) else {
            return route(out, id, t, Route::Reject);
        };
        let Some(band) = self.prepare(k, &goal) else {
            return route(out, id, t, Route::Reject);
        };
        let predictions = &self.predictions;
        let predict = |g: &Goal| {
            predictions
                .get(&goal_key(k, g))
                .and_then(|(_, flight, _)| flight.clone())
        };
        let event = match chosen {
            Some(choice) => self.run.planned(id, Ok(choice)),
            None => self.run.plan(id, &band, predict),
        };
        match self.decided(event)? {
            Some(Event::Planned { goal, clearance, .. }) => {
                let release = self.predictions.get(&goal_key(k, &goal)).and_then(|(u, ..)| *u);
                tracing::info!(
                    event = "planned",
                    part = id,
                    phi_deg = goal.phi.to_degrees(),
                    y_dot = goal.y_dot,
                    clearance_mm = clearance.map(|c| c * 1e3),
                    "goal chosen"
                );
                self.aim(id, t, k, goal, release, out)
            }
            Some(other) => self.ended_before_throw(id, t, &other, out),
            None => route(out, id, t, Route::Reject),
        }
    }

    /// The reachable band at `goal`'s point for kind `k`, and the prediction of every goal
    /// [`SortRun::plan`] may try there (the symmetric orientation in the band, at each candidate
    /// ẏ), computed once per kind and nest point: its landing curves over the candidate ẏ and
    /// brakings are traced then. They depend on the nest and the kind alone, so later parts
    /// reuse them; only the obstacles they are checked against change.
    fn prepare(&mut self, k: usize, goal: &Goal) -> Option<Vec<PhiInterval>> {
        // A presentation of the same shape as an earlier one has its curves.
        let traced_as = self.kinds[k].traced_as;
        let point = (traced_as, goal.x.to_bits(), goal.y.to_bits());
        if !self.curves.contains_key(&point) {
            let traced = &self.kinds[traced_as];
            let models: Vec<&'static dyn FlightModel> = traced.brakings.iter().map(|&(_, m)| m).collect();
            let curves = Curves::trace(&models, traced.cell, [goal.x, goal.y], &self.y_dots, &self.search);
            let band = curves.reach();
            self.curves.insert(point, (curves, band));
        }
        let (curves, band) = &self.curves[&point];
        if !self.prepared.insert((k, goal.x.to_bits(), goal.y.to_bits())) {
            return Some(band.clone());
        }
        // The nest's floor tilt, and how much more steeply the part must come down onto it.
        let tilt = self
            .run
            .layout()
            .nests()
            .find(|n| n.pose[0] == goal.x && n.pose[1] == goal.y)
            .map_or(0.0, |n| n.floor_tilt);
        let traced = &self.kinds[traced_as];
        if let Ok(phi) = equivalent_in_band(goal.phi, self.kinds[k].symmetry, band) {
            for &y_dot in &self.y_dots {
                let g = Goal { phi, y_dot, ..*goal };
                let prediction = match curves.release(&g) {
                    Some((m, u)) => {
                        let flight = sample_flight(m, &u, self.samples);
                        let steep = descent_angle(&flight, y_dot).is_some_and(|d| d >= tilt + self.approach);
                        (
                            Some([u.theta, u.theta_dot, u.radius, u.flight_time]),
                            steep.then_some(flight),
                            traced.braking_of(m),
                        )
                    }
                    None => (None, None, None),
                };
                self.predictions.insert(goal_key(k, &g), prediction);
            }
        }
        Some(band.clone())
    }

    /// Prepares every nest of the layout for its kind (see [`Sorting::prepare`]), so that no
    /// part waits for a landing curve to be traced. Called once the scheduler's subscriptions
    /// stand: parts that arrive meanwhile wait in them.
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
                let kinds = self.kinds.iter().enumerate().filter(|(_, k)| k.name == n.kind);
                kinds.map(|(k, kind)| (k, self.run.goal_lying(n, kind.turn)))
            })
            .find(|(k, g)| !self.prepared.contains(&(*k, g.x.to_bits(), g.y.to_bits())));
        match next {
            Some((k, goal)) => {
                self.prepare(k, &goal);
                true
            }
            None => false,
        }
    }

    /// Asks the planner for the throw to `goal` (whose release state is `release`), aimed at
    /// the virtual goal that what was learned at other goals gives. The correction is looked
    /// up at the goal's release state, then again at the release state that the nest's landing
    /// curves give for the orientation the first look-up aims at: the throw's own but for the
    /// few mm and cm/s the virtual goal also moves, so no plan is made to find it.
    fn aim(
        &mut self,
        id: u64,
        t: u64,
        k: usize,
        goal: Goal,
        release: Option<[f64; 4]>,
        out: &mut Out,
    ) -> Result<(), Failure> {
        let transfer = self.memory.transfer(&self.kinds[k].learned_as());
        let learned_throws = transfer.as_ref().map_or(0, |t| t.throws());
        let mut braking = self.predictions.get(&goal_key(k, &goal)).and_then(|(.., b)| *b);
        let virtual_goal = match (transfer, release) {
            (Some(transfer), Some(u)) => {
                let first = transfer.start(&goal, &u);
                match self.curve_release(
                    k,
                    &Goal {
                        phi: first.virtual_goal.phi,
                        ..goal
                    },
                ) {
                    Some((b, u)) => {
                        braking = b.or(braking);
                        transfer.refine(&goal, &first, &u).unwrap_or(first).virtual_goal
                    }
                    None => first.virtual_goal,
                }
            }
            _ => goal,
        };
        tracing::info!(
            event = "aimed",
            part = id,
            phi_hat_deg = virtual_goal.phi.to_degrees(),
            learned_throws,
            "virtual goal"
        );
        self.aimed.insert(
            id,
            Aimed {
                kind: k,
                goal,
                virtual_goal,
                release: None,
            },
        );
        let lying = (self.kinds[k].kind, self.kinds[k].presentation);
        request(out, id, t, lying, virtual_goal, PlanIntent::Throw, braking)
    }

    /// The braking and release state with which kind `k` lands on `goal` by the landing curves
    /// of its point, if they were traced and reach it.
    fn curve_release(&self, k: usize, goal: &Goal) -> Option<(Option<f64>, [f64; 4])> {
        let (curves, _) = self.curves.get(&(k, goal.x.to_bits(), goal.y.to_bits()))?;
        let (m, u) = curves.release(goal)?;
        Some((
            self.kinds[k].braking_of(m),
            [u.theta, u.theta_dot, u.radius, u.flight_time],
        ))
    }

    /// The conveyor took part `id` off the line unthrown (the arm never took it): a part still
    /// on its way is recirculated, its nest free again.
    pub fn off_the_line(&mut self, id: u64) -> Result<(), Failure> {
        if matches!(self.run.stage(id), None | Some(Stage::Ended(_))) {
            return Ok(());
        }
        self.aimed.remove(&id);
        let e = self.run.recirculate(id);
        if self.decided(e)?.is_some() {
            tracing::warn!(
                event = "recirculated",
                part = id,
                "the conveyor took the part off the line unthrown"
            );
        }
        Ok(())
    }

    /// An empty pallet replaced `pallet` at cell time `at_ns`.
    pub fn pallet_swapped(&mut self, pallet: u32, at_ns: u64) -> Result<(), Failure> {
        let e = match self.run.pallet_swapped(pallet, at_ns) {
            Ok(None) => {
                tracing::info!(pallet, at_ns, "a pallet swap heard before: passed over");
                return Ok(());
            }
            Ok(Some(e)) => Ok(e),
            Err(e) => Err(e),
        };
        if self.decided(e)?.is_some() {
            tracing::info!(event = "pallet_swapped", pallet, "its nests are free again");
        }
        Ok(())
    }

    pub fn plan_reply(&mut self, plan: &PlanTrajectory, out: &mut Out) -> Result<(), Failure> {
        let (id, t) = (plan.part_id, plan.header.time_ns);
        if plan.status() == Some(PlanStatus::Planned) {
            if let Some(aimed) = self.aimed.get_mut(&id) {
                aimed.release = Some(plan.release);
            }
            let e = self.run.thrown(id);
            self.decided(e)?;
            if let Some(Stage::Thrown { nest, .. }) = self.run.stage(id) {
                return Ok(out.throw_to(id, t, *nest)?);
            }
            return route(out, id, t, Route::Throw);
        }
        let band = band(plan).iter().map(|i| [i.min, i.max]).collect();
        tracing::warn!(part = id, reason = refusal_name(plan), "the planner refused the throw");
        self.aimed.remove(&id);
        let event = self.run.reject(id, Reason::OutOfReach { band });
        self.decided(event)?;
        self.reject(out, id, t)
    }

    /// Routes a rejected part off the line, naming the nest it gave up, if it blocked one.
    fn reject(&self, out: &mut Out, id: u64, t: u64) -> Result<(), Failure> {
        match self.run.nest_blocked_by(id) {
            Some(nest) => Ok(out.reject_giving_up(id, t, nest)?),
            None => route(out, id, t, Route::Reject),
        }
    }

    pub fn outcome(&mut self, o: &ThrowOutcome) -> Result<(), Failure> {
        let id = o.header.throw_id;
        if let Some(Stage::Ended(_)) = self.run.stage(id) {
            // A restarted scheduler hears the latest outcomes once more.
            tracing::info!(part = id, "an outcome heard before: passed over");
            return Ok(());
        }
        let z = o.fitted_z();
        let event = self.run.observed(id, z.map(|z| [z[0], z[1], z[2]]));
        match self.decided(event)? {
            Some(Event::Placed { nest, .. }) => tracing::info!(event = "placed", part = id, nest, "part placed"),
            Some(Event::Missed { nest, pose, .. }) => {
                tracing::warn!(event = "missed", part = id, nest, seen = ?pose, "part missed its nest")
            }
            Some(Event::Unmeasured { .. }) => tracing::warn!(event = "unmeasured", part = id, "part not measured"),
            _ => {}
        }
        if let (Some(z), Some(aimed)) = (z, self.aimed.remove(&id)) {
            self.learn(&aimed, z);
        }
        Ok(())
    }

    /// The paper's update (eq 27, K = I) from one throw: the virtual goal that would have
    /// landed it, kept as what the cell learned at the goal.
    fn learn(&mut self, aimed: &Aimed, z: [f64; 4]) {
        let d = [aimed.goal.x, aimed.goal.y, aimed.goal.phi, aimed.goal.y_dot];
        let v = [
            aimed.virtual_goal.x,
            aimed.virtual_goal.y,
            aimed.virtual_goal.phi,
            aimed.virtual_goal.y_dot,
        ];
        // φ's error within ±π: a part turned over is aimed at φ = π, and seen at −π + ε.
        let wrap = |a: f64| a - std::f64::consts::TAU * ((a + std::f64::consts::PI) / std::f64::consts::TAU).floor();
        let e: [f64; 4] = std::array::from_fn(|i| if i == 2 { wrap(d[i] - z[i]) } else { d[i] - z[i] });
        // A throw that landed far off is a failure, not a correction (`[learn]`'s bound).
        let max = &self.max_error;
        if e[0].hypot(e[1]) > max.x || e[2].abs() > max.phi || e[3].abs() > max.y_dot {
            tracing::warn!(
                part_error_phi_deg = e[2].to_degrees(),
                "throw too far off to learn from"
            );
            return;
        }
        let kind = self.kinds[aimed.kind].learned_as();
        let learned = Learned {
            kind: kind.clone(),
            goal: d,
            virtual_goal: std::array::from_fn(|i| v[i] + e[i]),
            slope: [1.0; 4],
            throws: 1,
            converged: true,
        };
        self.memory.remember(&kind, &aimed.goal, learned, &SameGoal::default());
        if let Some(u) = aimed.release {
            let z = Goal {
                x: z[0],
                y: z[1],
                phi: z[2],
                y_dot: z[3],
            };
            self.memory.record(Sample::new(&kind, u, &aimed.virtual_goal, &z));
        }
        if let Some(path) = &self.state {
            crate::state::write(path, &self.memory);
        }
    }
}

/// The key of kind `k`'s goal `g` among the predictions: its exact coordinates.
fn goal_key(k: usize, g: &Goal) -> (usize, [u64; 4]) {
    (k, [g.x, g.y, g.phi, g.y_dot].map(f64::to_bits))
}

fn describe(reason: &Reason) -> String {
    match reason {
        Reason::OutOfReach { band } if !band.is_empty() => {
            let band: Vec<String> = band
                .iter()
                .map(|[a, b]| format!("{:.0}°–{:.0}°", a.to_degrees(), b.to_degrees()))
                .collect();
            format!("out of reach: reachable with φ {}", band.join(", "))
        }
        other => format!("{other:?}"),
    }
}

fn route(out: &mut Out, id: u64, t: u64, r: Route) -> Result<(), Failure> {
    Ok(out.route(id, t, r)?)
}

/// Asks for the plan of part `id`, of kind and presentation `lying`.
fn request(
    out: &mut Out,
    id: u64,
    t: u64,
    lying: (u32, u32),
    goal: Goal,
    intent: PlanIntent,
    braking: Option<f64>,
) -> Result<(), Failure> {
    Ok(out.request_kind(id, t, lying, goal, intent, braking)?)
}
