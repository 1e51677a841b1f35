//! What the launcher writes of a run: a [`ThrowRecord`] per part (`outcomes.jsonl`, the
//! `throw_result` log line) and the [`Summary`] (`summary.json`).

use crate::follow::Part;
use crate::Args;
use std::path::Path;
use throwcell_bus::topics::{PlanStatus, ThrowStatus};
use throwcell_model::FlightParams;
use throwcell_rundir::summary::{Parts, PlannerMs, ServoStats, Summary, ThrowRecord};

/// The record of part `id`.
pub fn record(id: u64, p: &Part) -> ThrowRecord {
    let goal = p.goal.unwrap_or([f64::NAN; 4]);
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
    r.thrown = !p.unthrown();
    if let Some(l) = p.landing {
        r.caught = l.is_caught();
        r.nest = l.is_caught().then_some(l.nest);
    }
    r.samples = p.outcome.map_or(0, |o| o.samples);
    r.frames_received = p.outcome.map_or(0, |o| o.frames_received);
    r.frames_published = p.landing.map_or(0, |l| l.frames_published);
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

/// Numbers a process logged as `event = <event>`: the field `field` of each such line.
fn logged(logs: &Path, process: &str, event: &str, field: &str) -> Vec<f64> {
    let Ok(text) = std::fs::read_to_string(logs.join(format!("{process}.jsonl"))) else {
        return Vec::new();
    };
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["fields"]["event"] == event)
        .filter_map(|v| v["fields"][field].as_f64())
        .collect()
}

pub fn write_summary(
    args: &Args,
    run_dir: &Path,
    logs: &Path,
    throws: Vec<ThrowRecord>,
    completed: bool,
) -> Result<Summary, String> {
    let parts = Parts::of(&throws);
    let summary = Summary {
        scenario: args.scenario.clone(),
        seed: args.seed,
        mode: if args.realtime { "realtime" } else { "lockstep" }.into(),
        completed,
        throws,
        servo: ServoStats {
            ticks: logged(logs, "servo", "servo_stats", "ticks")
                .first()
                .copied()
                .unwrap_or(0.0) as u64,
            deadline_misses: logged(logs, "sim", "sim_stats", "deadline_misses")
                .first()
                .copied()
                .unwrap_or(0.0) as u64,
        },
        planner_ms: PlannerMs::of(&logged(logs, "planner", "plan", "solve_ms")),
        parts,
    };
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    std::fs::write(run_dir.join("summary.json"), text).map_err(|e| format!("cannot write summary.json: {e}"))?;
    Ok(summary)
}
