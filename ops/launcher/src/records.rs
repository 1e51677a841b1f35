//! What the launcher writes of a run: a [`ThrowRecord`] per part (`outcomes.jsonl`, the
//! `throw_result` log line) and the [`Summary`] (`summary.json`).

use crate::follow::Part;
use crate::Args;
use std::collections::BTreeMap;
use std::path::Path;
use throwcell_bus::topics::{PlanStatus, ThrowStatus};
use throwcell_bus::BadCount;
use throwcell_config::{CellConfig, FlightModelKind};
use throwcell_model::FlightParams;
use throwcell_rundir::summary::{
    LearnSummary, Parts, PlannerMs, ServoStats, Summary, ThresholdSummary, ThrowRecord, TimesUs, Timing,
};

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
    if z_d.is_some() {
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

/// The fields of each line a process logged as `event = <event>`.
fn events(logs: &Path, process: &str, event: &str) -> Vec<serde_json::Value> {
    let Ok(text) = std::fs::read_to_string(logs.join(format!("{process}.jsonl"))) else {
        return Vec::new();
    };
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["fields"]["event"] == event)
        .map(|mut v| v["fields"].take())
        .collect()
}

/// The field `field` of each line a process logged as `event = <event>`.
fn logged_values(logs: &Path, process: &str, event: &str, field: &str) -> Vec<serde_json::Value> {
    events(logs, process, event)
        .into_iter()
        .map(|mut f| f[field].take())
        .collect()
}

/// The samples each process refused, by process and topic: the sum of the `bad_samples` lines
/// each of its runs logged as it stopped.
fn bad_samples(logs: &Path) -> BTreeMap<String, BTreeMap<String, BadCount>> {
    let mut table: BTreeMap<String, BTreeMap<String, BadCount>> = BTreeMap::new();
    for process in ["launch", "sim", "servo", "vision", "planner", "scheduler", "record"] {
        for f in events(logs, process, "bad_samples") {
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
fn decision_ms(logs: &Path) -> Vec<f64> {
    let mut per_part = std::collections::BTreeMap::<u64, f64>::new();
    for (process, event, field) in [("scheduler", "decided", "decide_ms"), ("planner", "plan", "solve_ms")] {
        let parts = logged_values(logs, process, event, "part");
        for (part, ms) in parts.iter().zip(logged_values(logs, process, event, field)) {
            if let (Some(part), Some(ms)) = (part.as_u64(), ms.as_f64()) {
                *per_part.entry(part).or_default() += ms;
            }
        }
    }
    per_part.into_values().collect()
}

/// [`logged_values`] that are numbers.
fn logged(logs: &Path, process: &str, event: &str, field: &str) -> Vec<f64> {
    logged_values(logs, process, event, field)
        .iter()
        .filter_map(serde_json::Value::as_f64)
        .collect()
}

/// The learn scenario's result, judged with the simulator's truth.
fn learn_summary(args: &Args, config: &CellConfig, logs: &Path, throws: &[ThrowRecord]) -> LearnSummary {
    let l = &config.learn;
    let threshold = ThresholdSummary {
        pos_mm: l.threshold_pos_mm,
        phi_deg: l.threshold_phi_deg,
        y_dot: l.threshold_y_dot,
    };
    let first = |on: &dyn Fn(&ThrowRecord) -> bool| throws.iter().find(|t| on(t)).and_then(|t| t.trial);
    let measured = |t: &ThrowRecord| t.measured_error.is_some_and(|e| threshold.met(&e));
    let start = logged_values(logs, "scheduler", "learn_start", "source");
    LearnSummary {
        converged_at: first(&|t| measured(t) && t.true_error.is_some_and(|e| threshold.met(&e))),
        measured_converged_at: first(&measured),
        strategy: args.strategy.clone().unwrap_or_else(|| l.strategy.clone()),
        model: match config.flight.model {
            FlightModelKind::Release => "release",
            FlightModelKind::Ideal => "ideal",
        }
        .into(),
        threshold,
        start: start.first().and_then(|v| v.as_str()).unwrap_or("unknown").into(),
    }
}

/// The servo loop's figures: its ticks and safe stops as the servo counted them, the rest from
/// the simulator's loop clock.
fn servo_stats(logs: &Path) -> ServoStats {
    let sim_stats = events(logs, "sim", "sim_stats");
    let servo_stats = events(logs, "servo", "servo_stats");
    let sim = |field: &str| sim_stats.first().and_then(|f| f[field].as_f64());
    let times = |name: &str| {
        let f = |field: &str| sim(&format!("{name}_us_{field}"));
        match (f("min"), f("mean"), f("max"), f("p99"), f("p999")) {
            (Some(min), Some(mean), Some(max), Some(p99), Some(p999)) => Some(TimesUs {
                min,
                mean,
                max,
                p99,
                p999,
            }),
            _ => None,
        }
    };
    ServoStats {
        ticks: servo_stats.first().and_then(|f| f["ticks"].as_u64()).unwrap_or(0),
        deadline_misses: sim("deadline_misses").unwrap_or(0.0) as u64,
        overruns: sim("overruns").unwrap_or(0.0) as u64,
        period_us: times("period"),
        max_late_us: sim("max_late_us").unwrap_or(0.0),
        work_us: times("work"),
        stale_stops: servo_stats.iter().filter_map(|f| f["stale_events"].as_u64()).sum(),
        watchdog_stops: sim("watchdog_stops").unwrap_or(0.0) as u64,
    }
}

pub fn write_summary(
    args: &Args,
    config: &CellConfig,
    run_dir: &Path,
    logs: &Path,
    followed: crate::follow::Followed,
    completed: bool,
) -> Result<Summary, String> {
    let (throws, end_s, faults) = (followed.records, followed.end_s, followed.faults);
    let parts = Parts::of(&throws, crate::follow::part_count(args));
    let sort = match crate::follow::sorting(args) {
        true => Some(crate::sorting::Judge::new(config, crate::follow::assembling(args))?.summary(&throws, end_s)),
        false => None,
    };
    let learn = crate::follow::learning(args).then(|| learn_summary(args, config, logs, &throws));
    let summary = Summary {
        scenario: args.scenario.clone(),
        seed: args.seed,
        mode: if args.realtime { "realtime" } else { "lockstep" }.into(),
        completed,
        throws,
        servo: servo_stats(logs),
        planner_ms: PlannerMs::of(&match sort.is_some() {
            true => decision_ms(logs),
            false => logged(logs, "planner", "plan", "solve_ms"),
        }),
        parts,
        learn,
        sort,
        faults,
        bad_samples: bad_samples(logs),
    };
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    std::fs::write(run_dir.join("summary.json"), text).map_err(|e| format!("cannot write summary.json: {e}"))?;
    Ok(summary)
}
