//! The simulated cell's loop.

use std::time::{Duration, Instant};
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmState, CameraMarkers, CellLanding, CellStatus, ConveyorPart, Header, ProcessState,
    ThrowStarted, MAX_MARKERS,
};
use throwcell_bus::{Bus, BusError, Publisher, Topic, WaitStrategy};
use throwcell_plant::{Plant, PlantParams};

pub struct Options {
    pub realtime: bool,
    pub parts: u64,
    /// Where the arm rests at start, rad.
    pub home: f64,
    pub wait: WaitStrategy,
}

/// Ticks between offers of recent samples to late subscribers.
const CONNECT_EVERY: u64 = 64;

/// A part that has not been thrown for this long (cell time) is taken off the line, s.
const UNTHROWN: f64 = 5.0;

/// The part on its way.
struct Current {
    id: u64,
    fed_at: f64,
    loaded: bool,
    goal_time: Option<f64>,
    camera_open: bool,
}

pub fn run(cell_name: &str, params: PlantParams, o: Options) -> Result<(), String> {
    let mut plant = Plant::new(&params).map_err(|e| e.to_string())?;
    plant.reset(o.home).map_err(|e| e.to_string())?;
    serve(cell_name, &mut plant, &o).map_err(|e| e.to_string())
}

fn ns(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn serve(cell_name: &str, plant: &mut Plant, o: &Options) -> Result<(), BusError> {
    let bus = Bus::open(cell_name, "sim")?;
    let states = bus.publisher::<ArmState>()?;
    let frames = bus.publisher::<CameraMarkers>()?;
    let parts = bus.publisher::<ConveyorPart>()?;
    let landings = bus.publisher::<CellLanding>()?;
    let status = bus.publisher::<CellStatus>()?;
    let commands = bus.subscriber::<ArmCommand>(o.wait)?;
    let loads = bus.subscriber::<ArmLoad>(o.wait)?;
    let starts = bus.subscriber::<ThrowStarted>(o.wait)?;
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "sim", ProcessState::Ready) {
        status.send(&s)?;
    }
    tracing::info!(
        cell = cell_name,
        realtime = o.realtime,
        parts = o.parts,
        "simulator ready"
    );
    let (mut tick, mut misses, mut fed, mut frame_no, mut tau) = (0u64, 0u64, 0u64, 0u64, 0.0);
    let mut current: Option<Current> = None;
    let period = Duration::from_millis(1);
    let mut next_tick = Instant::now();
    loop {
        if bus.stop_requested() {
            break;
        }
        let now = plant.time();
        // The conveyor brings the next part when the last one is done.
        if current.is_none() && fed < o.parts {
            fed += 1;
            parts.send(&ConveyorPart {
                header: Header::new(fed, ns(now), fed),
                part_id: fed,
                kind: 0,
                _pad: 0,
            })?;
            tracing::info!(part = fed, "part arrived");
            current = Some(Current {
                id: fed,
                fed_at: now,
                loaded: false,
                goal_time: None,
                camera_open: false,
            });
        }
        tick += 1;
        let reading = plant.arm();
        let state = ArmState {
            header: Header::new(tick, ns(now), current.as_ref().map_or(0, |c| c.id)),
            tick,
            theta: reading.theta,
            theta_dot: reading.theta_dot,
            tau_applied: reading.tau_applied,
        };
        states.send(&state)?;
        if tick % CONNECT_EVERY == 0 {
            // Peers that started after a rare sample get it now (lossless topics keep history).
            parts.update_connections()?;
            landings.update_connections()?;
        }
        let resend = || states.send(&state).map(|_| ());
        match wait_command(&commands, tick, o, next_tick + period, &bus, &resend)? {
            Some(t) => tau = t,
            None if o.realtime => misses += 1,
            None => break, // stop requested while waiting
        }
        while let Some(load) = loads.try_recv()? {
            load_part(plant, &mut current, &load);
        }
        while let Some(s) = starts.try_recv()? {
            if let Some(c) = current.as_mut().filter(|c| c.id == s.part_id) {
                c.goal_time = Some(s.goal_ns as f64 * 1e-9);
            }
        }
        plant.step(tau);
        if let Some(c) = current.as_mut() {
            frame_no += 1;
            camera(plant, c, &frames, frame_no)?;
            if finished(plant, c, &landings)? {
                plant.remove_part();
                current = None;
            }
        }
        if o.realtime {
            next_tick += period;
            let wait = next_tick.saturating_duration_since(Instant::now());
            std::thread::sleep(wait);
        }
    }
    tracing::info!(
        event = "sim_stats",
        ticks = tick,
        deadline_misses = misses,
        parts = fed,
        "simulator stopped"
    );
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "sim", ProcessState::Stopping) {
        let _ = status.send(&s);
    }
    Ok(())
}

/// The servo's command for `tick`: waited for in lock-step, until `deadline` in real time. In
/// lock-step the state is sent again every 100 ms, so that a servo that connected after it
/// was sent still gets it.
fn wait_command(
    commands: &throwcell_bus::Subscriber<ArmCommand>,
    tick: u64,
    o: &Options,
    deadline: Instant,
    bus: &Bus,
    resend: &dyn Fn() -> Result<(), BusError>,
) -> Result<Option<f64>, BusError> {
    let mut warned = Instant::now();
    loop {
        let timeout = if o.realtime {
            deadline.saturating_duration_since(Instant::now())
        } else {
            Duration::from_millis(100)
        };
        match commands.recv_timeout(timeout) {
            Ok(Some(c)) if c.tick == tick => {
                if let Err(e) = c.validate() {
                    tracing::warn!(tick, error = %e, "bad arm/command: torque 0");
                    return Ok(Some(0.0));
                }
                return Ok(Some(c.tau));
            }
            Ok(Some(_)) => continue, // an answer to an earlier tick
            Ok(None) if o.realtime => return Ok(None),
            Ok(None) => {
                if bus.stop_requested() {
                    return Ok(None);
                }
                resend()?;
                if warned.elapsed() > Duration::from_secs(2) {
                    tracing::warn!(tick, "waiting for the servo's arm/command");
                    warned = Instant::now();
                }
            }
            Err(BusError::StopRequested) => return Ok(None),
            Err(e) => return Err(e),
        }
    }
}

fn load_part(plant: &mut Plant, current: &mut Option<Current>, load: &ArmLoad) {
    let Some(c) = current.as_mut().filter(|c| c.id == load.part_id && !c.loaded) else {
        tracing::warn!(part = load.part_id, "arm/load for a part that is not waiting");
        return;
    };
    let theta = plant.arm().theta;
    match plant.load_part(load.radius, theta) {
        Ok(()) => {
            c.loaded = true;
            tracing::info!(part = c.id, radius = load.radius, theta, "part on the arm");
        }
        Err(e) => tracing::warn!(part = c.id, error = %e, "cannot load the part"),
    }
}

fn camera(plant: &Plant, c: &mut Current, frames: &Publisher<CameraMarkers>, frame: u64) -> Result<(), BusError> {
    let Some(f) = plant.camera() else {
        if c.camera_open {
            // The flight is over: one empty frame tells the camera fit.
            c.camera_open = false;
            frames.send(&CameraMarkers {
                header: Header::new(frame, ns(plant.time()), c.id),
                frame,
                ..Default::default()
            })?;
        }
        return Ok(());
    };
    c.camera_open = true;
    let mut out = CameraMarkers {
        header: Header::new(frame, ns(f.time), c.id),
        frame,
        ..Default::default()
    };
    let n = f.markers.len().min(MAX_MARKERS);
    out.markers[..n].copy_from_slice(&f.markers[..n]);
    out.count = n as u32;
    frames.send(&out)?;
    Ok(())
}

/// Reports a landed part (or one never thrown) and says whether its run is over.
fn finished(plant: &Plant, c: &Current, landings: &Publisher<CellLanding>) -> Result<bool, BusError> {
    let now = plant.time();
    if !c.loaded {
        if now - c.fed_at > UNTHROWN {
            tracing::warn!(part = c.id, "part never loaded: taken off the line");
            landings.send(&CellLanding {
                header: Header::new(c.id, ns(now), c.id),
                part_id: c.id,
                ..CellLanding::default()
            })?;
            return Ok(true);
        }
        return Ok(false);
    }
    let Some(landing) = plant.landing() else {
        return Ok(false);
    };
    let truth = c.goal_time.and_then(|t| plant.true_state_at_time(t)).map(|s| s.z());
    let out = CellLanding {
        header: Header::new(c.id, ns(now), c.id),
        part_id: c.id,
        caught: u32::from(landing.nest().is_some()),
        nest: landing.nest().unwrap_or(0) as u32,
        thrown: 1,
        truth_known: u32::from(truth.is_some()),
        z_true: truth.unwrap_or([0.0; 4]),
        rest_pose: [landing.pose.x, landing.pose.y, landing.pose.phi],
    };
    landings.send(&out)?;
    tracing::info!(
        part = c.id,
        caught = landing.nest().is_some(),
        site = ?landing.site,
        x = landing.pose.x,
        y = landing.pose.y,
        "part landed"
    );
    Ok(true)
}
