//! The simulated cell's per-tick work, phase by phase, without the bus or the other processes.
//!
//! `cargo bench -p throwcell --bench plant_rt` sorts the parts of `ops/cell.toml`'s sort
//! scenario through [`SimCell`] in-process: the conveyor brings the parts of seed 1, each is
//! routed as the scheduler routed it and thrown with the plan the planner made for it in a
//! recorded lock-step run (`benches/data/sort_plans.json`), the arm driven by the servo's own
//! control loop ([`Sequencer`]) tick by tick. Every [`SimCell::step`] (the cell's plant and the
//! plants of the parts that left the arm) is timed and put in the phase of its tick:
//!
//! - `arm`: the cell's plant has no part in the air and takes its ordinary steps;
//! - `release`: the cell's plant takes the fine steps of a part leaving the arm;
//! - `flight`: the cell's part is in the air (the 20 ms before its handover);
//! - `settling k`: `k` parts go on in plants of their own (the cell's plant as `arm`);
//! - `+ landing`: one of those touched down and is not at rest yet.
//!
//! It prints p50 / p99 / p999 / max µs per phase and over all ticks, the p999 and max of the
//! physics steps a tick took (the cell's plant's and the settling plants', a measure of the
//! work that the machine's load does not move) and their sum, and a digest of every
//! landing and the arm's final state (equal digests: equal runs), and writes
//! `target/bench/plant_rt.json` (the figures, the digests and the first run's landings: part,
//! nest, caught, the true z at the goal time and the rest pose).
//!
//! `-- --extract RUN_DIR` rewrites the plans file from a run recorded with
//! `ops/launch --scenario sort --parts 30 --seed 1 --record`. `-- --parts N` sorts only the
//! first N parts; `-- --repeat N` sorts them N times (the figures pool the runs). With
//! `PLANT_RT_TRACE=1` in the environment every tick in the release's finer steps is printed
//! (its physics steps and its work) to stderr.

use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use throwcell_bus::topics::{ArmCommand, ArmLoad, ArmMode, ConveyorRoute, Header, PlanTrajectory, ThrowStarted};
use throwcell_config::CellConfig;
use throwcell_control::{Event, Mode, Sequencer, SequencerSettings, ThrowPlan, ThrowReference};
use throwcell_rundir::recording::Recording;
use throwcell_simcell::{Hold, Inputs, Output, Scenario, Setup, SimCell};

const SEED: u64 = 1;
const PARTS: u64 = 30;
/// Ticks after which a sort that did not finish is cut off (10 min of cell time).
const MAX_TICKS: u64 = 600_000;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn plans_file() -> PathBuf {
    root().join("benches/data/sort_plans.json")
}

/// What the recorded run decided for each part: its route and its plan.
struct Decisions {
    routes: BTreeMap<u64, ConveyorRoute>,
    plans: BTreeMap<u64, ThrowPlan>,
}

/// Writes the routes and throw plans of the recording in `run` to the plans file.
fn extract(run: &Path) {
    let rec = Recording::read(&run.join("recording.mcap")).expect("a readable recording.mcap");
    let routes: Vec<Value> = (rec.samples::<ConveyorRoute>().expect("conveyor/route samples"))
        .into_iter()
        .map(|(_, r)| json!({"part": r.part_id, "route": r.route, "nest": r.nest}))
        .collect();
    let plans: Vec<Value> = (rec.samples::<PlanTrajectory>().expect("plan/trajectory samples"))
        .into_iter()
        .filter(|(_, p)| p.intent == 0 && p.status == 0)
        .filter_map(|(_, p)| {
            let control = p.control_points()?.to_vec();
            Some(json!({
                "part": p.part_id, "kind": p.kind, "presentation": p.presentation,
                "control": control, "dt": p.dt, "braking": p.braking_deceleration,
                "radius": p.release[2], "flight_time": p.release[3],
            }))
        })
        .collect();
    let text = serde_json::to_string_pretty(&json!({"seed": SEED, "routes": routes, "plans": plans})).expect("JSON");
    std::fs::write(plans_file(), text + "\n").expect("write the plans file");
    println!(
        "{} routes, {} plans -> {}",
        routes.len(),
        plans.len(),
        plans_file().display()
    );
}

fn decisions() -> Decisions {
    let text = std::fs::read_to_string(plans_file()).expect("benches/data/sort_plans.json");
    let v: Value = serde_json::from_str(&text).expect("JSON");
    let u = |x: &Value| x.as_u64().expect("an integer");
    let f = |x: &Value| x.as_f64().expect("a number");
    let routes = (v["routes"].as_array().expect("routes").iter())
        .map(|r| {
            let route = ConveyorRoute {
                header: Header::default(),
                part_id: u(&r["part"]),
                route: u(&r["route"]) as u32,
                nest: u(&r["nest"]) as u32,
            };
            (route.part_id, route)
        })
        .collect();
    let plans = (v["plans"].as_array().expect("plans").iter())
        .map(|p| {
            let plan = ThrowPlan {
                part: u(&p["part"]),
                reference: ThrowReference {
                    control: p["control"].as_array().expect("control").iter().map(f).collect(),
                    dt: f(&p["dt"]),
                    braking_deceleration: f(&p["braking"]),
                    radius: f(&p["radius"]),
                },
                flight_time: f(&p["flight_time"]),
            };
            (plan.part, plan)
        })
        .collect();
    Decisions { routes, plans }
}

fn arm_mode(m: Mode) -> ArmMode {
    match m {
        Mode::Holding => ArmMode::Hold,
        Mode::Tracking => ArmMode::Tracking,
        Mode::Braking => ArmMode::Braking,
        Mode::Returning => ArmMode::Returning,
        Mode::SafeStop => ArmMode::SafeStop,
    }
}

/// The phase of a tick, from what the cell holds before and after it.
fn phase(sim: &SimCell, fine: bool) -> String {
    let cell = sim.plant();
    let mut label = match (fine, cell.released_at(), cell.part_state().is_some()) {
        (true, _, _) => "release".to_string(),
        (false, Some(_), true) if cell.landing().is_none() => "flight".to_string(),
        _ => "arm".to_string(),
    };
    let settling: Vec<_> = sim.settling().collect();
    if !settling.is_empty() {
        label += &format!(" + settling {}", settling.len());
        if settling.iter().any(|p| p.touchdown_at().is_some()) {
            label += " + landing";
        }
    }
    label
}

/// The physics steps of the last tick: the cell's plant's and the settling plants'.
fn p_steps(sim: &SimCell) -> u32 {
    sim.plant().last_tick_steps() + sim.settling().map(|p| p.last_tick_steps()).sum::<u32>()
}

/// Sorts the first `parts` parts; each tick's phase and work, ns, each landing (part, nest,
/// caught, true z at the goal time, rest pose), and the run's digest.
fn sort(
    config: &CellConfig,
    d: &Decisions,
    parts: u64,
    ticks: &mut Vec<(String, u64, u32)>,
    landed: &mut Vec<Value>,
) -> u64 {
    let (params, setup) = Setup::from_config(config, Scenario::Sort, parts, Some(SEED)).expect("the sort's setup");
    let mut sim = SimCell::new(&params, setup).expect("the cell");
    let mut seq = Sequencer::new(
        config.cell().expect("the cell"),
        config.servo,
        SequencerSettings::default(),
    );
    let (mut out, mut events, mut loads, mut starts) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut digest = Digest::default();
    while !sim.finished() && sim.ticks() < MAX_TICKS {
        out.clear();
        sim.open(&mut out);
        let asked: Vec<u64> = (out.iter())
            .filter_map(|o| match o {
                Output::Hold(Hold::Route(id)) => Some(*id),
                _ => None,
            })
            .collect();
        for id in asked {
            if let Some(r) = d.routes.get(&id) {
                sim.route(r, &mut out);
                if let Some(p) = d.plans.get(&id).filter(|_| r.route == 0) {
                    seq.offer(p.clone());
                }
            }
        }
        let state = sim.state();
        let now = state.header.time_ns as f64 * 1e-9;
        let c = seq.update(now, state.theta, state.theta_dot, &mut events);
        loads.clear();
        starts.clear();
        for e in events.drain(..) {
            match e {
                Event::Load { part, radius } => loads.push(ArmLoad {
                    header: Header::new(0, state.header.time_ns, part),
                    part_id: part,
                    radius,
                }),
                Event::Started { part, goal, .. } => starts.push(ThrowStarted {
                    part_id: part,
                    goal_ns: (goal * 1e9).round() as u64,
                    ..ThrowStarted::default()
                }),
                _ => {}
            }
        }
        let command = ArmCommand {
            tick: state.tick,
            tau: c.tau,
            mode: arm_mode(c.mode).code(),
            ..ArmCommand::default()
        };
        let input = Inputs {
            command: Some(&command),
            loads: &loads,
            starts: &starts,
        };
        let t0 = Instant::now();
        sim.step(&input, &mut out);
        let took = t0.elapsed().as_nanos() as u64;
        let fine = sim.plant().last_tick_steps() > params.solver.steps_per_tick;
        if fine && std::env::var_os("PLANT_RT_TRACE").is_some() {
            let p = sim.plant();
            eprintln!(
                "tick {} steps {} took {:.0} µs released {:?}",
                sim.ticks(),
                p.last_tick_steps(),
                took as f64 * 1e-3,
                p.released_at()
            );
        }
        let steps = p_steps(&sim);
        ticks.push((phase(&sim, fine), took, steps));
        for o in &out {
            if let Output::Landing(l) = o {
                landed.push(json!({
                    "part": l.part_id, "nest": l.nest, "caught": l.caught,
                    "z_true": l.z_true, "rest_pose": l.rest_pose,
                }));
                digest.add(&[l.part_id as f64, f64::from(l.nest), f64::from(l.caught)]);
                digest.add(&l.z_true);
                digest.add(&l.rest_pose);
            }
        }
    }
    let a = sim.plant().arm();
    digest.add(&[sim.ticks() as f64, a.theta, a.theta_dot]);
    digest.0
}

/// FNV-1a over the bytes of the numbers given.
struct Digest(u64);

impl Default for Digest {
    fn default() -> Self {
        Digest(0xcbf2_9ce4_8422_2325)
    }
}

impl Digest {
    fn add(&mut self, xs: &[f64]) {
        for b in xs.iter().flat_map(|x| x.to_le_bytes()) {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// p50, p99, p999 and max of `ns`, µs (of steps passed times 1000: steps).
fn figures(ns: &mut [u64]) -> [f64; 4] {
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() as f64 * q).ceil() as usize).clamp(1, ns.len()) - 1] as f64 * 1e-3;
    [at(0.5), at(0.99), at(0.999), at(1.0)]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1));
    if let Some(run) = arg("--extract") {
        extract(Path::new(run));
        return;
    }
    let parts = arg("--parts").map_or(PARTS, |p| p.parse().expect("--parts N"));
    let repeat = arg("--repeat").map_or(1, |p| p.parse().expect("--repeat N"));
    let text = std::fs::read_to_string(root().join("ops/cell.toml")).expect("ops/cell.toml");
    let config = CellConfig::from_toml_str(&text).expect("ops/cell.toml");
    let d = decisions();
    let mut ticks = Vec::new();
    let (mut digests, mut landings) = (Vec::new(), Vec::new());
    let started = Instant::now();
    for _ in 0..repeat {
        let mut landed = Vec::new();
        let digest = sort(&config, &d, parts, &mut ticks, &mut landed);
        println!("sorted {parts} parts: {} landings, digest {digest:016x}", landed.len());
        digests.push(digest);
        landings.push(landed);
    }
    let wall = started.elapsed().as_secs_f64();
    let mut by_phase: BTreeMap<String, (Vec<u64>, Vec<u64>)> = BTreeMap::new();
    for (label, ns, steps) in &ticks {
        let entry = by_phase.entry(label.clone()).or_default();
        entry.0.push(*ns);
        entry.1.push(u64::from(*steps) * 1000);
    }
    let all = ticks.iter().map(|(_, ns, steps)| (*ns, u64::from(*steps) * 1000));
    by_phase.insert("all".into(), all.unzip());
    println!(
        "{:<32} {:>8} {:>8} {:>8} {:>8} {:>8} {:>14} {:>9}",
        "phase", "ticks", "p50 µs", "p99 µs", "p999 µs", "max µs", "steps p999/max", "steps Σ"
    );
    let mut rows = Vec::new();
    for (label, (ns, steps)) in &mut by_phase {
        let n = ns.len();
        let total = steps.iter().sum::<u64>() / 1000;
        let [p50, p99, p999, max] = figures(ns);
        let [_, _, s999, smax] = figures(steps);
        let s = format!("{s999:.0}/{smax:.0}");
        println!("{label:<32} {n:>8} {p50:>8.1} {p99:>8.1} {p999:>8.1} {max:>8.1} {s:>14} {total:>9}");
        rows.push(json!({
            "phase": label, "ticks": n, "p50_us": p50, "p99_us": p99, "p999_us": p999, "max_us": max,
            "steps_p999": s999, "steps_max": smax, "steps_total": total,
        }));
    }
    println!("{} ticks in {wall:.1} s", ticks.len());
    let dir = root().join("target/bench");
    std::fs::create_dir_all(&dir).expect("create target/bench");
    let report = json!({"parts": parts, "repeat": repeat, "digests": digests.iter().map(|d| format!("{d:016x}")).collect::<Vec<_>>(), "phases": rows, "landings": landings[0]});
    std::fs::write(
        dir.join("plant_rt.json"),
        serde_json::to_string_pretty(&report).expect("JSON"),
    )
    .expect("write target/bench/plant_rt.json");
}
