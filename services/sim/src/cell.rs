//! The simulated cell's loop.
//!
//! In lock-step the simulator owns the cell clock and holds it while a decision it knows of is
//! being made, so that no decision depends on how fast a process computes:
//! - from a part's arrival on `conveyor/part` until the scheduler's `conveyor/route` for it
//!   (which follows the part's plan);
//! - before each camera frame, until vision has acknowledged all but [`FRAMES_AHEAD`] of the
//!   frames sent (`camera/ack`), so none is overwritten unread;
//! - before the next part arrives, until vision's `throw/outcome` of the last flight the camera
//!   saw;
//! - with a recorder, before each tick, until the recorder is at most [`TICKS_AHEAD`] ticks
//!   behind (`record/ack`), so the recording misses no sample.
//!
//! In real time none of this waits: the clock is the wall's, and a slow process misses samples
//! of the newest-wins topics (arm state, camera frames) as a real cell's would.

use std::collections::VecDeque;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmMode, ArmState, CameraMarkers, CellLanding, CellStatus, ConveyorPart, ConveyorRoute,
    FrameAck, Header, ProcessState, RecordAck, Route, ThrowOutcome, ThrowStarted, MAX_MARKERS,
};
use throwcell_bus::{Bus, BusError, Publisher, Subscriber, Topic, WaitStrategy};
use throwcell_plant::{Plant, PlantParams};

pub struct Options {
    pub realtime: bool,
    pub parts: u64,
    /// Where the arm rests at start, rad.
    pub home: f64,
    pub wait: WaitStrategy,
    /// Lock-step waits for the run's recorder too.
    pub recorder: bool,
}

/// Ticks between offers of recent samples to late subscribers.
const CONNECT_EVERY: u64 = 64;

/// A part that has not been thrown for this long (cell time) is taken off the line, s.
const UNTHROWN: f64 = 5.0;

/// Camera frames the simulator sends in lock-step before vision has acknowledged them; fewer
/// than the buffer of `camera/markers` subscribers.
const FRAMES_AHEAD: usize = 4;
const _: () = assert!(FRAMES_AHEAD < CameraMarkers::DELIVERY.buffer());

/// Ticks the simulator steps in lock-step ahead of the recorder's `record/ack`; each tick sends
/// at most one sample of each fast topic, so none of the recorder's buffers fills.
const TICKS_AHEAD: u64 = 4;
const _: () = assert!((TICKS_AHEAD as usize) + 2 < ArmState::DELIVERY.buffer());

/// The part on its way.
struct Current {
    id: u64,
    fed_at: f64,
    loaded: bool,
    goal_time: Option<f64>,
    camera_open: bool,
    /// Frames with markers sent during its flight.
    frames: u32,
}

/// The subscriptions the simulator reads.
struct Inputs {
    commands: Subscriber<ArmCommand>,
    loads: Subscriber<ArmLoad>,
    starts: Subscriber<ThrowStarted>,
    routes: Subscriber<ConveyorRoute>,
    /// Lock-step only: vision's progress and outcomes, which the simulator waits for.
    lockstep: Option<(Subscriber<FrameAck>, Subscriber<ThrowOutcome>)>,
    /// Lock-step with a recorder: its progress.
    recorder: Option<Subscriber<RecordAck>>,
}

/// What the simulator waits for in lock-step.
struct Pending {
    /// Frames sent and not yet acknowledged by vision.
    unacked: VecDeque<u64>,
    /// The part whose flight the camera saw and whose outcome vision has not sent yet.
    outcome_of: Option<u64>,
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
    let inputs = Inputs {
        commands: bus.subscriber(o.wait)?,
        loads: bus.subscriber(o.wait)?,
        starts: bus.subscriber(o.wait)?,
        routes: bus.subscriber(o.wait)?,
        lockstep: match o.realtime {
            true => None,
            false => Some((bus.subscriber(o.wait)?, bus.subscriber(o.wait)?)),
        },
        recorder: match !o.realtime && o.recorder {
            true => Some(bus.subscriber(o.wait)?),
            false => None,
        },
    };
    let mut recorded_tick = 0u64;
    let mut pending = Pending {
        unacked: VecDeque::new(),
        outcome_of: None,
    };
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
    let mut arm_at_rest = false;
    let period = Duration::from_millis(1);
    let mut next_tick = Instant::now();
    loop {
        if bus.stop_requested() {
            break;
        }
        let now = plant.time();
        if !o.realtime && fed == o.parts && current.is_none() && arm_at_rest {
            // Lock-step: every part is done and the arm rests, so the cell clock stops here.
            tracing::info!(tick, "every part done, the arm at rest: the cell clock stops");
            while !bus.stop_requested() {
                std::thread::sleep(Duration::from_millis(10));
            }
            break;
        }
        // The conveyor brings the next part when the last one is done.
        if current.is_none() && fed < o.parts {
            let held = match &inputs.lockstep {
                Some((_, outcomes)) => hold_for_outcome(&bus, outcomes, &mut pending)?,
                None => true,
            };
            if !held {
                break;
            }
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
                frames: 0,
            });
            if !o.realtime && !hold_for_route(&bus, &inputs.routes, fed, plant, &mut current, &landings)? {
                break;
            }
        }
        while let Some(r) = inputs.routes.try_recv()? {
            route(&r, plant, &mut current, &landings)?;
        }
        tick += 1;
        if let Some(acks) = &inputs.recorder {
            if !hold_for_recorder(&bus, acks, tick, &mut recorded_tick)? {
                break;
            }
        }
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
        match wait_command(&inputs.commands, tick, o, next_tick + period, &bus, &resend)? {
            Some(c) => {
                tau = c.tau;
                arm_at_rest = c.mode() == Some(ArmMode::Hold);
            }
            None if o.realtime => misses += 1,
            None => break, // stop requested while waiting
        }
        while let Some(load) = inputs.loads.try_recv()? {
            load_part(plant, &mut current, &load);
        }
        while let Some(s) = inputs.starts.try_recv()? {
            if let Some(c) = current.as_mut().filter(|c| c.id == s.part_id) {
                c.goal_time = Some(s.goal_ns as f64 * 1e-9);
            }
        }
        plant.step(tau);
        if let Some(c) = current.as_mut() {
            frame_no += 1;
            let held = match &inputs.lockstep {
                Some((acks, _)) if plant.camera().is_some() => hold_for_acks(&bus, acks, &mut pending)?,
                _ => true,
            };
            if !held {
                break;
            }
            if camera(plant, c, &frames, frame_no)? && inputs.lockstep.is_some() {
                pending.unacked.push_back(frame_no);
                pending.outcome_of = Some(c.id);
            }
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
) -> Result<Option<ArmCommand>, BusError> {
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
                    return Ok(Some(ArmCommand { tau: 0.0, ..c }));
                }
                return Ok(Some(c));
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

/// Sends the camera's frame of this tick, if any; true when it saw the part.
fn camera(plant: &Plant, c: &mut Current, frames: &Publisher<CameraMarkers>, frame: u64) -> Result<bool, BusError> {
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
        return Ok(false);
    };
    c.camera_open = true;
    c.frames += 1;
    let mut out = CameraMarkers {
        header: Header::new(frame, ns(f.time), c.id),
        frame,
        ..Default::default()
    };
    let n = f.markers.len().min(MAX_MARKERS);
    out.markers[..n].copy_from_slice(&f.markers[..n]);
    out.count = n as u32;
    frames.send(&out)?;
    Ok(true)
}

/// Reports a landed part (or one never thrown) and says whether its run is over.
fn finished(plant: &Plant, c: &Current, landings: &Publisher<CellLanding>) -> Result<bool, BusError> {
    let now = plant.time();
    if !c.loaded {
        if now - c.fed_at > UNTHROWN {
            tracing::warn!(part = c.id, "part never loaded: taken off the line");
            off_the_line(c.id, now, landings)?;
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
        frames_published: c.frames,
        _pad: 0,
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

/// Reports a part that leaves the cell unthrown.
fn off_the_line(part: u64, now: f64, landings: &Publisher<CellLanding>) -> Result<(), BusError> {
    landings.send(&CellLanding {
        header: Header::new(part, ns(now), part),
        part_id: part,
        ..CellLanding::default()
    })?;
    Ok(())
}

/// Carries out the scheduler's route for a part: a part not to be thrown leaves the line.
fn route(
    r: &ConveyorRoute,
    plant: &mut Plant,
    current: &mut Option<Current>,
    landings: &Publisher<CellLanding>,
) -> Result<(), BusError> {
    let Some(c) = current.as_ref().filter(|c| c.id == r.part_id && !c.loaded) else {
        tracing::warn!(part = r.part_id, "conveyor/route for a part that is not waiting");
        return Ok(());
    };
    match r.route() {
        Some(Route::Throw) => {}
        Some(way @ (Route::Recirculate | Route::Reject)) => {
            tracing::info!(part = c.id, route = ?way, "part leaves the line unthrown");
            off_the_line(c.id, plant.time(), landings)?;
            *current = None;
        }
        None => tracing::warn!(part = r.part_id, code = r.route, "unknown conveyor/route code: ignored"),
    }
    Ok(())
}

/// Polls `poll` until it says done or a stop is requested (then false), warning every 2 s of
/// wall time that the cell clock is held for `what`. The wall clock only paces the warning.
fn hold(
    bus: &Bus,
    what: &dyn Fn() -> String,
    mut poll: impl FnMut() -> Result<bool, BusError>,
) -> Result<bool, BusError> {
    let mut warned = Instant::now();
    loop {
        match poll() {
            Ok(true) => return Ok(true),
            Ok(false) => {}
            Err(BusError::StopRequested) => return Ok(false),
            Err(e) => return Err(e),
        }
        if bus.stop_requested() {
            return Ok(false);
        }
        if warned.elapsed() > Duration::from_secs(2) {
            tracing::warn!(waiting_for = %what(), "lock-step: the cell clock is held");
            warned = Instant::now();
        }
    }
}

/// Lock-step: holds the clock until the scheduler routes part `part`, and carries the route out.
fn hold_for_route(
    bus: &Bus,
    routes: &Subscriber<ConveyorRoute>,
    part: u64,
    plant: &mut Plant,
    current: &mut Option<Current>,
    landings: &Publisher<CellLanding>,
) -> Result<bool, BusError> {
    let what = || format!("the scheduler's conveyor/route of part {part}");
    hold(bus, &what, || {
        let Some(r) = routes.recv_timeout(Duration::from_millis(10))? else {
            return Ok(false);
        };
        route(&r, plant, current, landings)?;
        Ok(r.part_id == part)
    })
}

/// Lock-step: holds the clock until vision is fewer than [`FRAMES_AHEAD`] frames behind.
fn hold_for_acks(bus: &Bus, acks: &Subscriber<FrameAck>, pending: &mut Pending) -> Result<bool, BusError> {
    let what = || "vision's camera/ack".to_string();
    let unacked = &mut pending.unacked;
    hold(bus, &what, || {
        while let Some(a) = acks.try_recv()? {
            unacked.retain(|&f| f > a.frame);
        }
        if unacked.len() < FRAMES_AHEAD {
            return Ok(true);
        }
        if let Some(a) = acks.recv_timeout(Duration::from_millis(10))? {
            unacked.retain(|&f| f > a.frame);
        }
        Ok(unacked.len() < FRAMES_AHEAD)
    })
}

/// Lock-step: holds the clock until the recorder has read up to [`TICKS_AHEAD`] ticks before
/// `tick`; `recorded` is the newest tick it acknowledged.
fn hold_for_recorder(bus: &Bus, acks: &Subscriber<RecordAck>, tick: u64, recorded: &mut u64) -> Result<bool, BusError> {
    let what = || format!("the recorder's record/ack of tick {}", tick.saturating_sub(TICKS_AHEAD));
    hold(bus, &what, || {
        while let Some(a) = acks.try_recv()? {
            *recorded = (*recorded).max(a.tick);
        }
        if *recorded + TICKS_AHEAD >= tick {
            return Ok(true);
        }
        if let Some(a) = acks.recv_timeout(Duration::from_millis(10))? {
            *recorded = (*recorded).max(a.tick);
        }
        Ok(*recorded + TICKS_AHEAD >= tick)
    })
}

/// Lock-step: holds the clock until vision's outcome of the last flight the camera saw.
fn hold_for_outcome(bus: &Bus, outcomes: &Subscriber<ThrowOutcome>, pending: &mut Pending) -> Result<bool, BusError> {
    let Some(part) = pending.outcome_of else {
        return Ok(true);
    };
    let what = || format!("vision's throw/outcome of part {part}");
    let done = hold(bus, &what, || {
        Ok(outcomes
            .recv_timeout(Duration::from_millis(10))?
            .is_some_and(|o| o.header.throw_id == part))
    })?;
    pending.outcome_of = None;
    pending.unacked.clear();
    Ok(done)
}
