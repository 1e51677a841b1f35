//! What a run records: one [`ThrowRecord`] per throw (`outcomes.jsonl`) and the [`Summary`]
//! of the run (`summary.json`).

use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;
use throwcell_model::FlightParams;
use throwcell_telemetry::stats::{ServoFigures, SimFigures, Times};

use crate::RunDir;

/// Errors of a state z = (x, y, φ, ẏ) against a reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ZError {
    /// Norm of the (x, y) error, mm.
    pub pos_mm: f64,
    /// |φ error| wrapped to ±180°, degrees.
    pub phi_deg: f64,
    /// |ẏ error|, m/s.
    pub vy_mps: f64,
}

impl ZError {
    /// `z` against `reference`, both (x m, y m, φ rad, ẏ m/s).
    pub fn between(z: &[f64; 4], reference: &[f64; 4]) -> ZError {
        ZError {
            pos_mm: (z[0] - reference[0]).hypot(z[1] - reference[1]) * 1e3,
            phi_deg: wrap_deg((z[2] - reference[2]).to_degrees()).abs(),
            vy_mps: (z[3] - reference[3]).abs(),
        }
    }
}

pub use throwcell_model::angle::wrap_deg;

/// z in the run files' units: [x m, y m, φ degrees, ẏ m/s].
pub fn z_deg(z: &[f64; 4]) -> [f64; 4] {
    [z[0], z[1], z[2].to_degrees(), z[3]]
}

/// `planned_release` as the run files write it: u of eq (11) as an object
/// `{theta, theta_dot, radius, flight_time}` (or null).
mod planned_release {
    use super::*;
    use serde::Serializer;
    use throwcell_model::FlightParams;

    #[derive(Serialize, Deserialize)]
    #[serde(remote = "FlightParams")]
    struct Fields {
        theta: f64,
        theta_dot: f64,
        radius: f64,
        flight_time: f64,
    }

    #[derive(Serialize, Deserialize)]
    struct Wrapped(#[serde(with = "Fields")] FlightParams);

    pub fn serialize<S: Serializer>(u: &Option<FlightParams>, s: S) -> Result<S::Ok, S::Error> {
        u.map(Wrapped).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<FlightParams>, D::Error> {
        Ok(Option::<Wrapped>::deserialize(d)?.map(|w| w.0))
    }
}

/// Reads [x, y, φ°, ẏ] with null for NaN, as serde_json writes a NaN.
fn null_as_nan<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 4], D::Error> {
    Ok(<[Option<f64>; 4]>::deserialize(d)?.map(|v| v.unwrap_or(f64::NAN)))
}

/// A line of `outcomes.jsonl` that is not a [`ThrowRecord`].
#[derive(Debug, thiserror::Error)]
#[error("{} line {line}: {why}", path.display())]
pub struct BadRecord {
    pub path: PathBuf,
    pub line: usize,
    pub why: String,
}

/// The records of `run` (`outcomes.jsonl`; none without the file), blank lines passed over.
pub fn read_outcomes(run: &RunDir) -> Result<Vec<ThrowRecord>, BadRecord> {
    let path = run.outcomes();
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    (text.lines().enumerate())
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| BadRecord {
                path: path.clone(),
                line: i + 1,
                why: e.to_string(),
            })
        })
        .collect()
}

/// One throw, as `outcomes.jsonl` holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThrowRecord {
    pub part: u64,
    /// [x, y, φ°, ẏ]; NaN (written as null) for a part that got no goal.
    #[serde(deserialize_with = "null_as_nan")]
    pub goal: [f64; 4],
    /// The learn scenario's trial (1-based) and the virtual goal ẑ it was planned for
    /// [x, y, φ°, ẏ]; absent in other scenarios, where the plan aims at `goal`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trial: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub virtual_goal: Option<[f64; 4]>,
    /// The release state u the plan aimed for; none when no plan was made.
    #[serde(with = "planned_release", default)]
    pub planned_release: Option<FlightParams>,
    /// z at the goal time from the camera fit, and from the simulator: [x, y, φ°, ẏ].
    pub measured: Option<[f64; 4]>,
    pub truth: Option<[f64; 4]>,
    pub measured_error: Option<ZError>,
    pub true_error: Option<ZError>,
    /// Camera against truth.
    pub fit_error: Option<ZError>,
    pub nest: Option<u32>,
    pub caught: bool,
    /// False when the part was taken off the line because the arm never took it.
    #[serde(default = "thrown_by_default")]
    pub thrown: bool,
    /// Under way when the whole cell stopped: the resumed run took it off the line, as its
    /// journal says (recirculated, whether or not this run saw its plan).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub under_way_at_stop: bool,
    /// Camera frames used by the fit (outliers and frames without a pose left out).
    pub samples: u32,
    /// Camera frames that saw the part in flight, by the simulator's count.
    #[serde(default)]
    pub frames_published: u32,
    /// Of those, the frames that reached the camera fit.
    #[serde(default)]
    pub frames_received: u32,
    /// The sort scenario's nest the part was assigned to, by the scheduler's journal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assigned_nest: Option<u32>,
    /// How the part lay on the arm: an index into its kind's presentations.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub presentation: u32,
    /// Where the part came to rest by the truth [x, y, φ°], and how far its φ is there from
    /// its nest's, modulo the part's symmetry, °.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seat_error_deg: Option<f64>,
    /// At rest in a nest: how far its centre of mass is from the nest's goal by the truth, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seat_offset_mm: Option<f64>,
    /// Caught by a nest, but not its own or not in the wanted orientation.
    #[serde(default)]
    pub misplaced: bool,
    /// The least distance between the flying part and every pallet and placed part other
    /// than its own nest, by the truth, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_clearance_mm: Option<f64>,
    /// When, in cell time, the part arrived and was thrown.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<Timing>,
}

/// A part's times on the cell clock, s: when it came onto the conveyor, its arrival at the
/// pick position, the start of its throw, its release, and the end of the arm's braking after
/// it; and where the arm was then, rad: at the throw's start (θ_0) and at the braking's end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_conveyor_s: Option<f64>,
    pub arrived_s: f64,
    pub started_s: Option<f64>,
    pub released_s: Option<f64>,
    pub braked_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_theta: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub braked_theta: Option<f64>,
}

/// The conveyor as the arm kept up with it: how long parts waited on it for the arm (from
/// coming on to reaching the pick position), and the most that waited at once.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ConveyorWait {
    pub parts: usize,
    pub wait_mean_s: f64,
    pub wait_max_s: f64,
    /// The most parts on the conveyor at once, the one at the pick position included.
    pub most_waiting: usize,
}

impl ConveyorWait {
    /// Over the parts of `timings` that say when they came on; `None` if none does.
    pub fn of(timings: &[Timing]) -> Option<ConveyorWait> {
        let parts: Vec<(f64, f64)> = timings
            .iter()
            .filter_map(|t| Some((t.on_conveyor_s?, t.arrived_s)))
            .collect();
        if parts.is_empty() {
            return None;
        }
        let waits: Vec<f64> = parts.iter().map(|(on, at)| (at - on).max(0.0)).collect();
        // At each part's pick, the parts that had come on and were not picked before it.
        let most_waiting = parts
            .iter()
            .map(|&(_, at)| parts.iter().filter(|&&(on, picked)| on <= at && picked >= at).count())
            .max()
            .unwrap_or(0);
        Some(ConveyorWait {
            parts: parts.len(),
            wait_mean_s: waits.iter().sum::<f64>() / waits.len() as f64,
            wait_max_s: waits.iter().copied().fold(0.0, f64::max),
            most_waiting,
        })
    }
}

/// The sort cycle broken down, means over consecutive throws, s, so that its parts add up:
/// from one throw's start to the next's (`period` = `throw` + `braking` + `to_next_start`, and
/// `period_median`); the throw to release (`throw`); the braking after it (`braking`); from
/// the end of braking to the next throw's start (`to_next_start`: the return to its start, the
/// part settling on the arm, and any wait), of which the wait for the next part to arrive
/// (`waiting_for_part`, 0 when it was there; it waits for a full pallet's swap, say). Planning
/// takes no cell time in lock-step; in real time it is inside `to_next_start`. `bound` is the
/// least period the arm's limits allow these throws: each planned throw and its braking, and
/// the least time from the braking's end to the next throw's start (the quickest move there
/// and the part's settling on the arm).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Cycle {
    pub throws: usize,
    pub period: f64,
    pub period_median: f64,
    pub throw: f64,
    pub braking: f64,
    pub to_next_start: f64,
    pub waiting_for_part: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
}

impl Cycle {
    /// The breakdown over `timings` (in any order); `None` with fewer than two throws.
    /// `between(θ, θ_0)`: the least time from a braking's end at θ to the next throw's start
    /// at θ_0, for the bound.
    pub fn of(timings: &[Timing], between: impl Fn(f64, f64) -> f64) -> Option<Cycle> {
        // (arrived, started, released, braked) of each throw, in the order thrown.
        type Throw = (f64, f64, f64, f64);
        let mut thrown: Vec<(Throw, &Timing)> = (timings.iter())
            .filter_map(|t| Some(((t.arrived_s, t.started_s?, t.released_s?, t.braked_s?), t)))
            .collect();
        thrown.sort_by(|a, b| a.0 .1.total_cmp(&b.0 .1));
        // The bound's part of each pair: the throw, its braking and the least time on.
        let bounds: Option<Vec<f64>> = (thrown.windows(2))
            .map(|w| {
                let ((a, at), (_, bt)) = (w[0], w[1]);
                Some(a.3 - a.1 + between(at.braked_theta?, bt.start_theta?))
            })
            .collect();
        let thrown: Vec<Throw> = thrown.into_iter().map(|(t, _)| t).collect();
        if thrown.len() < 2 {
            return None;
        }
        // Throw n and throw n + 1.
        let pairs: Vec<(Throw, Throw)> = thrown.windows(2).map(|w| (w[0], w[1])).collect();
        let mean = |f: &dyn Fn(&(Throw, Throw)) -> f64| pairs.iter().map(f).sum::<f64>() / pairs.len() as f64;
        let mut periods: Vec<f64> = pairs.iter().map(|(a, b)| b.1 - a.1).collect();
        periods.sort_by(f64::total_cmp);
        let n = periods.len();
        Some(Cycle {
            throws: thrown.len(),
            period: mean(&|(a, b)| b.1 - a.1),
            period_median: if n % 2 == 1 {
                periods[n / 2]
            } else {
                0.5 * (periods[n / 2 - 1] + periods[n / 2])
            },
            throw: mean(&|(a, _)| a.2 - a.1),
            braking: mean(&|(a, _)| a.3 - a.2),
            to_next_start: mean(&|(a, b)| b.1 - a.3),
            waiting_for_part: mean(&|(a, b)| (b.0 - a.3).max(0.0)),
            bound: bounds.map(|b| b.iter().sum::<f64>() / b.len() as f64),
        })
    }
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

fn thrown_by_default() -> bool {
    true
}

impl ThrowRecord {
    /// Fills in the errors from goal, measured and true z (all in radians for φ).
    pub fn new(
        part: u64,
        goal: [f64; 4],
        planned_release: Option<FlightParams>,
        measured: Option<[f64; 4]>,
        truth: Option<[f64; 4]>,
    ) -> ThrowRecord {
        ThrowRecord {
            part,
            goal: z_deg(&goal),
            trial: None,
            virtual_goal: None,
            planned_release,
            measured: measured.as_ref().map(z_deg),
            truth: truth.as_ref().map(z_deg),
            measured_error: measured.map(|m| ZError::between(&m, &goal)),
            true_error: truth.map(|t| ZError::between(&t, &goal)),
            fit_error: measured.zip(truth).map(|(m, t)| ZError::between(&m, &t)),
            nest: None,
            caught: false,
            thrown: true,
            under_way_at_stop: false,
            samples: 0,
            frames_published: 0,
            frames_received: 0,
            assigned_nest: None,
            presentation: 0,
            rest: None,
            seat_error_deg: None,
            seat_offset_mm: None,
            misplaced: false,
            min_clearance_mm: None,
            timing: None,
        }
    }
}

/// The simulator's 1 kHz loop in `summary.json`, added up over every incarnation of the
/// simulator (both halves of a resumed run): its ticks; the ticks that went without the servo's
/// command a period after their state was sent (`deadline_misses`); the ticks that began over a
/// period behind their slot because the simulator's step ran long (`overruns`: the plant's
/// physics, not the servo); the wall time between tick starts (`period_us`; in lock-step the
/// compute pace); in real time, the wall time of the simulator's own work per tick once its
/// command was in (`work_us`: the plant's physics, the camera and the conveyor); the latest a
/// command came after the deadline of a tick that went without it; the drive watchdog's stops;
/// and the parts the conveyor brought.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SimLoop {
    pub ticks: u64,
    pub deadline_misses: u64,
    pub overruns: u64,
    pub period_us: Option<Times>,
    pub work_us: Option<Times>,
    pub max_late_us: f64,
    pub watchdog_stops: u64,
    pub parts: u64,
}

impl SimLoop {
    /// The summary of `f` (figures added up with [`SimFigures::merge`]).
    pub fn of(f: &SimFigures) -> SimLoop {
        SimLoop {
            ticks: f.ticks,
            deadline_misses: f.deadline_misses,
            overruns: f.overruns,
            period_us: f.period_us.times(),
            work_us: f.work_us.times(),
            max_late_us: f.max_late_us,
            watchdog_stops: f.watchdog_stops,
            parts: f.parts,
        }
    }
}

/// The loop figures of a run: every stats file of the run directory (each incarnation of each
/// process, both halves of a resumed run) added up, the simulator's and the servo's.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoopFigures {
    pub sim: SimFigures,
    pub servo: ServoFigures,
    /// The stats files read, and those that could not be (with why).
    pub files: usize,
    pub unreadable: Vec<String>,
}

impl LoopFigures {
    /// Adds up every stats file of `run`.
    pub fn of(run: &RunDir) -> LoopFigures {
        let mut figures = LoopFigures::default();
        for (_, _, path) in run.stats_files() {
            match throwcell_telemetry::stats::read(&path) {
                Ok(stats) => {
                    figures.files += 1;
                    if let Some(sim) = &stats.sim {
                        figures.sim.merge(sim);
                    }
                    if let Some(servo) = &stats.servo {
                        figures.servo.merge(servo);
                    }
                }
                Err(e) => figures.unreadable.push(e.to_string()),
            }
        }
        figures
    }
}

/// Planner solve times, ms.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PlannerMs {
    pub p50: f64,
    pub max: f64,
}

impl PlannerMs {
    pub fn of(times: &[f64]) -> PlannerMs {
        let mut t: Vec<f64> = times.iter().copied().filter(|v| v.is_finite()).collect();
        t.sort_by(|a, b| a.total_cmp(b));
        match t.len() {
            0 => PlannerMs::default(),
            n => PlannerMs {
                p50: t[n / 2],
                max: t[n - 1],
            },
        }
    }
}

/// What became of one part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fate {
    /// Caught by a nest (in the sort scenario: its own, in the wanted orientation).
    Placed,
    /// Caught by a nest, but not its own or not in the wanted orientation.
    Misplaced,
    /// No plan was made for it.
    Rejected,
    /// Planned, but the arm never took it: back to the conveyor's start.
    Recirculated,
    /// Thrown and not caught.
    Dropped,
}

impl ThrowRecord {
    pub fn fate(&self) -> Fate {
        match (
            self.planned_release.is_some() || self.under_way_at_stop,
            self.thrown,
            self.caught,
        ) {
            (false, _, _) => Fate::Rejected,
            (true, false, _) => Fate::Recirculated,
            (true, true, true) if self.misplaced => Fate::Misplaced,
            (true, true, true) => Fate::Placed,
            (true, true, false) => Fate::Dropped,
        }
    }
}

impl ThrowRecord {
    /// Where the throw ended, in words.
    pub fn place(&self) -> String {
        match (self.fate(), self.nest) {
            (Fate::Rejected, _) => "rejected (no plan)".into(),
            (Fate::Recirculated, _) => "not thrown (the arm never took it)".into(),
            (Fate::Misplaced, Some(n)) => format!("nest {n} (misplaced)"),
            (Fate::Placed | Fate::Dropped, Some(n)) => format!("nest {n}"),
            (_, None) => "dropped".into(),
        }
    }
}

/// What became of the parts.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Parts {
    /// Parts the conveyor brought.
    pub total: u64,
    pub placed: u64,
    #[serde(default)]
    pub misplaced: u64,
    /// Thrown and not caught.
    #[serde(default)]
    pub dropped: u64,
    pub rejected: u64,
    pub recirculated: u64,
    /// Parts with no fate at all.
    pub lost: u64,
}

impl Parts {
    /// The counts over `throws`, of the `brought` parts the conveyor brought.
    pub fn of(throws: &[ThrowRecord], brought: u64) -> Parts {
        let count = |fate| throws.iter().filter(|t| t.fate() == fate).count() as u64;
        let total = brought.max(throws.len() as u64);
        Parts {
            total,
            placed: count(Fate::Placed),
            misplaced: count(Fate::Misplaced),
            dropped: count(Fate::Dropped),
            rejected: count(Fate::Rejected),
            recirculated: count(Fate::Recirculated),
            lost: total - throws.len() as u64,
        }
    }
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub scenario: String,
    pub seed: u64,
    /// "lockstep" or "realtime".
    pub mode: String,
    pub completed: bool,
    /// The cell time of the last landing, s, and the wall time this launch followed the run
    /// for, from every process ready, s: in lock-step their ratio is how much faster than
    /// the world the cell ran.
    #[serde(default)]
    pub cell_time_s: f64,
    #[serde(default)]
    pub wall_time_s: f64,
    pub throws: Vec<ThrowRecord>,
    /// The simulator's loop, and the servo's (every incarnation of each added up).
    pub sim: SimLoop,
    pub servo: ServoFigures,
    /// Planning time: each plan's solve; in the sort scenario each part's, its nest and ẏ
    /// search in the scheduler and every plan made for it (preview and throw).
    pub planner_ms: PlannerMs,
    pub parts: Parts,
    /// The learn scenario's result.
    #[serde(default, flatten, skip_serializing_if = "Option::is_none")]
    pub learn: Option<LearnSummary>,
    /// The sort scenario's result.
    #[serde(default, flatten, skip_serializing_if = "Option::is_none")]
    pub sort: Option<SortSummary>,
    /// Every process that died during the run, in order.
    #[serde(default)]
    pub faults: Vec<Fault>,
    /// The samples each process refused, by process and topic (as each logged when it
    /// stopped; a killed process logs none).
    #[serde(default)]
    pub bad_samples: BTreeMap<String, BTreeMap<String, throwcell_bus::BadCount>>,
}

/// A process that died during the run, and how the cell recovered from it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    pub process: String,
    /// `"chaos"` for a kill of `--chaos`, else how it ended (`"signal: 9 (SIGKILL)"`, …).
    pub cause: String,
    /// When it was killed (chaos) or seen dead, ms of wall time since the run started.
    pub at_ms: f64,
    /// From the kill to the launcher seeing the process dead, ms; `None` when the launcher did
    /// not kill it (it does not know when it died).
    pub detected_ms: Option<f64>,
    /// From the kill (or its death seen) to the restarted process announcing itself ready,
    /// ms; `None`: not serving again (not restarted, or the run ended first).
    pub recovered_ms: Option<f64>,
}

/// The sort scenario's result in `summary.json`, by the simulator's truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SortSummary {
    /// Parts placed by their first throw over parts thrown.
    pub first_throw_success_rate: Option<f64>,
    /// The least clearance of any flight to every pallet and placed part but its own nest, mm.
    pub min_clearance_mm: Option<f64>,
    /// Parts placed per hour of simulated time.
    pub throughput_parts_per_hour: Option<f64>,
    /// The cycle broken down ([`Cycle`]).
    #[serde(default)]
    pub cycle_s: Option<Cycle>,
    /// How long parts waited on the conveyor for the arm ([`ConveyorWait`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conveyor: Option<ConveyorWait>,
    pub nests: Vec<NestSummary>,
    /// The assemble scenario: the stacks completed by the truth, each step's part at rest in
    /// its place (the last step's place held a part).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assemblies_completed: Option<usize>,
}

/// One nest and what came to rest in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NestSummary {
    pub id: u32,
    pub pallet: u32,
    pub kind: String,
    /// The goal it holds a part at: x m, y m, φ°.
    pub pose: [f64; 3],
    /// The parts at rest in it.
    pub held: Vec<u64>,
}

/// The learn scenario's result in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnSummary {
    /// The first trial whose measured and true errors are both under the threshold (judged
    /// with the simulator's truth), or null.
    pub converged_at: Option<u32>,
    /// The trial at which the scheduler, seeing only the camera, stopped on the threshold.
    pub measured_converged_at: Option<u32>,
    /// "paper" or "secant".
    pub strategy: String,
    /// The planner's flight model: "release" or "ideal".
    pub model: String,
    pub threshold: ThresholdSummary,
    /// Where the first trial aimed from: "fresh", "resumed" (this goal's learned state) or
    /// "transferred" (the correction learned at other goals).
    pub start: String,
}

/// A threshold in the run files' units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThresholdSummary {
    pub pos_mm: f64,
    pub phi_deg: f64,
    pub y_dot: f64,
}

impl ThresholdSummary {
    /// Whether every norm of `e` is under the threshold.
    pub fn met(&self, e: &ZError) -> bool {
        e.pos_mm < self.pos_mm && e.phi_deg < self.phi_deg && e.vy_mps < self.y_dot
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_cycle_adds_up_and_names_the_wait_for_a_part() {
        let t = |arrived_s: f64, started_s: f64| Timing {
            on_conveyor_s: None,
            arrived_s,
            started_s: Some(started_s),
            released_s: Some(started_s + 0.2),
            braked_s: Some(started_s + 0.25),
            start_theta: Some(-0.9),
            braked_theta: Some(0.6),
        };
        // Throws 1.2 s apart, and a part that arrived 1 s after the braking before it.
        let c = Cycle::of(&[t(0.0, 0.5), t(0.3, 1.7), t(2.95, 3.5), t(3.1, 4.7)], |from, to| {
            assert_eq!((from, to), (0.6, -0.9));
            0.3
        })
        .unwrap();
        assert!((c.bound.unwrap() - 0.55).abs() < 1e-12, "{c:?}");
        assert_eq!(c.throws, 4);
        assert!((c.period - 4.2 / 3.0).abs() < 1e-12);
        assert!((c.period_median - 1.2).abs() < 1e-12);
        assert!((c.throw + c.braking + c.to_next_start - c.period).abs() < 1e-12);
        assert!((c.waiting_for_part - 1.0 / 3.0).abs() < 1e-12, "{c:?}");
        assert!(Cycle::of(&[t(0.0, 0.5)], |_, _| 0.3).is_none());
        // Without the arm's angles there is no bound.
        let blind = Timing {
            start_theta: None,
            ..t(0.3, 1.7)
        };
        assert_eq!(Cycle::of(&[t(0.0, 0.5), blind], |_, _| 0.3).unwrap().bound, None);
    }

    use super::*;

    #[test]
    fn errors_wrap_orientation_and_use_mm() {
        let e = ZError::between(
            &[0.003, 0.404, (179f64).to_radians(), 0.02],
            &[0.0, 0.4, (-179f64).to_radians(), 0.0],
        );
        assert!((e.pos_mm - 5.0).abs() < 1e-9);
        assert!((e.phi_deg - 2.0).abs() < 1e-9);
        assert!((e.vy_mps - 0.02).abs() < 1e-12);
        assert_eq!(wrap_deg(540.0), -180.0);
    }

    #[test]
    fn record_carries_goal_in_degrees_and_all_errors() {
        let goal = [0.0, 0.4, 150f64.to_radians(), 0.0];
        let r = ThrowRecord::new(
            1,
            goal,
            None,
            Some([0.001, 0.4, goal[2], 0.0]),
            Some([0.0, 0.4, goal[2], 0.0]),
        );
        assert!((r.goal[2] - 150.0).abs() < 1e-9);
        assert!((r.measured_error.unwrap().pos_mm - 1.0).abs() < 1e-9);
        assert_eq!(r.true_error.unwrap().pos_mm, 0.0);
        assert!((r.fit_error.unwrap().pos_mm - 1.0).abs() < 1e-9);
    }

    #[test]
    fn the_planned_release_reads_and_writes_as_an_object() {
        let u = FlightParams {
            theta: 0.36,
            theta_dot: 9.3,
            radius: 0.28,
            flight_time: 0.3,
        };
        let r = ThrowRecord::new(2, [0.0, 0.4, 1.0, 0.0], Some(u), None, None);
        let line = serde_json::to_string(&r).unwrap();
        assert!(
            line.contains(r#""planned_release":{"theta":0.36,"theta_dot":9.3,"radius":0.28,"flight_time":0.3}"#),
            "{line}"
        );
        assert!(!line.contains("virtual_goal"), "{line}");
        let back: ThrowRecord = serde_json::from_str(&line).unwrap();
        assert_eq!(back, r);
        assert_eq!(back.place(), "dropped");
        let none = ThrowRecord::new(3, [0.0; 4], None, None, None);
        let back: ThrowRecord = serde_json::from_str(&serde_json::to_string(&none).unwrap()).unwrap();
        assert_eq!(back.planned_release, None);
        assert_eq!(back.place(), "rejected (no plan)");
    }

    #[test]
    fn planner_percentiles() {
        let p = PlannerMs::of(&[3.0, 1.0, 2.0, f64::NAN]);
        assert_eq!((p.p50, p.max), (2.0, 3.0));
    }

    #[test]
    fn the_loop_figures_add_up_every_stats_file() {
        use throwcell_telemetry::stats::{ProcessStats, StatsFile};
        let tmp = tempfile::tempdir().unwrap();
        let run = RunDir::new(tmp.path());
        run.create().unwrap();
        let now = std::time::Instant::now();
        let servo = |ticks| ProcessStats {
            servo: Some(ServoFigures {
                ticks,
                stale_stops: 1,
                throws: 2,
            }),
            ..Default::default()
        };
        StatsFile::new(run.stats("servo", 1)).write(now, &servo(100)).unwrap();
        StatsFile::new(run.stats("servo", 2)).write(now, &servo(50)).unwrap();
        let mut sim = SimFigures {
            ticks: 160,
            deadline_misses: 10,
            parts: 3,
            ..Default::default()
        };
        sim.period_us.record(std::time::Duration::from_micros(1000));
        let stats = ProcessStats {
            sim: Some(sim),
            ..Default::default()
        };
        StatsFile::new(run.stats("sim", 1)).write(now, &stats).unwrap();
        std::fs::write(run.stats("vision", 1), "{").unwrap();
        let f = LoopFigures::of(&run);
        assert_eq!(
            f.servo,
            ServoFigures {
                ticks: 150,
                stale_stops: 2,
                throws: 4
            }
        );
        assert_eq!((f.sim.ticks, f.sim.deadline_misses, f.sim.parts), (160, 10, 3));
        assert_eq!((f.files, f.unreadable.len()), (3, 1));
        let s = SimLoop::of(&f.sim);
        assert_eq!(s.period_us.map(|t| t.max), Some(1000.0));
        assert_eq!(s.work_us, None);
    }
}
