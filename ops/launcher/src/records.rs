//! What the launcher writes of a run: a [`ThrowRecord`] per part (`outcomes.jsonl`, the
//! `throw_result` log line) and the [`Summary`] (`summary.json`).

use crate::follow::Part;
use crate::processes::{part_count, Process, LAUNCHER};
use crate::Args;
use std::collections::BTreeMap;
use throwcell_bus::topics::{PlanStatus, ThrowStatus};
use throwcell_bus::BadCount;
use throwcell_config::{CellConfig, FlightModelKind};
use throwcell_model::FlightParams;
use throwcell_rundir::summary::{
    LearnSummary, LoopFigures, Parts, PlannerMs, SimLoop, Summary, ThresholdSummary, ThrowRecord, Timing,
};
use throwcell_rundir::RunDir;

/// The record of part `id`. A learn run's errors are against its goal `z_d`, and a sort run's
/// against its nest's, while the plan aimed at the requested virtual goal.
pub fn record(id: u64, p: &Part, z_d: Option<[f64; 4]>) -> ThrowRecord {
    let requested = p.goal.unwrap_or([f64::NAN; 4]);
    let goal = z_d.unwrap_or(requested);
    let planned = p
        .plan
        .filter(|pl| pl.status() == Some(PlanStatus::Planned))
        .map(|pl| FlightParams {
            theta: pl.release[0],
            theta_dot: pl.release[1],
            radius: pl.release[2],
            flight_time: pl.release[3],
        });
    let measured = p
        .outcome
        .filter(|o| o.status() == Some(ThrowStatus::Fitted))
        .map(|o| o.z);
    let truth = p.landing.and_then(|l| l.truth());
    let mut r = ThrowRecord::new(id, goal, planned, measured, truth);
    // A part whose request this launcher never saw (under way when a resumed run's cell
    // stopped) has no virtual goal, rather than one of NaNs the summary could not read back.
    if let (Some(_), Some(requested)) = (z_d, p.goal) {
        r.virtual_goal = Some(throwcell_rundir::summary::z_deg(&requested));
    }
    r.thrown = !p.unthrown();
    r.under_way_at_stop = p.under_way_at_stop;
    if let Some(l) = p.landing {
        r.caught = l.is_caught();
        r.nest = l.is_caught().then_some(l.nest);
    }
    r.samples = p.outcome.map_or(0, |o| o.samples);
    r.presentation = p.presentation;
    r.frames_received = p.outcome.map_or(0, |o| o.frames_received);
    r.frames_published = p.landing.map_or(0, |l| l.frames_published);
    r.timing = p.arrived_ns.map(|arrived| {
        let s = |ns: u64| ns as f64 * 1e-9;
        let released = p.started.map(|t| s(t.release_ns));
        // The servo brakes from θ̇_t at the plan's deceleration.
        let braking = planned
            .map(|u| u.theta_dot.abs())
            .zip(p.plan.map(|pl| pl.braking_deceleration));
        Timing {
            on_conveyor_s: p.on_conveyor_ns.map(s),
            arrived_s: s(arrived),
            started_s: p.started.map(|t| s(t.start_ns)),
            released_s: released,
            braked_s: released
                .zip(braking.filter(|(_, d)| *d > 0.0))
                .map(|(r, (w, d))| r + w / d),
            start_theta: p.plan.filter(|_| planned.is_some()).map(|pl| pl.theta0),
            // θ_t + θ̇_t |θ̇_t| / (2 a_b): where the braking brings the arm to rest.
            braked_theta: planned
                .zip(p.plan.map(|pl| pl.braking_deceleration))
                .and_then(|(u, d)| (d > 0.0).then(|| u.theta + u.theta_dot * u.theta_dot.abs() / (2.0 * d))),
        }
    });
    r
}

/// The throw's `throw_result` log line (what `ops/tail` shows as one sentence).
pub fn log_result(r: &ThrowRecord) {
    let m = r.measured_error;
    let t = r.true_error;
    tracing::info!(
        event = "throw_result",
        part = r.part,
        nest = r.nest.map_or(-1, i64::from),
        pos_mm = m.map_or(f64::NAN, |e| e.pos_mm),
        phi_deg = m.map_or(f64::NAN, |e| e.phi_deg),
        vy_mps = m.map_or(f64::NAN, |e| e.vy_mps),
        true_pos_mm = t.map_or(f64::NAN, |e| e.pos_mm),
        true_phi_deg = t.map_or(f64::NAN, |e| e.phi_deg),
        true_vy_mps = t.map_or(f64::NAN, |e| e.vy_mps),
        caught = r.caught,
        "throw result"
    );
}

/// The fields of each line `process` logged as `event = <event>`.
fn events(run: &RunDir, process: &str, event: &str) -> Vec<serde_json::Value> {
    let Ok(text) = std::fs::read_to_string(run.log(process)) else {
        return Vec::new();
    };
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["fields"]["event"] == event)
        .map(|mut v| v["fields"].take())
        .collect()
}

/// The field `field` of each line `process` logged as `event = <event>`.
fn logged_values(run: &RunDir, process: Process, event: &str, field: &str) -> Vec<serde_json::Value> {
    events(run, process.name(), event)
        .into_iter()
        .map(|mut f| f[field].take())
        .collect()
}

/// The samples each process refused, by process and topic: the sum of the `bad_samples` lines
/// each of its runs logged as it stopped.
fn bad_samples(run: &RunDir) -> BTreeMap<String, BTreeMap<String, BadCount>> {
    let mut table: BTreeMap<String, BTreeMap<String, BadCount>> = BTreeMap::new();
    let names = std::iter::once(LAUNCHER).chain(Process::ALL.iter().map(|p| p.name()));
    for process in names {
        for f in events(run, process, "bad_samples") {
            let Some(topic) = f["topic"].as_str() else { continue };
            let n = |k: &str| f[k].as_u64().unwrap_or(0);
            let count = table
                .entry(process.to_owned())
                .or_default()
                .entry(topic.to_owned())
                .or_default();
            count.invalid += n("invalid");
            count.stale += n("stale");
            count.repeated += n("repeated");
        }
    }
    table
}

/// The sort scenario's planning time of each part, ms: the scheduler's decision (its nest and
/// the ẏ search) and every plan the planner made for it (the preview and the throw).
fn decision_ms(run: &RunDir) -> Vec<f64> {
    let mut per_part = std::collections::BTreeMap::<u64, f64>::new();
    for (process, event, field) in [
        (Process::Scheduler, "decided", "decide_ms"),
        (Process::Planner, "plan", "solve_ms"),
    ] {
        let parts = logged_values(run, process, event, "part");
        for (part, ms) in parts.iter().zip(logged_values(run, process, event, field)) {
            if let (Some(part), Some(ms)) = (part.as_u64(), ms.as_f64()) {
                *per_part.entry(part).or_default() += ms;
            }
        }
    }
    per_part.into_values().collect()
}

/// [`logged_values`] that are numbers.
fn logged(run: &RunDir, process: Process, event: &str, field: &str) -> Vec<f64> {
    logged_values(run, process, event, field)
        .iter()
        .filter_map(serde_json::Value::as_f64)
        .collect()
}

/// The learn scenario's result, judged with the simulator's truth.
fn learn_summary(args: &Args, config: &CellConfig, run: &RunDir, throws: &[ThrowRecord]) -> LearnSummary {
    let l = &config.learn;
    let threshold = ThresholdSummary {
        pos_mm: l.threshold_pos_mm,
        phi_deg: l.threshold_phi_deg,
        y_dot: l.threshold_y_dot,
    };
    let first = |on: &dyn Fn(&ThrowRecord) -> bool| throws.iter().find(|t| on(t)).and_then(|t| t.trial);
    let measured = |t: &ThrowRecord| t.measured_error.is_some_and(|e| threshold.met(&e));
    let start = logged_values(run, Process::Scheduler, "learn_start", "source");
    LearnSummary {
        converged_at: first(&|t| measured(t) && t.true_error.is_some_and(|e| threshold.met(&e))),
        measured_converged_at: first(&measured),
        strategy: args
            .strategy
            .map_or_else(|| l.strategy.clone(), |s| s.name().to_owned()),
        model: match config.flight.model {
            FlightModelKind::Release => "release",
            FlightModelKind::Ideal => "ideal",
        }
        .into(),
        threshold,
        start: start.first().and_then(|v| v.as_str()).unwrap_or("unknown").into(),
    }
}

/// The run's loop figures: every stats file of the run directory added up.
fn loop_figures(run: &RunDir) -> LoopFigures {
    let figures = LoopFigures::of(run);
    for why in &figures.unreadable {
        tracing::warn!(%why, "a stats file could not be read: its figures are left out");
    }
    figures
}

pub fn write_summary(
    args: &Args,
    config: &CellConfig,
    run: &RunDir,
    followed: crate::follow::Followed,
    completed: bool,
) -> Result<Summary, String> {
    let (throws, end_s, faults) = (followed.records, followed.end_s, followed.faults);
    let (cell_time_s, wall_time_s) = (end_s, followed.wall_s);
    let parts = Parts::of(&throws, part_count(args));
    let scenario = args.scenario;
    let sort = match scenario.sorting() {
        true => Some(crate::sorting::Judge::new(config, scenario.assembling())?.summary(&throws, end_s)),
        false => None,
    };
    let learn = scenario.learning().then(|| learn_summary(args, config, run, &throws));
    let figures = loop_figures(run);
    let summary = Summary {
        scenario: scenario.name().into(),
        seed: args.seed,
        mode: if args.realtime { "realtime" } else { "lockstep" }.into(),
        completed,
        cell_time_s,
        wall_time_s,
        throws,
        sim: SimLoop::of(&figures.sim),
        servo: figures.servo,
        planner_ms: PlannerMs::of(&match sort.is_some() {
            true => decision_ms(run),
            false => logged(run, Process::Planner, "plan", "solve_ms"),
        }),
        parts,
        learn,
        sort,
        faults,
        bad_samples: bad_samples(run),
    };
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    std::fs::write(run.summary(), text).map_err(|e| format!("cannot write summary.json: {e}"))?;
    Ok(summary)
}
