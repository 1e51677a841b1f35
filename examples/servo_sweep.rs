//! Diagnosis of the throw's continuity without the bus: plans on stdin (`throwcell-planner once
//! --json`, one per line) thrown by the servo's sequencer on the plant, tick by tick as the
//! simulator and the servo do in lock-step (built-in cell and plant, seed 1).
//!
//! `cargo run --release --example servo_sweep -- KNOB LO HI N < plans.jsonl` throws each plan N
//! times with a factor s from LO to HI: `none` leaves the plan as it is, `amp` scales its motion
//! about θ_0 (θ̇_t times s, t_t unchanged), `time` stretches it (θ̇_t / s, t_t times s, so t_t
//! moves across the ticks). One line per throw: s, planned θ̇_t, t_t, then the release time,
//! the last pushes of plate and stopper (s after the start), the spin 2 ms after release and
//! the true x, y, φ (°) at the goal time; on stderr, the wall time of the slowest tick and the
//! mean wall time of the ticks from the start of braking to the release. Environment:
//! NONEST=1 removes the pallet nest, STEPS / RSTEPS set the physics steps per tick (leaving
//! the arm: RSTEPS), EDGE the band about a stopper's edge where the finest steps are taken
//! (m, 0 for none), ESTEPS their count per tick, KP the servo's k_p, PEN, CF, DR and SUB the
//! contact's allowed penetration (m), frequency (Hz), damping ratio and the solver substeps.

use std::io::BufRead;
use throwcell_config::CellConfig;
use throwcell_control::{Event, Sequencer, SequencerSettings, ThrowPlan, ThrowReference};
use throwcell_plant::{Plant, PlantParams};

fn ns(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// The command-line argument `i` parsed, `default` without it.
fn arg<T: std::str::FromStr>(args: &[String], i: usize, what: &str, default: T) -> T
where
    T::Err: std::fmt::Display,
{
    args.get(i).map_or(default, |s| {
        s.parse()
            .unwrap_or_else(|e| panic!("{what} {s:?} is not a number: {e}"))
    })
}

/// The environment variable `name` parsed, if set.
fn env<T: std::str::FromStr>(name: &str) -> Option<T>
where
    T::Err: std::fmt::Display,
{
    std::env::var(name).ok().map(|v| {
        v.parse()
            .unwrap_or_else(|e| panic!("{name}={v:?} is not a number: {e}"))
    })
}

/// The number at `v`, which the plan's JSON has as `what`.
fn number(v: &serde_json::Value, what: &str) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("the plan's {what} is a number"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let knob = args.get(1).cloned().unwrap_or("none".into());
    let lo: f64 = arg(&args, 2, "LO", 1.0);
    let hi: f64 = arg(&args, 3, "HI", 1.0);
    let n: usize = arg(&args, 4, "N", 1);
    let steps: u32 = env("STEPS").unwrap_or(0);
    let config = CellConfig::default();
    let cell = config.cell().expect("the built-in cell is valid");
    let mut params =
        PlantParams::from_sim_table(&config.sim, &config.part.markers, Some(1)).expect("the built-in plant is valid");
    if std::env::var("NONEST").is_ok() {
        params.nests.clear();
    }
    if let Some(r) = env("RSTEPS") {
        params.solver.release_steps_per_tick = r;
    }
    if let Some(n) = env("ESTEPS") {
        params.solver.edge_steps_per_tick = n;
    }
    if let Some(b) = env("EDGE") {
        params.solver.edge_band = b;
    }
    if let Some(v) = env("PEN") {
        params.solver.allowed_penetration = v;
    }
    if let Some(v) = env("CF") {
        params.solver.contact_frequency = v;
    }
    if let Some(v) = env("DR") {
        params.solver.contact_damping_ratio = v;
    }
    if let Some(v) = env("SUB") {
        params.solver.substeps = v;
    }
    if steps > 0 {
        params.solver.steps_per_tick = steps;
    }
    let mut servo = config.servo;
    if let Some(kp) = env("KP") {
        servo.kp = kp;
    }
    for line in std::io::stdin().lock().lines() {
        let line = line.expect("stdin is readable");
        let p: serde_json::Value = serde_json::from_str(&line).expect("each line of stdin is a plan's JSON");
        let control: Vec<f64> = p["control_points"]
            .as_array()
            .expect("the plan has control_points")
            .iter()
            .map(|v| number(v, "control point"))
            .collect();
        let dt = number(&p["dt"], "dt");
        let rel = &p["release"];
        for k in 0..n {
            let s = if n > 1 {
                lo + (hi - lo) * k as f64 / (n - 1) as f64
            } else {
                lo
            };
            let (mut c, mut d) = (control.clone(), dt);
            match knob.as_str() {
                "amp" => {
                    let th0 = number(&p["theta0"], "theta0");
                    c.iter_mut().for_each(|v| *v = th0 + s * (*v - th0));
                }
                "time" => d *= s,
                _ => {}
            }
            let reference = ThrowReference {
                control: c,
                dt: d,
                braking_deceleration: number(&p["braking"]["deceleration"], "braking deceleration"),
                radius: number(&rel["radius"], "release radius"),
            };
            let (_, w_t) = reference.release_state();
            let t_t = reference.release_time();
            let plan = ThrowPlan {
                part: 1,
                reference,
                flight_time: number(&rel["flight_time"], "release flight_time"),
            };
            let row = throw(&cell, &params, &config, servo, plan, t_t);
            println!("{s:.6} {w_t:.6} {t_t:.9} {row}");
        }
    }
}

fn throw(
    cell: &throwcell_model::Cell,
    params: &PlantParams,
    config: &CellConfig,
    servo: throwcell_control::ServoSettings,
    plan: ThrowPlan,
    t_t: f64,
) -> String {
    let mut plant = Plant::new(params).expect("the plant builds from its parameters");
    plant
        .reset(config.servo.home)
        .expect("the arm starts at the servo's home");
    let mut seq = Sequencer::new(cell.clone(), servo, SequencerSettings::default());
    seq.offer(plan);
    let mut events = Vec::new();
    let (mut goal, mut start) = (None, 0.0);
    let mut slowest = std::time::Duration::ZERO;
    let (mut braking, mut braking_ticks) = (std::time::Duration::ZERO, 0u32);
    for _ in 0..6000 {
        let now = ns(plant.time()) as f64 * 1e-9;
        let r = plant.arm();
        let c = seq.update(now, r.theta, r.theta_dot, &mut events);
        for e in events.drain(..) {
            match e {
                Event::Load { radius, .. } => plant
                    .load_part(radius, plant.arm().theta)
                    .expect("the part loads onto the arm"),
                Event::Started { start: s, goal: g, .. } => {
                    goal = Some(g);
                    start = s;
                }
                _ => {}
            }
        }
        let wall = std::time::Instant::now();
        plant.step(c.tau);
        let spent = wall.elapsed();
        slowest = slowest.max(spent);
        if goal.is_some() && now >= start + t_t - 1e-9 && plant.released_at().is_none() {
            braking += spent;
            braking_ticks += 1;
        }
        if goal.is_some_and(|g| plant.time() > g + 0.01) || plant.landing().is_some() {
            break;
        }
    }
    eprintln!(
        "slowest tick {} µs; {braking_ticks} ticks from braking to release, {:.0} µs each on average",
        slowest.as_micros(),
        braking.as_secs_f64() * 1e6 / f64::from(braking_ticks.max(1)),
    );
    let g = goal.expect("the throw started within 6000 ticks");
    let rel = plant.released_at().unwrap_or(f64::NAN);
    let sep = plant.separation();
    let spin = plant
        .true_state_at_time(rel + 2e-3)
        .map_or(f64::NAN, |s| s.velocity.phi_dot);
    let st = plant.true_state_at_time(g);
    let (x, y, phi) = st.map_or((f64::NAN, f64::NAN, f64::NAN), |s| {
        (s.pose.x, s.pose.y, s.pose.phi.to_degrees())
    });
    format!(
        "rel {:.7} plate {:?} stop {:?} spin {spin:.5} goal x {x:.5} y {y:.5} phi {phi:.4}",
        rel - start,
        sep.and_then(|s| s.plate).map(|t| ((t - start) * 1e7).round() / 1e7),
        sep.and_then(|s| s.stopper).map(|t| ((t - start) * 1e7).round() / 1e7),
    )
}
