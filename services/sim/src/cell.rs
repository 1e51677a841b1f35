//! The simulated cell's loop: each tick publish `arm/state`, take the servo's command, step the
//! plant, send the camera's frame; feed parts and carry out the scheduler's routes. In lock-step
//! [`Lockstep`] holds the cell clock while a decision is made.

use std::time::{Duration, Instant};
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmMode, ArmState, CameraMarkers, CellLanding, CellStatus, ConveyorPart, ConveyorRoute,
    Header, PalletSwapped, ProcessState, Route, ThrowStarted, MAX_MARKERS,
};
use throwcell_bus::{Bus, BusError, Publisher, Subscriber, WaitStrategy};

use crate::clock::LoopStats;
use crate::lockstep::{self, Lockstep};
use throwcell_plant::{MarkerFrame, Plant, PlantParams, Presentation};

pub struct Options {
    pub realtime: bool,
    pub parts: u64,
    /// Where the arm rests at start, rad.
    pub home: f64,
    pub wait: WaitStrategy,
    /// Lock-step waits for the run's recorder too.
    pub recorder: bool,
    /// The plant's flat index of each nest id a route may aim at (the sort scenario's).
    pub nests: std::collections::BTreeMap<u32, usize>,
    /// The sort scenario's pallets in the plant's order: each one's id and its nests' ids.
    pub pallets: Vec<(u32, Vec<u32>)>,
    /// The kind (index into `kinds`) each nest id wants.
    pub nest_kinds: std::collections::BTreeMap<u32, u32>,
    /// How long replacing a full pallet by an empty one takes, s of cell time.
    pub swap_time: f64,
    /// The kinds the conveyor brings (indices into `kinds`), each part's drawn at random.
    pub mix: Vec<u32>,
    /// The conveyor brings `mix` in its order, over and over, instead.
    pub in_order: bool,
    /// When parts come onto the conveyor.
    pub arrivals: throwcell_config::Arrivals,
    /// Parts come lying each way their kind's presentations say, drawn at random; otherwise
    /// as their outline is given.
    pub presentations: bool,
    /// The plant's kinds of part, by kind index, each lying each way it may come (by
    /// presentation index, at least one).
    pub kinds: Vec<Vec<PartKind>>,
    /// Seed of the conveyor's stream.
    pub seed: u64,
    /// The conveyor brings the next part as soon as the last one left the arm, so that it is
    /// planned while the last one flies (the sort scenario); otherwise once the last one landed.
    pub feed_in_flight: bool,
    /// A sort that goes on from its journal.
    pub resumed: Option<crate::resume::Resumed>,
    /// Where this incarnation keeps its loop figures (`--stats`).
    pub stats: Option<throwcell_telemetry::stats::StatsFile>,
}

/// One kind of part as the plant simulates it, with the markers the camera sees on it.
#[derive(Debug, Clone)]
pub struct PartKind {
    pub part: throwcell_plant::PartParams,
    pub markers: Vec<[f64; 2]>,
    /// The angle from the arm's u axis to the kind's as it lies so, rad.
    pub turn: f64,
}

/// The pallet feeder: once every nest of a pallet has had its part thrown at it (or was given
/// up by the scheduler, see `conveyor/route`) and no part is on its way to it, the pallet is
/// full and is replaced by an empty one `swap_time` later, while the cell goes on with the
/// other pallets. The conveyor brings the next part when some nest of its kind has not been
/// thrown at, or when no pallet being replaced has one: otherwise the part waits for the
/// replacement, and that wait counts in the cycle.
#[derive(Default)]
struct Feeder {
    /// Nest ids thrown at (or given up by the scheduler) since their pallet was last replaced.
    thrown_at: std::collections::BTreeSet<u32>,
    /// Nest ids a part left the arm for and has not landed in yet.
    flying_to: std::collections::BTreeSet<u32>,
    /// Full pallets (plant index, id) and the cell time their replacement is done, s.
    swaps: Vec<(usize, u32, f64)>,
    /// Parts that left the arm before their route named a nest.
    unrouted: std::collections::BTreeSet<u64>,
}

impl Feeder {
    /// A part left the arm for nest `nest` (plant index): the nest is taken.
    fn aimed(&mut self, nest: usize, o: &Options) {
        if let Some((&id, _)) = o.nests.iter().find(|(_, &i)| i == nest) {
            self.thrown_at.insert(id);
            self.flying_to.insert(id);
        }
    }

    /// The scheduler gave nest `id` up (no throw reaches it) at `now`: its pallet is full
    /// without it, and is replaced now if no part is on its way to it.
    fn given_up(&mut self, id: u32, now: f64, o: &Options) {
        self.thrown_at.insert(id);
        self.replace_if_full(id, now, o);
    }

    /// The part aimed at nest `nest` (plant index) is done at `now`: its pallet is replaced once
    /// every nest of it was thrown at.
    fn landed(&mut self, nest: usize, now: f64, o: &Options) {
        let Some((&id, _)) = o.nests.iter().find(|(_, &i)| i == nest) else {
            return;
        };
        self.flying_to.remove(&id);
        self.replace_if_full(id, now, o);
    }

    /// Starts replacing the pallet of nest `id` if every nest of it was thrown at or given up
    /// and no part is on its way to one.
    fn replace_if_full(&mut self, id: u32, now: f64, o: &Options) {
        let full = o.pallets.iter().enumerate().find(|(_, (_, nests))| {
            nests.contains(&id)
                && nests.iter().all(|n| self.thrown_at.contains(n))
                && !nests.iter().any(|n| self.flying_to.contains(n))
        });
        if let Some((index, (pallet, _))) = full.filter(|(i, _)| !self.swaps.iter().any(|s| s.0 == *i)) {
            tracing::info!(pallet, swap_s = o.swap_time, "pallet full: replacing it");
            self.swaps.push((index, *pallet, now + o.swap_time));
        }
    }

    /// Whether the conveyor may bring a part of kind `kind`: a nest of its kind is free, or no
    /// pallet with one is full (being replaced, or about to be once the part flying to it lands).
    fn may_feed(&self, kind: u32, o: &Options) -> bool {
        let wants = |n: &u32| o.nest_kinds.get(n) == Some(&kind);
        let free = o.nests.keys().any(|n| wants(n) && !self.thrown_at.contains(n));
        let coming = o
            .pallets
            .iter()
            .any(|(_, nests)| nests.iter().any(wants) && nests.iter().all(|n| self.thrown_at.contains(n)));
        free || !coming
    }

    /// Replaces the pallets whose swap is due and tells the cell.
    fn swap_due(
        &mut self,
        plant: &mut Plant,
        tick: u64,
        o: &Options,
        swapped: &Publisher<PalletSwapped>,
    ) -> Result<(), BusError> {
        let now = plant.time();
        while let Some(k) = self.swaps.iter().position(|&(_, _, due)| now >= due) {
            let (index, pallet, _) = self.swaps.remove(k);
            if let Err(e) = plant.swap_pallet(index) {
                tracing::error!(pallet, error = %e, "cannot replace the pallet");
            }
            if let Some((_, nests)) = o.pallets.get(index) {
                nests.iter().for_each(|n| {
                    self.thrown_at.remove(n);
                });
            }
            swapped.send(&PalletSwapped {
                header: Header::new(tick, ns(now), 0),
                pallet_id: pallet,
                _pad: 0,
            })?;
            tracing::info!(
                event = "pallet_swapped",
                pallet,
                "an empty pallet stands in the full one's place"
            );
        }
        Ok(())
    }
}

/// Ticks between offers of recent samples to late subscribers.
const CONNECT_EVERY: u64 = 64;

/// How long after it left the arm a part flies on in a plant of its own, s: clear of the arm.
const HANDOVER: f64 = 0.02;

/// A part routed to be thrown that has not been loaded for this long (cell time) is taken off
/// the line, s. Before its route it waits: the scheduler decides every part.
const UNTHROWN: f64 = 5.0;

/// The part on its way.
struct Current {
    id: u64,
    kind: u32,
    /// How it lies: an index into its kind's presentations, and the angle from the arm's u
    /// axis to the kind's then, rad.
    presentation: u32,
    turn: f64,
    /// When the scheduler routed it to be thrown, s.
    routed_at: Option<f64>,
    loaded: bool,
    goal_time: Option<f64>,
    camera_open: bool,
    /// Frames with markers sent during its flight.
    frames: u32,
    /// The nest it is thrown at (the plant's flat index), when its route named one.
    target: Option<usize>,
}

/// The subscriptions the simulator reads.
struct Inputs {
    commands: Subscriber<ArmCommand>,
    loads: Subscriber<ArmLoad>,
    starts: Subscriber<ThrowStarted>,
    routes: Subscriber<ConveyorRoute>,
}

pub fn run(cell_name: &str, params: PlantParams, o: Options) -> Result<(), String> {
    let mut plant = Plant::new(&params).map_err(|e| e.to_string())?;
    plant.reset(o.home).map_err(|e| e.to_string())?;
    let mut o = o;
    let mut stats = o.stats.take();
    serve(cell_name, &mut plant, &o, &mut stats).map_err(|e| e.to_string())
}

fn ns(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn serve(
    cell_name: &str,
    plant: &mut Plant,
    o: &Options,
    stats: &mut Option<throwcell_telemetry::stats::StatsFile>,
) -> Result<(), BusError> {
    let bus = Bus::open(cell_name, "sim")?;
    let states = bus.publisher::<ArmState>()?;
    let mut frames = Camera {
        frames: bus.publisher()?,
    };
    let parts = bus.publisher::<ConveyorPart>()?;
    let landings = bus.publisher::<CellLanding>()?;
    let swapped = bus.publisher::<PalletSwapped>()?;
    let mut feeder = Feeder::default();
    let conveyor = match o.in_order {
        true => throwcell_plant::Conveyor::in_order(o.mix.clone()),
        false => throwcell_plant::Conveyor::new(o.mix.clone(), o.seed),
    };
    // The stream of arrival times has a seed of its own, so that it leaves the kinds' alone.
    let mut conveyor = match o.arrivals {
        throwcell_config::Arrivals::OnDemand => conveyor,
        throwcell_config::Arrivals::Every(t) => conveyor.every(t),
        throwcell_config::Arrivals::Poisson(t) => conveyor.poisson(t, o.seed.wrapping_add(1)),
    };
    // The kind of the next part on the conveyor.
    let mut next_kind = conveyor.next_kind();
    let status = bus.publisher::<CellStatus>()?;
    let inputs = Inputs {
        commands: bus.subscriber(o.wait)?,
        loads: bus.subscriber(o.wait)?,
        starts: bus.subscriber(o.wait)?,
        routes: bus.subscriber(o.wait)?,
    };
    let mut lockstep = match o.realtime {
        true => None,
        false => Some(Lockstep::new(&bus, o.wait, o.recorder)?),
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
    if o.realtime {
        // The cell's clock, as a drive's would, runs ahead of planning and fitting.
        throwcell_process::realtime_thread("sim", 80);
    }
    let (mut tick, mut misses, mut fed, mut frame_no, mut tau) = (0u64, 0u64, 0u64, 0u64, 0.0);
    // How many ways a part of `kind` may lie on the conveyor.
    let ways_of = |kind: u32| match o.presentations {
        true => o.kinds.get(kind as usize).map_or(1, Vec::len),
        false => 1,
    };
    if let Some(r) = &o.resumed {
        // The conveyor goes on with the part after the last one brought, as it would have.
        for _ in 0..r.arrived {
            let kind = std::mem::replace(&mut next_kind, conveyor.next_kind());
            conveyor.next_presentation(ways_of(kind));
            conveyor.take(0.0);
        }
        fed = r.arrived;
        feeder.thrown_at = r.taken.clone();
        // A pallet that was full when the cell stopped is replaced now.
        for &nest in &r.taken {
            feeder.replace_if_full(nest, 0.0, o);
        }
        for &part in &r.under_way {
            tracing::warn!(
                part,
                "resumed: the part under way when the cell stopped is taken off the line"
            );
            off_the_line(part, 0.0, &landings)?;
        }
        tracing::info!(
            parts = r.arrived,
            nests_taken = r.taken.len(),
            "resumed from the journal"
        );
    }
    // The part from its arrival until it leaves the arm, and the part in flight.
    let mut current: Option<Current> = None;
    let mut flying: Option<Current> = None;
    // Parts that left the arm, each flying on in a plant of its own until it comes to rest.
    let mut settling: Vec<(Current, Plant)> = Vec::new();
    let mut arm_at_rest = false;
    let period = Duration::from_millis(1);
    let mut next_tick = Instant::now();
    let mut clock = LoopStats::new(period);
    // In real time the clock starts with the servo's first answer, as a drive's cyclic exchange
    // starts once its controller is up: until then the first state is sent again and waited on.
    let mut answered = false;
    loop {
        if bus.stop_requested() {
            break;
        }
        let now = plant.time();
        if lockstep.is_some()
            && fed == o.parts
            && current.is_none()
            && flying.is_none()
            && settling.is_empty()
            && arm_at_rest
        {
            // Lock-step: every part is done and the arm rests, so the cell clock stops here.
            tracing::info!(tick, "every part done, the arm at rest: the cell clock stops");
            while !bus.stop_requested() {
                std::thread::sleep(Duration::from_millis(10));
            }
            break;
        }
        feeder.swap_due(plant, tick, o, &swapped)?;
        // The conveyor brings the next part when the last one is done (or, feeding in flight,
        // has left the arm) and a nest is free.
        let line_free = current.is_none() && (o.feed_in_flight || (flying.is_none() && settling.is_empty()));
        if line_free && fed < o.parts && feeder.may_feed(next_kind, o) && conveyor.has_part(now) {
            if !held(&mut lockstep, |l| l.before_part(&bus))? {
                break;
            }
            fed += 1;
            let kind = std::mem::replace(&mut next_kind, conveyor.next_kind());
            // Outside the sort and the assembly, whose scheduler reads how a part lies, every
            // part lies as its outline is given.
            let presentation = conveyor.next_presentation(ways_of(kind));
            let on_conveyor = conveyor.take(now).unwrap_or(now);
            parts.send(&ConveyorPart {
                header: Header::new(fed, ns(now), fed),
                part_id: fed,
                kind,
                presentation,
                on_conveyor_ns: ns(on_conveyor),
            })?;
            let waiting = conveyor.waiting(now);
            tracing::info!(part = fed, kind, presentation, on_conveyor, waiting, "part arrived");
            let turn = o
                .kinds
                .get(kind as usize)
                .and_then(|k| k.get(presentation as usize))
                .map_or(0.0, |k| k.turn);
            current = Some(Current {
                id: fed,
                kind,
                presentation,
                turn,
                routed_at: None,
                loaded: false,
                goal_time: None,
                camera_open: false,
                frames: 0,
                target: None,
            });
            if lockstep.is_some()
                && !hold_for_route(
                    &bus,
                    &parts,
                    &inputs.routes,
                    fed,
                    plant,
                    &mut current,
                    &landings,
                    &mut feeder,
                    o,
                )?
            {
                break;
            }
        }
        while let Some(r) = inputs.routes.try_recv()? {
            if let Some(late) = route(&r, plant, &mut current, &landings, &mut feeder, o)? {
                let in_air = flying.iter_mut().chain(settling.iter_mut().map(|(c, _)| c));
                late_route(&late, in_air, &mut feeder, plant.time(), o);
            }
        }
        tick += 1;
        if !held(&mut lockstep, |l| l.before_tick(&bus, ns(now)))? {
            break;
        }
        clock.started(Instant::now(), o.realtime.then_some(next_tick));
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
            swapped.update_connections()?;
        }
        let resend = || states.send(&state).map(|_| ());
        // The servo has a period from the state it answers, however late the tick began.
        let deadline = Instant::now() + period;
        if o.realtime {
            clock.due(tick, throwcell_process::monotonic_ns() + period.as_nanos() as u64);
        }
        let patient = !o.realtime || !answered;
        let commanded = match wait_command(&inputs.commands, tick, patient, deadline, &bus, &resend, &mut clock)? {
            Some(c) => {
                tau = c.tau;
                arm_at_rest = c.mode() == Some(ArmMode::Hold);
                if o.realtime && !answered {
                    answered = true;
                    next_tick = Instant::now();
                    clock.restart(next_tick);
                }
                true
            }
            // A tick cut short by the stop is not a miss.
            None if o.realtime && !bus.stop_requested() => {
                misses += 1;
                clock.missed(tick);
                false
            }
            None => break, // stop requested while waiting
        };
        let work = Instant::now();
        while let Some(load) = inputs.loads.try_recv()? {
            if let Some(f) = flying.take() {
                // Loaded within `HANDOVER` of the last release: that part goes on on its own.
                match plant.take_flight() {
                    Some(own) => settling.push((f, own)),
                    None => land(plant, &f, &landings, &mut feeder, o)?,
                }
            }
            load_part(plant, &mut current, &load, o);
        }
        while let Some(s) = inputs.starts.try_recv()? {
            if let Some(c) = current.as_mut().filter(|c| c.id == s.part_id) {
                c.goal_time = Some(s.goal_ns as f64 * 1e-9);
            }
        }
        if commanded {
            plant.step(tau);
        } else {
            // The drive holds the last command; without any for its watchdog's time it stops.
            let stops = plant.watchdog_stops();
            plant.step_uncommanded();
            if plant.watchdog_stops() > stops {
                tracing::warn!(tick, "no arm/command: the drive's watchdog brakes the arm to rest");
            }
        }
        for (_, own) in &mut settling {
            own.step(0.0);
        }
        if current.as_ref().is_some_and(|c| c.loaded) && plant.released_at().is_some() {
            // The part left the arm: its nest is taken, and the line is free for the next.
            flying = current.take();
            match flying.as_ref().map(|f| (f.id, f.target)) {
                Some((_, Some(nest))) => feeder.aimed(nest, o),
                Some((id, None)) if !o.nests.is_empty() => {
                    feeder.unrouted.insert(id);
                }
                _ => {}
            }
        }
        let filming = settling.iter_mut().map(|(c, own)| (c, &*own));
        let filming = filming.chain(flying.as_mut().or(current.as_mut()).map(|c| (c, &*plant)));
        let mut stopped = false;
        for (c, seen_by) in filming {
            frame_no += 1;
            let seen = seen_by.camera();
            if seen.is_some() && !held(&mut lockstep, |l| l.before_frame(&bus))? {
                stopped = true;
                break;
            }
            let ends = seen.is_none() && c.camera_open;
            if let Some(sent_ns) = frames.frame(seen, seen_by.time(), c, frame_no)? {
                if let Some(l) = lockstep.as_mut() {
                    l.frame_sent(frame_no, c.id, sent_ns, ends);
                }
            }
        }
        if stopped {
            break;
        }
        while let Some(k) = settling.iter().position(|(_, own)| own.landing().is_some()) {
            let (f, own) = settling.remove(k);
            report_landing(&own, &f, &landings, &mut feeder, o)?;
            plant.absorb(&own);
        }
        // A part `HANDOVER` after it left the arm flies on in a plant of its own, so that the
        // next part may be loaded whenever it comes (at a tick that does not change the flight).
        let handed_over = plant.released_at().is_some_and(|t| plant.time() - t >= HANDOVER - 1e-9);
        if flying.is_some() && handed_over {
            if let Some(own) = plant.take_flight() {
                if let Some(f) = flying.take() {
                    settling.push((f, own));
                }
            }
        }
        if let Some(f) = flying.take() {
            if plant.landing().is_some() {
                land(plant, &f, &landings, &mut feeder, o)?;
            } else {
                flying = Some(f);
            }
        }
        if let Some(c) = current.as_ref().filter(|c| !c.loaded) {
            if finished(plant, c, &landings)? {
                current = None;
            }
        }
        if o.realtime {
            clock.worked(work.elapsed());
            next_tick += period;
        }
        // The parts this incarnation brought (a resumed run's first half counted its own).
        let brought = fed - o.resumed.as_ref().map_or(0, |r| r.arrived);
        let figures = || clock.figures(tick, misses, plant.watchdog_stops(), brought);
        write_stats(stats, false, figures);
        if o.realtime {
            std::thread::sleep(next_tick.saturating_duration_since(Instant::now()));
        }
    }
    let brought = fed - o.resumed.as_ref().map_or(0, |r| r.arrived);
    write_stats(stats, true, || {
        clock.figures(tick, misses, plant.watchdog_stops(), brought)
    });
    let (p, w) = (clock.period(), clock.work());
    tracing::info!(
        event = "sim_stats",
        ticks = tick,
        deadline_misses = misses,
        overruns = clock.overruns(),
        period_us_min = p.map(|p| p.min),
        period_us_mean = p.map(|p| p.mean),
        period_us_max = p.map(|p| p.max),
        period_us_p99 = p.map(|p| p.p99),
        period_us_p999 = p.map(|p| p.p999),
        max_late_us = clock.max_late_us(),
        work_us_min = w.map(|w| w.min),
        work_us_mean = w.map(|w| w.mean),
        work_us_p99 = w.map(|w| w.p99),
        work_us_p999 = w.map(|w| w.p999),
        work_us_max = w.map(|w| w.max),
        watchdog_stops = plant.watchdog_stops(),
        parts = fed,
        "simulator stopped"
    );
    if let Some(s) = CellStatus::new(Header::new(0, 0, 0), "sim", ProcessState::Stopping) {
        let _ = status.send(&s);
    }
    Ok(())
}

/// Rewrites the stats file with `figures`: when a second has passed since it was last written,
/// and when `stopped`.
fn write_stats(
    stats: &mut Option<throwcell_telemetry::stats::StatsFile>,
    stopped: bool,
    figures: impl FnOnce() -> throwcell_telemetry::stats::SimFigures,
) {
    let now = Instant::now();
    let Some(file) = stats.as_mut().filter(|f| stopped || f.due(now)) else {
        return;
    };
    let s = throwcell_telemetry::stats::ProcessStats {
        stopped,
        sim: Some(figures()),
        servo: None,
    };
    if let Err(e) = file.write(now, &s) {
        tracing::warn!(error = %e, "cannot write the stats file: it is not written again");
        *stats = None;
    }
}

/// The servo's command for `tick`: waited for if `patient` (lock-step, and the first tick in
/// real time), else until `deadline`. A patient wait sends the state again every 100 ms, so
/// that a servo that connected after it was sent still gets it.
fn wait_command(
    commands: &throwcell_bus::Subscriber<ArmCommand>,
    tick: u64,
    patient: bool,
    deadline: Instant,
    bus: &Bus,
    resend: &dyn Fn() -> Result<(), BusError>,
    clock: &mut LoopStats,
) -> Result<Option<ArmCommand>, BusError> {
    let mut warned = Instant::now();
    loop {
        let timeout = match patient {
            true => Duration::from_millis(100),
            false => deadline.saturating_duration_since(Instant::now()),
        };
        match commands.recv_timeout(timeout) {
            Ok(Some(c)) if c.tick == tick => return Ok(Some(c)),
            Ok(Some(c)) => {
                // An answer to an earlier tick: late if that tick went without one, by when the
                // servo sent it (or, unstamped, by now).
                let sent = match c.sent_mono_ns {
                    0 => throwcell_process::monotonic_ns(),
                    t => t,
                };
                clock.answered_late(c.tick, sent);
                continue;
            }
            Ok(None) if !patient => return Ok(None),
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

fn load_part(plant: &mut Plant, current: &mut Option<Current>, load: &ArmLoad, o: &Options) {
    let Some(c) = current.as_mut().filter(|c| c.id == load.part_id && !c.loaded) else {
        tracing::warn!(part = load.part_id, "arm/load for a part that is not waiting");
        return;
    };
    let theta = plant.arm().theta;
    let Some(kind) = o
        .kinds
        .get(c.kind as usize)
        .and_then(|k| k.get(c.presentation as usize))
    else {
        tracing::warn!(
            part = c.id,
            kind = c.kind,
            presentation = c.presentation,
            "cannot load a part of a kind (or lying a way) the plant does not have"
        );
        return;
    };
    if let Err(e) = plant.set_camera_markers(&kind.markers) {
        tracing::warn!(part = c.id, error = %e, "the camera cannot see this kind's markers");
    }
    match plant.load_part_as(&kind.part, Presentation::Upright, load.radius, theta, c.target) {
        Ok(()) => {
            c.loaded = true;
            tracing::info!(part = c.id, radius = load.radius, theta, "part on the arm");
        }
        Err(e) => tracing::warn!(part = c.id, error = %e, "cannot load the part"),
    }
}

/// The camera's output: `camera/markers`.
struct Camera {
    frames: Publisher<CameraMarkers>,
}

impl Camera {
    /// Sends the camera's frame of this tick (`frame`, counted over every tick with a part) at
    /// cell time `now` (s), if any: the part's markers `seen`, or the empty frame that ends a
    /// flight. Its cell time, ns.
    fn frame(
        &mut self,
        seen: Option<MarkerFrame>,
        now: f64,
        c: &mut Current,
        frame: u64,
    ) -> Result<Option<u64>, BusError> {
        let Some(f) = seen else {
            if !c.camera_open {
                return Ok(None);
            }
            // The flight is over: one empty frame tells the camera fit.
            c.camera_open = false;
            return self.send(CameraMarkers {
                header: Header::new(0, ns(now), c.id),
                frame,
                ..Default::default()
            });
        };
        c.camera_open = true;
        c.frames += 1;
        let mut out = CameraMarkers {
            header: Header::new(0, ns(f.time), c.id),
            frame,
            ..Default::default()
        };
        let n = f.markers.len().min(MAX_MARKERS);
        out.markers[..n].copy_from_slice(&f.markers[..n]);
        out.count = n as u32;
        self.send(out)
    }

    fn send(&mut self, out: CameraMarkers) -> Result<Option<u64>, BusError> {
        self.frames.send(&out)?;
        Ok(Some(out.header.time_ns))
    }
}

/// Reports a landed part (or one never thrown) and says whether its run is over.
fn finished(plant: &Plant, c: &Current, landings: &Publisher<CellLanding>) -> Result<bool, BusError> {
    let now = plant.time();
    if !c.loaded {
        if c.routed_at.is_some_and(|routed| now - routed > UNTHROWN) {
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
        // The kind's own frame, as its nests want it: the body's turned by the presentation.
        rest_pose: [landing.pose.x, landing.pose.y, landing.pose.phi + c.turn],
        frames_published: c.frames,
        clearance_known: u32::from(landing.clearance.is_some()),
        min_clearance: landing.clearance.unwrap_or(0.0),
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

/// Reports the landing of the part that flew in `plant` (the cell's, or the flight's own),
/// and tells the feeder.
fn report_landing(
    plant: &Plant,
    f: &Current,
    landings: &Publisher<CellLanding>,
    feeder: &mut Feeder,
    o: &Options,
) -> Result<(), BusError> {
    finished(plant, f, landings)?;
    if let Some(nest) = f.target {
        feeder.landed(nest, plant.time(), o);
    }
    Ok(())
}

/// Reports the landing of the part that flew in the cell's plant and takes it out of the cell.
fn land(
    plant: &mut Plant,
    f: &Current,
    landings: &Publisher<CellLanding>,
    feeder: &mut Feeder,
    o: &Options,
) -> Result<(), BusError> {
    report_landing(plant, f, landings, feeder, o)?;
    plant.remove_part();
    Ok(())
}

/// Runs a lock-step hold, if the clock is lock-step; false when a stop was requested.
fn held(
    lockstep: &mut Option<Lockstep>,
    hold: impl FnOnce(&mut Lockstep) -> Result<bool, BusError>,
) -> Result<bool, BusError> {
    lockstep.as_mut().map_or(Ok(true), hold)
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

/// A route to be thrown that came after its part left the arm (in real time the servo throws
/// once the plan is in, and the route may come later): the nest it names was thrown at, and
/// a part still in the air is aimed at it. Any other route for a part not waiting is passed
/// over.
fn late_route<'a>(
    r: &ConveyorRoute,
    mut in_air: impl Iterator<Item = &'a mut Current>,
    feeder: &mut Feeder,
    now: f64,
    o: &Options,
) {
    let nest = r.nest().filter(|_| r.route() == Some(Route::Throw));
    let known = nest.and_then(|id| Some((id, *o.nests.get(&id)?)));
    let Some((id, index)) = known.filter(|_| feeder.unrouted.remove(&r.part_id)) else {
        tracing::warn!(part = r.part_id, "conveyor/route for a part that is not waiting");
        return;
    };
    match in_air.find(|c| c.id == r.part_id) {
        Some(c) if c.target.is_none() => {
            c.target = Some(index);
            feeder.aimed(index, o);
        }
        Some(_) => {}
        None => feeder.given_up(id, now, o),
    }
    tracing::info!(
        part = r.part_id,
        nest = id,
        "conveyor/route after the part left the arm"
    );
}

/// Carries out the scheduler's route for a part: a part not to be thrown leaves the line. A
/// route for a part that is not waiting is handed back.
fn route(
    r: &ConveyorRoute,
    plant: &mut Plant,
    current: &mut Option<Current>,
    landings: &Publisher<CellLanding>,
    feeder: &mut Feeder,
    o: &Options,
) -> Result<Option<ConveyorRoute>, BusError> {
    // In real time the servo may have loaded the part already: its route still names its nest.
    let Some(c) = current.as_mut().filter(|c| c.id == r.part_id) else {
        return Ok(Some(*r));
    };
    if c.loaded && r.route() != Some(Route::Throw) {
        tracing::warn!(
            part = c.id,
            code = r.route,
            "conveyor/route off the line for a part already on the arm: ignored"
        );
        return Ok(None);
    }
    match r.route() {
        Some(Route::Throw) => {
            c.routed_at = Some(plant.time());
            c.target = r.nest().and_then(|id| o.nests.get(&id).copied());
            if let (Some(id), None) = (r.nest(), c.target) {
                tracing::warn!(
                    part = c.id,
                    nest = id,
                    "conveyor/route aims at a nest the cell does not have"
                );
            }
        }
        Some(way @ (Route::Recirculate | Route::Reject)) => {
            tracing::info!(part = c.id, route = ?way, "part leaves the line unthrown");
            if let Some(id) = r.nest().filter(|id| o.nests.contains_key(id)) {
                tracing::info!(part = c.id, nest = id, "the scheduler gave the nest up");
                feeder.given_up(id, plant.time(), o);
            }
            off_the_line(c.id, plant.time(), landings)?;
            *current = None;
        }
        None => tracing::warn!(part = r.part_id, code = r.route, "unknown conveyor/route code: ignored"),
    }
    Ok(None)
}

/// Lock-step: holds the clock until the scheduler routes part `part`, and carries the route out.
/// A scheduler restarted meanwhile is handed the part (and the ones before it) every 10 ms.
#[allow(clippy::too_many_arguments)]
fn hold_for_route(
    bus: &Bus,
    parts: &Publisher<ConveyorPart>,
    routes: &Subscriber<ConveyorRoute>,
    part: u64,
    plant: &mut Plant,
    current: &mut Option<Current>,
    landings: &Publisher<CellLanding>,
    feeder: &mut Feeder,
    o: &Options,
) -> Result<bool, BusError> {
    let what = || format!("the scheduler's conveyor/route of part {part}");
    lockstep::hold(bus, &what, || {
        let Some(r) = routes.recv_timeout(Duration::from_millis(10))? else {
            parts.update_connections()?;
            return Ok(false);
        };
        if route(&r, plant, current, landings, feeder, o)?.is_some() {
            tracing::warn!(part = r.part_id, "conveyor/route for a part that is not waiting");
        }
        Ok(r.part_id == part)
    })
}
