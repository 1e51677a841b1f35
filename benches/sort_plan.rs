//! The sort scheduler's decision for one part, nest by nest of the shipped layout
//! (`CellConfig::default()`, ops/cell.toml), as `services/scheduler/src/sort.rs` makes it.
//!
//! `cargo bench --bench sort_plan` prints a table and writes `target/bench/sort_plan.json`.
//! For each nest, the first part thrown there (no part placed yet: the pallets are the only
//! obstacles) goes through, in this order:
//! - setup: the scheduler's `Planner::new` and its brakings, whose flight models the curves use;
//! - trace: `Curves::trace` of the nest's point over every candidate ẏ and braking;
//! - predictions: the flight at each candidate ẏ (the release state from the curves,
//!   `sample_flight`, the descent check), computed once with the curves as the scheduler does;
//! - band: the reachable band from the curves, kept with them as the scheduler keeps it;
//! - choice: the symmetric equivalent of the nest's φ in the band, and `choose_y_dot` with
//!   the scene `SortRun::plan` builds and those predicted flights;
//! - look-up: the release state the curves give the orientation of the virtual goal that the
//!   transfer's first look-up gives, where its second look-up is made (no learning yet: the
//!   virtual goal is the goal);
//! - plan: the planner process's plan of the chosen goal, the throw, as it plans a goal for
//!   the first time: its planners start with the nests' landing curves that the launcher
//!   traced (`curves.json`, `Planner::with_traced`), and the goal, a nest's, is solved on its
//!   nest's curve, starting, as the scheduler asks, with the braking its curves predict
//!   reaches the goal (`Planner::plan_trying_first`). Beside it, timed apart by planners with
//!   no curve traced: the same plan (`fresh`), with the brakings in the planner's own order
//!   (`Planner::plan`), and its first search (`Planner::release_states`, at the configured
//!   braking); and the goal asked for again of the planner that planned it, which keeps its
//!   plan.
//!
//! Each nest is planned for its own kind of part. The total per part is setup + trace +
//! predictions + band + choice + look-up + the fresh plan in one repetition: a part with
//! nothing prepared. The decision per part is choice + look-up + plan: what the processes
//! spend on a part, the launcher having traced every nest's curves before the cell starts
//! and the scheduler having kept them with their band and predictions. The trace is also
//! timed on one thread and with 20 speed seeds instead of 40, each reported with whether its
//! band and decision (φ and ẏ) are those of the default trace. Every timing runs in the same
//! run, interleaved (the order of the traces turns from one repetition to the next), and is
//! reported by its median over the repetitions (the machine is shared). Targets, p50 on every
//! nest: the decision per part ≤ 50 ms, the total ≤ 100 ms.
//!
//! The decision is checked against `SortRun::plan` with the same curves and predictor: the
//! default trace's note says whether it chose the same goal.

use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::time::Instant;
use throwcell_config::CellConfig;
use throwcell_fit::median;
use throwcell_model::curve::Branch;
use throwcell_model::{Cell, FlightModel, Goal, LandingPoint, PhiInterval, SearchOptions};
use throwcell_plan::Planner;
use throwcell_schedule::{
    choose_y_dot, descent_angle, equivalent_in_band, sample_flight, Curves, Event, Layout, Nest, Obstacle, Owner,
    PoseAt, Scene, SortRun, SortSettings, YDotChoice,
};

const REPETITIONS: usize = 11;
const TARGET_MS: f64 = 100.0;
/// The decision per part, as the processes make it.
const DECISION_TARGET_MS: f64 = 50.0;
/// Band edges closer than this count as the same, rad (0.001°).
const BAND_TOLERANCE: f64 = 1.745e-5;

/// A way of tracing the curves.
struct Trace {
    name: &'static str,
    search: SearchOptions,
}

/// What the scheduler decides from a nest's curves.
struct Decision {
    band: Vec<PhiInterval>,
    /// The nest's φ turned into the band by the part's symmetry.
    phi: Option<f64>,
    choice: Option<YDotChoice>,
    error: Option<String>,
}

/// The flights the scheduler predicts for a part thrown to `nest`, computed once with the
/// nest's curves as `Sorting::prepare` does: at the nest's φ turned into the band by the
/// part's symmetry, at each candidate ẏ, the flight of the release state the curves give,
/// `None` unless it comes down at least `[sort] approach` more steeply than the nest's floor.
fn predict_flights(curves: &Curves, nest: &Nest, config: &CellConfig, y_dots: &[f64]) -> Predictions {
    let symmetry = config
        .kind_index(&nest.kind)
        .and_then(|k| config.part_kind(k))
        .map_or(1, |p| p.symmetry);
    let tilt = nest.pose[2].rem_euclid(TAU / f64::from(symmetry.max(1)));
    let (approach, samples) = (config.sort.approach, config.sort.flight_samples);
    let mut out = Predictions::new();
    let Ok(phi) = equivalent_in_band(nest.pose[2], symmetry, &curves.reach()) else {
        return out;
    };
    for &y_dot in y_dots {
        let g = Goal {
            x: nest.pose[0],
            y: nest.pose[1],
            phi,
            y_dot,
        };
        let flight = curves.release(&g).and_then(|(m, u)| {
            let flight = sample_flight(m, &u, samples);
            let descent = descent_angle(&flight, g.y_dot)?;
            (descent >= tilt + approach).then_some(flight)
        });
        out.insert(key(&g), flight);
    }
    out
}

/// Predicted flights by goal.
type Predictions = BTreeMap<[u64; 4], Option<Vec<PoseAt>>>;

fn key(g: &Goal) -> [u64; 4] {
    [g.x, g.y, g.phi, g.y_dot].map(f64::to_bits)
}

/// The scheduler's predictor: the flight predicted for a goal, if any.
fn predictor(predictions: &Predictions) -> impl FnMut(&Goal) -> Option<Vec<PoseAt>> + '_ {
    |g: &Goal| predictions.get(&key(g)).cloned().flatten()
}

/// The scheduler's decision for the part assigned to `nest` (presented unturned) from its
/// curves' `band`: φ in it, and ẏ by [`choose_y_dot`].
fn decide(
    band: Vec<PhiInterval>,
    predictions: &Predictions,
    nest: &Nest,
    layout: &Layout,
    settings: &SortSettings,
) -> Decision {
    let goal = Goal {
        x: nest.pose[0],
        y: nest.pose[1],
        phi: nest.pose[2],
        y_dot: 0.0,
    };
    let kind = layout.kind(&nest.kind).expect("a nest's kind is in the layout");
    let phi = match equivalent_in_band(goal.phi, kind.symmetry, &band) {
        Ok(phi) => phi,
        Err(e) => {
            return Decision {
                band,
                phi: None,
                choice: None,
                error: Some(e.to_string()),
            }
        }
    };
    // As `SortRun::plan`: the outline in the arm's frame (presentation 0) and every pallet.
    let outline = kind.outline().expect("a valid layout's kinds have outlines");
    let obstacles: Vec<Obstacle> = layout
        .pallets
        .iter()
        .map(|p| Obstacle {
            polygon: p.outline.clone(),
            owner: Owner::Pallet(p.id),
        })
        .collect();
    let scene = Scene {
        outline: &outline,
        obstacles: &obstacles,
        options: settings.clearance,
        margin: settings.margin,
        preference: settings.preference,
    };
    match choose_y_dot(&Goal { phi, ..goal }, &settings.y_dot, predictor(predictions), &scene) {
        Ok(choice) => Decision {
            band,
            phi: Some(phi),
            choice: Some(choice),
            error: None,
        },
        Err(e) => Decision {
            band,
            phi: Some(phi),
            choice: None,
            error: Some(e.to_string()),
        },
    }
}

/// The largest difference between the edges of two bands, rad; `None` if their intervals differ in number.
fn band_difference(a: &[PhiInterval], b: &[PhiInterval]) -> Option<f64> {
    (a.len() == b.len()).then(|| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p.min - q.min).abs().max((p.max - q.max).abs()))
            .fold(0.0, f64::max)
    })
}

fn elapsed_ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn p50(v: &[f64]) -> f64 {
    median(v).unwrap_or(f64::NAN)
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn band_json(band: &[PhiInterval]) -> Value {
    json!(band
        .iter()
        .map(|i| [i.min.to_degrees(), i.max.to_degrees()])
        .collect::<Vec<_>>())
}

fn decision_json(d: &Decision) -> Value {
    json!({
        "band_deg": band_json(&d.band),
        "phi_deg": d.phi.map(f64::to_degrees),
        "y_dot": d.choice.map(|c| c.goal.y_dot),
        "clearance_m": d.choice.map(|c| c.clearance.distance),
        "error": d.error,
    })
}

/// One timed row of the table.
fn row(nest: u32, item: &str, times: &[f64], ratio: Option<(f64, &str)>, note: &str) -> Value {
    let (p, m) = (p50(times), min(times));
    let (r, vs) = ratio.map_or((String::new(), ""), |(r, vs)| (format!("{r:.2}"), vs));
    println!("{nest:>4} {item:<44} {p:>9.2} {m:>9.2} {r:>7} {vs:<10} {note}");
    json!({
        "nest": nest, "item": item, "p50_ms": p, "min_ms": m, "times_ms": times,
        "ratio": ratio.map(|(r, _)| r), "ratio_to": ratio.map(|(_, vs)| vs), "note": note,
    })
}

/// Each kind of part's cell and flight model, by kind index.
fn kinds(config: &CellConfig) -> (Vec<Cell>, Vec<Box<dyn FlightModel>>) {
    let cells: Vec<Cell> = (0..config.parts().count())
        .map(|k| config.cell_for(k).expect("the shipped kinds are valid"))
        .collect();
    let models: Vec<Box<dyn FlightModel>> = cells
        .iter()
        .enumerate()
        .map(|(k, c)| config.flight_model_for(k, c).expect("the shipped flight models"))
        .collect();
    (cells, models)
}

/// The shipped cell as the scheduler and the planner process see it, built once.
struct Bench<'a> {
    config: CellConfig,
    layout: Layout,
    settings: SortSettings,
    y_dots: Vec<f64>,
    /// Each kind of part's cell, flight model and planner process's planner, by kind index.
    cells: &'a [Cell],
    models: &'a [Box<dyn FlightModel>],
    planners: Vec<Planner<'a>>,
    /// By kind, the curves the launcher traces at the nests for the planner process.
    traced: Vec<Traced>,
    nests: Vec<Nest>,
    traces: [Trace; 4],
}

/// Landing curves as `Planner::trace_anchors` gives them: (braking, landing point, branches).
type Traced = Vec<(f64, LandingPoint, Vec<Branch>)>;

impl<'a> Bench<'a> {
    fn new(config: CellConfig, cells: &'a [Cell], models: &'a [Box<dyn FlightModel>]) -> Self {
        let layout = config.layout().expect("the shipped layout is valid");
        let settings = config.sort.settings();
        let y_dots = settings.y_dot.values().expect("the shipped ẏ candidates");
        let nests: Vec<Nest> = layout.nests().cloned().collect();
        // The planner process's planners, one per kind, built once as at its start, with the
        // curves the launcher traces at their kind's nests.
        let planners: Vec<Planner> = (cells.iter().zip(models).enumerate())
            .map(|(k, (c, m))| {
                let name = &config.parts().nth(k).expect("a configured kind").name;
                let points = (nests.iter().filter(|n| &n.kind == name))
                    .flat_map(|n| n.landing_points(&y_dots))
                    .collect();
                let planner =
                    Planner::new(c, m.as_ref(), config.planner.clone()).expect("the shipped planner settings");
                planner.with_anchors(points)
            })
            .collect();
        let traced = planners.iter().map(Planner::trace_anchors).collect();
        Bench {
            config,
            layout,
            settings,
            y_dots,
            cells,
            models,
            planners,
            traced,
            nests,
            traces: traces(),
        }
    }
}

/// The ways of tracing the curves; the first is the scheduler's.
fn traces() -> [Trace; 4] {
    let default = SearchOptions::default();
    [
        Trace {
            name: "default: all cores, 40 speed seeds",
            search: default,
        },
        Trace {
            name: "1 thread",
            search: SearchOptions { threads: 1, ..default },
        },
        Trace {
            name: "20 speed seeds",
            search: SearchOptions {
                speed_seeds: 20,
                ..default
            },
        },
        Trace {
            name: "1 thread, 20 speed seeds",
            search: SearchOptions {
                threads: 1,
                speed_seeds: 20,
                ..default
            },
        },
    ]
}

/// One nest's timings, ms, one per repetition.
struct Times {
    setup: Vec<f64>,
    /// By trace, in the order of [`traces`].
    traces: Vec<Vec<f64>>,
    predictions: Vec<f64>,
    band: Vec<f64>,
    choice: Vec<f64>,
    preview: Vec<f64>,
    plan: Vec<f64>,
    fresh: Vec<f64>,
    own_order: Vec<f64>,
    release_states: Vec<f64>,
    again: Vec<f64>,
    total: Vec<f64>,
    cached: Vec<f64>,
}

/// What was measured at one nest.
struct NestRecord {
    times: Times,
    /// Each trace's decision (from the first repetition), with the trace's index.
    decisions: Vec<(usize, Decision)>,
    /// The curves traced: brakings × ẏ candidates.
    curve_count: usize,
    /// The plan of the chosen goal, or why there is none.
    plan: Option<Value>,
    /// Whether the plan with the predicted braking first was, every time, the planner's own.
    same_plan: bool,
    /// The goal `SortRun::plan` chooses with the same curves and predictor.
    sort_run_goal: Option<Goal>,
}

impl NestRecord {
    fn new(traces: usize) -> Self {
        NestRecord {
            times: Times {
                setup: Vec::new(),
                traces: vec![Vec::new(); traces],
                predictions: Vec::new(),
                band: Vec::new(),
                choice: Vec::new(),
                preview: Vec::new(),
                plan: Vec::new(),
                fresh: Vec::new(),
                own_order: Vec::new(),
                release_states: Vec::new(),
                again: Vec::new(),
                total: Vec::new(),
                cached: Vec::new(),
            },
            decisions: Vec::new(),
            curve_count: 0,
            plan: None,
            same_plan: true,
            sort_run_goal: None,
        }
    }

    /// The decisions in the order of the traces.
    fn sort_decisions(&mut self) {
        self.decisions.sort_by_key(|(j, _)| *j);
    }

    /// The decision of trace `j`, once [`NestRecord::sort_decisions`] has run.
    fn decision(&self, j: usize) -> &Decision {
        &self.decisions[j].1
    }

    /// Whether `SortRun::plan` chose the goal of the default trace's decision.
    fn sort_run_agrees(&self) -> bool {
        self.sort_run_goal.is_some() && self.sort_run_goal == self.decision(0).choice.map(|c| c.goal)
    }
}

/// The same decisions through `SortRun::plan`, which builds its scene itself: a part is
/// assigned to each nest (a nest only reserved is no obstacle), then each is planned.
struct SortRunCheck {
    run: SortRun,
    /// The part assigned to each nest, by nest id.
    part_of: BTreeMap<u32, u64>,
}

impl SortRunCheck {
    fn new(b: &Bench) -> Self {
        let mut run = SortRun::new(b.layout.clone(), b.settings.clone()).expect("the shipped layout");
        let mut part_of = BTreeMap::new();
        for part in 1..=b.nests.len() as u64 {
            run.arrive(part, &b.nests[part as usize - 1].kind, 0.0)
                .expect("a part arrives");
            if let Ok(Event::Assigned { nest, .. }) = run.assign(part) {
                part_of.insert(nest, part);
            }
        }
        SortRunCheck { run, part_of }
    }

    /// The goal `SortRun::plan` chooses for the part assigned to `nest`.
    fn goal(&mut self, nest: &Nest, curves: &Curves, predictions: &Predictions) -> Option<Goal> {
        let &part = self.part_of.get(&nest.id)?;
        match self.run.plan(part, &curves.reach(), predictor(predictions)) {
            Ok(Event::Planned { goal, .. }) => Some(goal),
            _ => None,
        }
    }
}

/// Repetition `rep` of the first part thrown to `nest`: every step timed into `record`.
fn measure_nest(b: &Bench, rep: usize, nest: &Nest, record: &mut NestRecord, check: &mut SortRunCheck) {
    let kind = b.config.kind_index(&nest.kind).expect("a nest's kind is configured");
    let (cell, model, planner) = (&b.cells[kind], b.models[kind].as_ref(), &b.planners[kind]);
    // The scheduler's side: its planner's brakings and the flight model of each.
    let start = Instant::now();
    let scheduler_planner = Planner::new(cell, model, b.config.planner.clone()).expect("the shipped planner settings");
    let brakings = scheduler_planner.brakings();
    let models: Vec<&dyn FlightModel> = brakings.iter().map(|(_, m)| m.as_deref().unwrap_or(model)).collect();
    let setup = elapsed_ms(start);
    record.times.setup.push(setup);
    record.curve_count = models.len() * b.y_dots.len();

    let curves = trace_curves(b, rep, nest, cell, &models, record);
    let start = Instant::now();
    let predictions = predict_flights(&curves, nest, &b.config, &b.y_dots);
    record.times.predictions.push(elapsed_ms(start));
    if rep == 0 {
        record.sort_run_goal = check.goal(nest, &curves, &predictions);
    }

    let start = Instant::now();
    let band = curves.reach();
    let band_ms = elapsed_ms(start);
    record.times.band.push(band_ms);
    let start = Instant::now();
    let decision = decide(band, &predictions, nest, &b.layout, &b.settings);
    let choice = elapsed_ms(start);
    record.times.choice.push(choice);

    let (preview, plan, fresh) = match decision.choice {
        Some(c) => {
            // As the scheduler asks: the braking that reaches the goal by its curves first.
            let braking = curves
                .release(&c.goal)
                .and_then(|(m, _)| models.iter().position(|&other| std::ptr::addr_eq(other, m)))
                .map(|i| brakings[i].0);
            // A planner that has not planned this goal yet, with no curve traced.
            let fresh = || Planner::new(cell, model, b.config.planner.clone()).expect("the shipped planner settings");
            // The planner process's, which has not planned it yet either: the launcher's
            // curves at the nests.
            let anchors = b.nests.iter().filter(|n| n.kind == nest.kind);
            let anchors = anchors.flat_map(|n| n.landing_points(&b.y_dots));
            let process = fresh()
                .with_anchors(anchors.collect())
                .with_traced(b.traced[kind].clone());
            time_plan(fresh, process, planner, &curves, &c.goal, braking, record)
        }
        None => (0.0, 0.0, 0.0),
    };
    let t = &mut record.times;
    t.preview.push(preview);
    t.plan.push(plan);
    t.fresh.push(fresh);
    t.total
        .push(setup + t.traces[0][rep] + t.predictions[rep] + band_ms + choice + preview + fresh);
    t.cached.push(choice + preview + plan);
}

/// Traces the curves of `nest` every way, in an order that turns with `rep`, timing each;
/// at the first repetition, records each trace's decision. Returns the default trace's curves.
fn trace_curves<'a>(
    b: &Bench,
    rep: usize,
    nest: &Nest,
    cell: &'a Cell,
    models: &[&'a dyn FlightModel],
    record: &mut NestRecord,
) -> Curves<'a> {
    let mut default_curves = None;
    for j in (0..b.traces.len()).map(|i| (i + rep) % b.traces.len()) {
        let start = Instant::now();
        let curves = Curves::trace(
            models,
            cell,
            [nest.pose[0], nest.pose[1]],
            &b.y_dots,
            &b.traces[j].search,
        );
        record.times.traces[j].push(elapsed_ms(start));
        if rep == 0 {
            let predictions = predict_flights(&curves, nest, &b.config, &b.y_dots);
            record
                .decisions
                .push((j, decide(curves.reach(), &predictions, nest, &b.layout, &b.settings)));
        }
        if j == 0 {
            default_curves = Some(curves);
        }
    }
    default_curves.expect("the default trace ran")
}

/// Times the second look-up and the plan of `goal` with `braking` tried first by `process`
/// (the planner process's, which has not planned it before), then, apart, the same plan by a
/// planner that `fresh` builds (no curve traced), in the planner's own order, its first
/// release-state search, and the plan of the goal asked for again of `kept`, which keeps its
/// plan. Returns the look-up's, the process's plan's and the fresh plan's ms.
fn time_plan<'a>(
    fresh: impl Fn() -> Planner<'a>,
    process: Planner<'a>,
    kept: &Planner,
    curves: &Curves,
    goal: &Goal,
    braking: Option<f64>,
    record: &mut NestRecord,
) -> (f64, f64, f64) {
    // The transfer's second look-up takes the release state the curves give the
    // virtual goal's orientation (no learning here: the goal's own).
    let start = Instant::now();
    let _ = curves.release(goal);
    let preview = elapsed_ms(start);
    let start = Instant::now();
    let result = process.plan_trying_first(goal, braking);
    let ms = elapsed_ms(start);
    let planner = fresh();
    let start = Instant::now();
    let fresh_result = planner.plan_trying_first(goal, braking);
    let fresh_ms = elapsed_ms(start);
    let planner = fresh();
    let start = Instant::now();
    let own = planner.plan(goal);
    record.times.own_order.push(elapsed_ms(start));
    let same = match (&result, &own, &fresh_result) {
        (Ok(a), Ok(b), Ok(c)) => a.control_points == b.control_points && a.control_points == c.control_points,
        _ => false,
    };
    record.same_plan &= same;
    record.plan = Some(match result {
        Ok(p) => json!({
            "goal": [p.goal.x, p.goal.y, p.goal.phi.to_degrees(), p.goal.y_dot],
            "objective": p.objective, "starts": p.starts,
            "successful_starts": p.successful_starts, "braking": p.braking.deceleration,
        }),
        Err(e) => json!({ "error": e.to_string() }),
    });
    // The release states the planner looks for on its own, within the plan.
    let start = Instant::now();
    let _ = planner.release_states(goal);
    record.times.release_states.push(elapsed_ms(start));
    // Asked for again (a virtual goal its nest's learning left as it was): the plan kept.
    let _ = kept.plan_trying_first(goal, braking);
    let start = Instant::now();
    let _ = kept.plan_trying_first(goal, braking);
    record.times.again.push(elapsed_ms(start));
    (preview, ms, fresh_ms)
}

/// Every nest, every step, [`REPETITIONS`] times, interleaved.
fn measure(b: &Bench) -> Vec<NestRecord> {
    let mut records: Vec<NestRecord> = b.nests.iter().map(|_| NestRecord::new(b.traces.len())).collect();
    let mut check = SortRunCheck::new(b);
    for rep in 0..REPETITIONS {
        for (nest, record) in b.nests.iter().zip(&mut records) {
            measure_nest(b, rep, nest, record, &mut check);
        }
    }
    for r in &mut records {
        r.sort_decisions();
    }
    records
}

/// What the default trace's decision is, for its note.
fn describe(d: &Decision) -> String {
    match (d.phi, d.choice) {
        (Some(phi), Some(c)) => format!(
            "φ {:.2}°, ẏ {} m/s, clearance {:.1} mm",
            phi.to_degrees(),
            c.goal.y_dot,
            c.clearance.distance * 1e3
        ),
        _ => format!("no choice: {}", d.error.as_deref().unwrap_or("?")),
    }
}

/// The rows of the traces of `nest`, each against the default trace.
fn report_traces(b: &Bench, nest: &Nest, r: &NestRecord) -> Vec<Value> {
    let t = &r.times;
    let d0 = r.decision(0);
    let default_p50 = p50(&t.traces[0]);
    let mut trace_json = Vec::new();
    for (j, tr) in b.traces.iter().enumerate() {
        let d = r.decision(j);
        let band_diff = band_difference(&d.band, &d0.band);
        let same_band = band_diff.is_some_and(|d| d <= BAND_TOLERANCE);
        let same_choice = d.phi == d0.phi && d.choice.map(|c| c.goal.y_dot) == d0.choice.map(|c| c.goal.y_dot);
        let note = match j {
            0 => format!(
                "{} curves; {}; SortRun::plan decides {}",
                r.curve_count,
                describe(d0),
                if r.sort_run_agrees() { "the same" } else { "OTHERWISE" }
            ),
            _ => format!(
                "band {} (max Δ {}), decision {}",
                if same_band { "same" } else { "DIFFERS" },
                band_diff.map_or("—: other intervals".into(), |d| format!("{:.4}°", d.to_degrees())),
                if same_choice { "same" } else { "DIFFERS" },
            ),
        };
        let ratio = (j > 0).then(|| (p50(&t.traces[j]) / default_p50, "default"));
        let timing = row(nest.id, &format!("trace, {}", tr.name), &t.traces[j], ratio, &note);
        trace_json.push(json!({
            "variant": tr.name, "threads": tr.search.threads, "speed_seeds": tr.search.speed_seeds,
            "timing": timing, "decision": decision_json(d),
            "band_max_difference_deg": band_diff.map(f64::to_degrees),
            "same_band": same_band, "same_decision": same_choice,
        }));
    }
    trace_json
}

/// The plan row's note: the braking it was planned at, or why there is no plan.
fn plan_note(plan: Option<&Value>) -> String {
    match plan {
        Some(p) => match (p.get("error").and_then(Value::as_str), p["braking"].as_f64()) {
            (Some(e), _) => format!("refused: {e}"),
            (None, Some(b)) => format!("planned at braking {b:.1} rad/s²"),
            (None, None) => String::new(),
        },
        None => "no goal chosen".into(),
    }
}

/// Prints the rows of `nest` and returns its figures.
fn report_nest(b: &Bench, nest: &Nest, r: &NestRecord) -> Value {
    let t = &r.times;
    let setup_row = row(nest.id, "setup (planner, brakings)", &t.setup, None, "");
    let trace_json = report_traces(b, nest, r);
    let predictions_row = row(nest.id, "predicted flights at each ẏ", &t.predictions, None, "");
    let band_row = row(nest.id, "band (kept with the curves)", &t.band, None, "");
    let choice_row = row(nest.id, "ẏ choice", &t.choice, None, "");
    let preview_row = row(nest.id, "release state for the second look-up", &t.preview, None, "");
    let plan_row = row(
        nest.id,
        "plan of the chosen goal (nest curves traced)",
        &t.plan,
        None,
        &plan_note(r.plan.as_ref()),
    );
    let fresh_row = row(
        nest.id,
        "  the same, no curve traced",
        &t.fresh,
        Some((p50(&t.fresh) / p50(&t.plan), "plan")),
        if r.same_plan { "the same plan" } else { "ANOTHER PLAN" },
    );
    let own_row = row(
        nest.id,
        "  the same, brakings in the planner's own order",
        &t.own_order,
        Some((p50(&t.own_order) / p50(&t.plan), "plan")),
        if r.same_plan { "the same plan" } else { "ANOTHER PLAN" },
    );
    let release_row = row(
        nest.id,
        "  its first release-state search",
        &t.release_states,
        Some((p50(&t.release_states) / p50(&t.plan), "plan")),
        &format!(
            "Planner::release_states at {:.1} rad/s², timed apart: part of the plan",
            b.config.planner.braking_deceleration
        ),
    );
    let again_row = row(
        nest.id,
        "  the same goal asked for again (its plan kept)",
        &t.again,
        Some((p50(&t.again) / p50(&t.plan), "plan")),
        "",
    );
    let total = p50(&t.total);
    let cached = p50(&t.cached);
    let verdict = |v: f64, target: f64| if v <= target { "pass" } else { "FAIL" };
    let total_row = row(
        nest.id,
        "total per part, nothing prepared",
        &t.total,
        Some((total / TARGET_MS, "target")),
        &format!("target ≤ {TARGET_MS} ms: {}", verdict(total, TARGET_MS)),
    );
    let cached_row = row(
        nest.id,
        "decision per part (choice + look-up + plan)",
        &t.cached,
        Some((cached / DECISION_TARGET_MS, "target")),
        &format!(
            "target ≤ {DECISION_TARGET_MS} ms: {}",
            verdict(cached, DECISION_TARGET_MS)
        ),
    );
    json!({
        "nest": nest.id, "pose": [nest.pose[0], nest.pose[1], nest.pose[2].to_degrees()],
        "curves": r.curve_count, "decision": decision_json(r.decision(0)), "plan": r.plan,
        "setup": setup_row, "traces": trace_json, "predictions": predictions_row, "band": band_row, "choice": choice_row, "preview_timing": preview_row, "plan_timing": plan_row, "plan_fresh": fresh_row, "plan_own_order": own_row, "same_plan": r.same_plan, "plan_release_states": release_row, "plan_again": again_row,
        "sort_run_same_decision": r.sort_run_agrees(),
        "total": total_row, "cached": cached_row,
        "total_p50_ms": total, "cached_p50_ms": cached,
        "target_met": total <= TARGET_MS, "cached_target_met": cached <= DECISION_TARGET_MS,
    })
}

/// Prints the table and the worst nest; returns the figures.
fn report(b: &Bench, records: &[NestRecord]) -> Value {
    println!(
        "{:>4} {:<44} {:>9} {:>9} {:>7} {:<10} note",
        "nest", "item", "p50 ms", "min ms", "ratio", "to"
    );
    let nest_rows: Vec<Value> = b.nests.iter().zip(records).map(|(n, r)| report_nest(b, n, r)).collect();
    let worst = |key: &str| {
        nest_rows
            .iter()
            .filter_map(|r| r[key].as_f64())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (worst_total, worst_cached) = (worst("total_p50_ms"), worst("cached_p50_ms"));
    let met = |v: f64, target: f64| if v <= target { "met" } else { "missed" };
    println!(
        "\nworst nest, p50 per part: decision {worst_cached:.1} ms (target ≤ {DECISION_TARGET_MS} ms: {}); \
         nothing prepared {worst_total:.1} ms (target ≤ {TARGET_MS} ms: {}); {} ẏ × {} brakings, {REPETITIONS} repetitions",
        met(worst_cached, DECISION_TARGET_MS),
        met(worst_total, TARGET_MS),
        b.y_dots.len(),
        records.first().map_or(0, |r| r.curve_count / b.y_dots.len().max(1)),
    );
    json!({
        "repetitions": REPETITIONS,
        "target_ms": TARGET_MS,
        "decision_target_ms": DECISION_TARGET_MS,
        "band_tolerance_deg": BAND_TOLERANCE.to_degrees(),
        "y_dots": b.y_dots,
        "worst_total_p50_ms": worst_total,
        "worst_cached_p50_ms": worst_cached,
        "target_met": worst_total <= TARGET_MS,
        "cached_target_met": worst_cached <= DECISION_TARGET_MS,
        "nests": nest_rows,
    })
}

fn main() {
    let config = CellConfig::default();
    let (cells, models) = kinds(&config);
    let bench = Bench::new(config, &cells, &models);
    let records = measure(&bench);
    let out = report(&bench, &records);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    if let Err(e) = std::fs::create_dir_all(&dir).and_then(|_| {
        std::fs::write(
            dir.join("sort_plan.json"),
            serde_json::to_string_pretty(&out).unwrap_or_default(),
        )
    }) {
        eprintln!("cannot write {}: {e}", dir.display());
        std::process::exit(1);
    }
    println!("wrote {}", dir.join("sort_plan.json").display());
}
