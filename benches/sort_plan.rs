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
//! - choice: the reachable band, the symmetric equivalent of the nest's φ in it, and
//!   `choose_y_dot` with the scene `SortRun::plan` builds and those predicted flights;
//! - look-up: the release state the curves give the orientation of the virtual goal that the
//!   transfer's first look-up gives, where its second look-up is made (no learning yet: the
//!   virtual goal is the goal);
//! - plan: the planner process's plan of the chosen goal, the throw. The plan searches the
//!   goal's release states again, braking by braking until one reaches it, starting, as the
//!   scheduler asks, with the braking its curves predict reaches the goal
//!   (`Planner::plan_trying_first`); beside it the same plan with the brakings in the
//!   planner's own order (`Planner::plan`), and its first search (`Planner::release_states`,
//!   at the configured braking), each timed apart.
//!
//! Each nest is planned for its own kind of part. The total per part is their sum in one
//! repetition; the total with the curves cached is choice + look-up + plan, what the scheduler spends on a part (it traces every nest's
//! curves once at its start, `Sorting::prepare_nests`). The trace is also timed on one thread and with
//! 20 speed seeds instead of 40, each reported with whether its band and decision (φ and ẏ)
//! are those of the default trace. Every timing runs in the same run, interleaved (the order
//! of the traces turns from one repetition to the next), and is reported by its median over
//! the repetitions (the machine is shared). Target: total per part ≤ 100 ms p50 on every nest.
//!
//! The decision is checked against `SortRun::plan` with the same curves and predictor: the
//! default trace's note says whether it chose the same goal.

use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::time::Instant;
use throwcell_config::CellConfig;
use throwcell_fit::median;
use throwcell_model::{Cell, FlightModel, Goal, PhiInterval, SearchOptions};
use throwcell_plan::Planner;
use throwcell_schedule::{
    choose_y_dot, descent_angle, equivalent_in_band, sample_flight, Curves, Event, Layout, Nest, Obstacle, Owner,
    PoseAt, Scene, SortRun, SortSettings, YDotChoice,
};

const REPETITIONS: usize = 11;
const TARGET_MS: f64 = 100.0;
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

/// The scheduler's decision for the part assigned to `nest` (presented unturned) from
/// `curves`: the band, φ in it, and ẏ by [`choose_y_dot`].
fn decide(
    curves: &Curves,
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
    let band = curves.reach();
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

fn main() {
    let config = CellConfig::default();
    let layout = config.layout().expect("the shipped layout is valid");
    // Each kind of part's cell and flight model, by kind index.
    let cells: Vec<Cell> = (0..config.parts().count())
        .map(|k| config.cell_for(k).expect("the shipped kinds are valid"))
        .collect();
    let models: Vec<Box<dyn FlightModel>> = cells
        .iter()
        .enumerate()
        .map(|(k, c)| config.flight_model_for(k, c).expect("the shipped flight models"))
        .collect();
    let settings = config.sort.settings();
    let y_dots = settings.y_dot.values().expect("the shipped ẏ candidates");
    // The planner process's planners, one per kind, built once as at its start.
    let planners: Vec<Planner> = cells
        .iter()
        .zip(&models)
        .map(|(c, m)| Planner::new(c, m.as_ref(), config.planner.clone()).expect("the shipped planner settings"))
        .collect();
    let default = SearchOptions::default();
    let traces = [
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
    ];
    let nests: Vec<Nest> = layout.nests().cloned().collect();

    struct Times {
        setup: Vec<f64>,
        traces: Vec<Vec<f64>>,
        predictions: Vec<f64>,
        choice: Vec<f64>,
        preview: Vec<f64>,
        plan: Vec<f64>,
        own_order: Vec<f64>,
        release_states: Vec<f64>,
        total: Vec<f64>,
        cached: Vec<f64>,
    }
    let mut times: Vec<Times> = nests
        .iter()
        .map(|_| Times {
            setup: Vec::new(),
            traces: vec![Vec::new(); traces.len()],
            predictions: Vec::new(),
            choice: Vec::new(),
            preview: Vec::new(),
            plan: Vec::new(),
            own_order: Vec::new(),
            release_states: Vec::new(),
            total: Vec::new(),
            cached: Vec::new(),
        })
        .collect();
    // Per nest: each trace's decision (from the first repetition), the curves' count, the plan.
    let mut decisions: Vec<Vec<(usize, Decision)>> = nests.iter().map(|_| Vec::new()).collect();
    let mut curve_counts = vec![0; nests.len()];
    let mut plans: Vec<Option<Value>> = vec![None; nests.len()];
    // Whether the plan with the predicted braking first was, every time, the planner's own.
    let mut same_plan = vec![true; nests.len()];
    // The same decisions through `SortRun::plan`, which builds its scene itself: a part is
    // assigned to each nest (a nest only reserved is no obstacle), then each is planned.
    let mut run = SortRun::new(layout.clone(), settings.clone()).expect("the shipped layout");
    let mut part_of = BTreeMap::new();
    for part in 1..=nests.len() as u64 {
        run.arrive(part, &nests[part as usize - 1].kind, 0.0)
            .expect("a part arrives");
        if let Ok(Event::Assigned { nest, .. }) = run.assign(part) {
            part_of.insert(nest, part);
        }
    }
    let mut sort_run_goals: Vec<Option<Goal>> = vec![None; nests.len()];

    for rep in 0..REPETITIONS {
        for (k, nest) in nests.iter().enumerate() {
            let t = &mut times[k];
            let kind = config.kind_index(&nest.kind).expect("a nest's kind is configured");
            let (cell, model, planner) = (&cells[kind], models[kind].as_ref(), &planners[kind]);
            // The scheduler's side: its planner's brakings and the flight model of each.
            let start = Instant::now();
            let scheduler_planner =
                Planner::new(cell, model, config.planner.clone()).expect("the shipped planner settings");
            let brakings = scheduler_planner.brakings();
            let models: Vec<&dyn FlightModel> = brakings.iter().map(|(_, m)| m.as_deref().unwrap_or(model)).collect();
            let setup = elapsed_ms(start);
            t.setup.push(setup);
            curve_counts[k] = models.len() * y_dots.len();

            let mut default_curves = None;
            for j in (0..traces.len()).map(|i| (i + rep) % traces.len()) {
                let start = Instant::now();
                let curves = Curves::trace(&models, cell, [nest.pose[0], nest.pose[1]], &y_dots, &traces[j].search);
                t.traces[j].push(elapsed_ms(start));
                if rep == 0 {
                    let predictions = predict_flights(&curves, nest, &config, &y_dots);
                    decisions[k].push((j, decide(&curves, &predictions, nest, &layout, &settings)));
                }
                if j == 0 {
                    default_curves = Some(curves);
                }
            }
            let curves = default_curves.expect("the default trace ran");
            let start = Instant::now();
            let predictions = predict_flights(&curves, nest, &config, &y_dots);
            t.predictions.push(elapsed_ms(start));
            if rep == 0 {
                sort_run_goals[k] = part_of.get(&nest.id).and_then(|&part| {
                    match run.plan(part, &curves.reach(), predictor(&predictions)) {
                        Ok(Event::Planned { goal, .. }) => Some(goal),
                        _ => None,
                    }
                });
            }

            let start = Instant::now();
            let decision = decide(&curves, &predictions, nest, &layout, &settings);
            let choice = elapsed_ms(start);
            t.choice.push(choice);

            let (preview, plan) = match decision.choice {
                Some(c) => {
                    // As the scheduler asks: the braking that reaches the goal by its curves first.
                    let braking = curves
                        .release(&c.goal)
                        .and_then(|(m, _)| models.iter().position(|&b| std::ptr::addr_eq(b, m)))
                        .map(|i| brakings[i].0);
                    // The transfer's second look-up takes the release state the curves give the
                    // virtual goal's orientation (no learning here: the goal's own).
                    let start = Instant::now();
                    let _ = curves.release(&c.goal);
                    let preview = elapsed_ms(start);
                    let start = Instant::now();
                    let result = planner.plan_trying_first(&c.goal, braking);
                    let ms = elapsed_ms(start);
                    let start = Instant::now();
                    let own = planner.plan(&c.goal);
                    t.own_order.push(elapsed_ms(start));
                    let same = match (&result, &own) {
                        (Ok(a), Ok(b)) => a.control_points == b.control_points,
                        _ => false,
                    };
                    same_plan[k] &= same;
                    plans[k] = Some(match result {
                        Ok(p) => json!({
                            "goal": [p.goal.x, p.goal.y, p.goal.phi.to_degrees(), p.goal.y_dot],
                            "objective": p.objective, "starts": p.starts,
                            "successful_starts": p.successful_starts, "braking": p.braking.deceleration,
                        }),
                        Err(e) => json!({ "error": e.to_string() }),
                    });
                    // The release states the planner looks for on its own, within the plan.
                    let start = Instant::now();
                    let _ = planner.release_states(&c.goal);
                    t.release_states.push(elapsed_ms(start));
                    (preview, ms)
                }
                None => (0.0, 0.0),
            };
            t.preview.push(preview);
            t.plan.push(plan);
            t.total
                .push(setup + t.traces[0][rep] + t.predictions[rep] + choice + preview + plan);
            t.cached.push(choice + preview + plan);
        }
    }
    // The decisions in the order of `traces`.
    for d in &mut decisions {
        d.sort_by_key(|(j, _)| *j);
    }
    let decisions: Vec<Vec<Decision>> = decisions
        .into_iter()
        .map(|d| d.into_iter().map(|(_, d)| d).collect())
        .collect();

    println!(
        "{:>4} {:<44} {:>9} {:>9} {:>7} {:<10} note",
        "nest", "item", "p50 ms", "min ms", "ratio", "to"
    );
    let mut nest_rows = Vec::new();
    for (k, nest) in nests.iter().enumerate() {
        let t = &times[k];
        let d0 = &decisions[k][0];
        let decided = match (d0.phi, d0.choice) {
            (Some(phi), Some(c)) => format!(
                "φ {:.2}°, ẏ {} m/s, clearance {:.1} mm",
                phi.to_degrees(),
                c.goal.y_dot,
                c.clearance.distance * 1e3
            ),
            _ => format!("no choice: {}", d0.error.as_deref().unwrap_or("?")),
        };
        let setup_row = row(nest.id, "setup (planner, brakings)", &t.setup, None, "");
        let default_p50 = p50(&t.traces[0]);
        let mut trace_json = Vec::new();
        for (j, tr) in traces.iter().enumerate() {
            let d = &decisions[k][j];
            let band_diff = band_difference(&d.band, &d0.band);
            let same_band = band_diff.is_some_and(|b| b <= BAND_TOLERANCE);
            let same_choice = d.phi == d0.phi && d.choice.map(|c| c.goal.y_dot) == d0.choice.map(|c| c.goal.y_dot);
            let note = match j {
                0 => format!(
                    "{} curves; {decided}; SortRun::plan decides {}",
                    curve_counts[k],
                    if sort_run_goals[k].is_some() && sort_run_goals[k] == d0.choice.map(|c| c.goal) {
                        "the same"
                    } else {
                        "OTHERWISE"
                    }
                ),
                _ => format!(
                    "band {} (max Δ {}), decision {}",
                    if same_band { "same" } else { "DIFFERS" },
                    band_diff.map_or("—: other intervals".into(), |b| format!("{:.4}°", b.to_degrees())),
                    if same_choice { "same" } else { "DIFFERS" },
                ),
            };
            let ratio = (j > 0).then(|| (p50(&t.traces[j]) / default_p50, "default"));
            let r = row(nest.id, &format!("trace, {}", tr.name), &t.traces[j], ratio, &note);
            trace_json.push(json!({
                "variant": tr.name, "threads": tr.search.threads, "speed_seeds": tr.search.speed_seeds,
                "timing": r, "decision": decision_json(d),
                "band_max_difference_deg": band_diff.map(f64::to_degrees),
                "same_band": same_band, "same_decision": same_choice,
            }));
        }
        let predictions_row = row(nest.id, "predicted flights at each ẏ", &t.predictions, None, "");
        let choice_row = row(nest.id, "band + ẏ choice", &t.choice, None, "");
        let plan_note = match plans[k].as_ref() {
            Some(p) => match (p.get("error").and_then(Value::as_str), p["braking"].as_f64()) {
                (Some(e), _) => format!("refused: {e}"),
                (None, Some(b)) => format!("planned at braking {b:.1} rad/s²"),
                (None, None) => String::new(),
            },
            None => "no goal chosen".into(),
        };
        let preview_row = row(nest.id, "release state for the second look-up", &t.preview, None, "");
        let plan_row = row(nest.id, "plan of the chosen goal", &t.plan, None, &plan_note);
        let own_row = row(
            nest.id,
            "  the same, brakings in the planner's own order",
            &t.own_order,
            Some((p50(&t.own_order) / p50(&t.plan), "plan")),
            if same_plan[k] { "the same plan" } else { "ANOTHER PLAN" },
        );
        let release_row = row(
            nest.id,
            "  its first release-state search",
            &t.release_states,
            Some((p50(&t.release_states) / p50(&t.plan), "plan")),
            &format!(
                "Planner::release_states at {:.1} rad/s², timed apart: part of the plan",
                config.planner.braking_deceleration
            ),
        );
        let total = p50(&t.total);
        let cached = p50(&t.cached);
        let verdict = |v: f64| if v <= TARGET_MS { "pass" } else { "FAIL" };
        let total_row = row(
            nest.id,
            "total per part",
            &t.total,
            Some((total / TARGET_MS, "target")),
            &format!("target ≤ {TARGET_MS} ms: {}", verdict(total)),
        );
        let cached_row = row(
            nest.id,
            "total, curves cached (choice + look-up + plan)",
            &t.cached,
            Some((cached / total, "total")),
            &format!("target ≤ {TARGET_MS} ms: {}", verdict(cached)),
        );
        nest_rows.push(json!({
            "nest": nest.id, "pose": [nest.pose[0], nest.pose[1], nest.pose[2].to_degrees()],
            "curves": curve_counts[k], "decision": decision_json(d0), "plan": plans[k],
            "setup": setup_row, "traces": trace_json, "predictions": predictions_row, "choice": choice_row, "preview_timing": preview_row, "plan_timing": plan_row, "plan_own_order": own_row, "same_plan": same_plan[k], "plan_release_states": release_row,
            "sort_run_same_decision": sort_run_goals[k].is_some() && sort_run_goals[k] == d0.choice.map(|c| c.goal),
            "total": total_row, "cached": cached_row,
            "total_p50_ms": total, "cached_p50_ms": cached,
            "target_met": total <= TARGET_MS, "cached_target_met": cached <= TARGET_MS,
        }));
    }
    let worst = |key: &str| {
        nest_rows
            .iter()
            .filter_map(|r| r[key].as_f64())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (worst_total, worst_cached) = (worst("total_p50_ms"), worst("cached_p50_ms"));
    let met = |v: f64| if v <= TARGET_MS { "met" } else { "missed" };
    println!(
        "\nworst nest, p50 per part: {worst_total:.1} ms (target ≤ {TARGET_MS} ms: {}); \
         with the curves cached {worst_cached:.1} ms ({}); {} ẏ × {} brakings, {REPETITIONS} repetitions",
        met(worst_total),
        met(worst_cached),
        y_dots.len(),
        curve_counts.first().map_or(0, |c| c / y_dots.len().max(1)),
    );
    let out = json!({
        "repetitions": REPETITIONS,
        "target_ms": TARGET_MS,
        "band_tolerance_deg": BAND_TOLERANCE.to_degrees(),
        "y_dots": y_dots,
        "worst_total_p50_ms": worst_total,
        "worst_cached_p50_ms": worst_cached,
        "target_met": worst_total <= TARGET_MS,
        "cached_target_met": worst_cached <= TARGET_MS,
        "nests": nest_rows,
    });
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
