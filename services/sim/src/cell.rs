//! The simulated cell on the bus: each tick publish `arm/state`, take the servo's command, step
//! the [`SimCell`] and publish what it did. In lock-step [`Lockstep`] holds the cell clock
//! while a decision is made; in real time a 1 kHz wall clock paces the loop.

use std::time::{Duration, Instant};
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmState, CameraMarkers, CellLanding, ConveyorPart, ConveyorRoute, PalletSwapped,
    ProcessState, ThrowStarted,
};
use throwcell_bus::{Bus, BusError, Publisher, Subscriber, WaitStrategy};
use throwcell_simcell::clock::LoopClock;
use throwcell_simcell::{Hold, Inputs, Output, Resumed, SimCell};
use throwcell_telemetry::stats::StatsFile;

use crate::lockstep::{self, Lockstep};

/// How the simulator runs.
pub struct Options {
    pub realtime: bool,
    pub parts: u64,
    pub wait: WaitStrategy,
    /// Lock-step waits for the run's recorder too.
    pub recorder: bool,
    /// A sort that goes on from its journal.
    pub resumed: Option<Resumed>,
    /// Where the loop's figures go (`--stats`).
    pub stats: Option<StatsFile>,
}

/// Ticks between offers of recent samples to late subscribers.
const CONNECT_EVERY: u64 = 64;

/// The loop's period.
const PERIOD: Duration = Duration::from_millis(1);

/// The simulator's end of the bus.
struct Wire {
    bus: Bus,
    states: Publisher<ArmState>,
    frames: Publisher<CameraMarkers>,
    parts: Publisher<ConveyorPart>,
    landings: Publisher<CellLanding>,
    swapped: Publisher<PalletSwapped>,
    commands: Subscriber<ArmCommand>,
    loads: Subscriber<ArmLoad>,
    starts: Subscriber<ThrowStarted>,
    routes: Subscriber<ConveyorRoute>,
    /// In lock-step, the readers the cell clock waits for.
    lockstep: Option<Lockstep>,
}

/// The real-time loop's clock and figures.
struct Pace {
    realtime: bool,
    /// The start of the current tick's slot.
    next_tick: Instant,
    /// The servo has answered once: the clock runs.
    answered: bool,
    clock: LoopClock,
    stats: Option<StatsFile>,
}

/// What a tick received, kept from tick to tick.
#[derive(Default)]
struct Received {
    loads: Vec<ArmLoad>,
    starts: Vec<ThrowStarted>,
    out: Vec<Output>,
}

pub fn serve(cell_name: &str, sim: &mut SimCell, o: Options) -> Result<(), BusError> {
    let bus = Bus::open(cell_name, "sim")?;
    let mut w = Wire {
        states: bus.publisher()?,
        frames: bus.publisher()?,
        parts: bus.publisher()?,
        landings: bus.publisher()?,
        swapped: bus.publisher()?,
        commands: bus.subscriber(o.wait)?,
        loads: bus.subscriber(o.wait)?,
        starts: bus.subscriber(o.wait)?,
        routes: bus.subscriber(o.wait)?,
        lockstep: match o.realtime {
            true => None,
            false => Some(Lockstep::new(&bus, o.wait, o.recorder)?),
        },
        bus,
    };
    w.bus.announce(ProcessState::Ready)?;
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
    let mut got = Received::default();
    if let Some(r) = &o.resumed {
        sim.resume(r, &mut got.out);
        w.carry_out(sim, &mut got.out)?;
    }
    // In real time the clock starts with the servo's first answer, as a drive's cyclic exchange
    // starts once its controller is up: until then the first state is sent again and waited on.
    let mut pace = Pace {
        realtime: o.realtime,
        next_tick: Instant::now(),
        answered: false,
        clock: LoopClock::new(PERIOD),
        stats: o.stats,
    };
    while !w.bus.stop_requested() && w.tick(sim, &mut pace, &mut got)? {}
    pace.stopped(sim);
    let _ = w.bus.announce(ProcessState::Stopping);
    Ok(())
}

impl Wire {
    /// One tick of the cell; false when the loop ends (a stop, or in lock-step every part done).
    fn tick(&mut self, sim: &mut SimCell, pace: &mut Pace, got: &mut Received) -> Result<bool, BusError> {
        if self.lockstep.is_some() && sim.finished() {
            // Lock-step: every part is done and the arm rests, so the cell clock stops here.
            tracing::info!(
                tick = sim.ticks(),
                "every part done, the arm at rest: the cell clock stops"
            );
            while !self.bus.stop_requested() {
                std::thread::sleep(Duration::from_millis(10));
            }
            return Ok(false);
        }
        sim.open(&mut got.out);
        if !self.carry_out(sim, &mut got.out)? {
            return Ok(false);
        }
        while let Some(r) = self.routes.try_recv()? {
            sim.route(&r, &mut got.out);
            self.carry_out(sim, &mut got.out)?;
        }
        let state = sim.state();
        if let Some(l) = self.lockstep.as_mut() {
            if !l.before_tick(&self.bus, state.header.time_ns)? {
                return Ok(false);
            }
        }
        pace.clock
            .started(Instant::now(), pace.realtime.then_some(pace.next_tick));
        self.states.send(&state)?;
        if state.tick.is_multiple_of(CONNECT_EVERY) {
            // Peers that started after a rare sample get it now (lossless topics keep history).
            self.parts.update_connections()?;
            self.landings.update_connections()?;
            self.swapped.update_connections()?;
        }
        let Some(command) = self.command(&state, pace)? else {
            return Ok(false);
        };
        let work = Instant::now();
        got.loads.clear();
        while let Some(load) = self.loads.try_recv()? {
            got.loads.push(load);
        }
        got.starts.clear();
        while let Some(s) = self.starts.try_recv()? {
            got.starts.push(s);
        }
        let input = Inputs {
            command: command.as_ref(),
            loads: &got.loads,
            starts: &got.starts,
        };
        sim.step(&input, &mut got.out);
        if !self.carry_out(sim, &mut got.out)? {
            return Ok(false);
        }
        pace.tick_done(work, sim);
        Ok(true)
    }

    /// The servo's command for `state`'s tick: `Some(None)` if it missed its deadline (real
    /// time), `None` if a stop was requested meanwhile.
    fn command(&self, state: &ArmState, pace: &mut Pace) -> Result<Option<Option<ArmCommand>>, BusError> {
        // The servo has a period from the state it answers, however late the tick began.
        let deadline = Instant::now() + PERIOD;
        if pace.realtime {
            (pace.clock).due(state.tick, throwcell_process::monotonic_ns() + PERIOD.as_nanos() as u64);
        }
        let patient = !pace.realtime || !pace.answered;
        match self.wait_command(state, patient, deadline, &mut pace.clock)? {
            Some(c) => {
                if pace.realtime && !pace.answered {
                    pace.answered = true;
                    pace.next_tick = Instant::now();
                    pace.clock.restart(pace.next_tick);
                }
                Ok(Some(Some(c)))
            }
            // A tick cut short by the stop is not a miss.
            None if pace.realtime && !self.bus.stop_requested() => {
                pace.clock.missed(state.tick);
                Ok(Some(None))
            }
            None => Ok(None),
        }
    }

    /// The servo's command for `state`'s tick: waited for if `patient` (lock-step, and the first
    /// tick in real time), else until `deadline`. A patient wait sends the state again every
    /// 100 ms, so that a servo that connected after it was sent still gets it.
    fn wait_command(
        &self,
        state: &ArmState,
        patient: bool,
        deadline: Instant,
        clock: &mut LoopClock,
    ) -> Result<Option<ArmCommand>, BusError> {
        let mut warned = Instant::now();
        loop {
            let timeout = match patient {
                true => Duration::from_millis(100),
                false => deadline.saturating_duration_since(Instant::now()),
            };
            match self.commands.recv_timeout(timeout) {
                Ok(Some(c)) if c.tick == state.tick => return Ok(Some(c)),
                Ok(Some(c)) => {
                    // An answer to an earlier tick: late if that tick went without one, by when
                    // the servo sent it (or, unstamped, by now).
                    let sent = match c.sent_mono_ns {
                        0 => throwcell_process::monotonic_ns(),
                        t => t,
                    };
                    clock.answered_late(c.tick, sent);
                }
                Ok(None) if !patient => return Ok(None),
                Ok(None) => {
                    if self.bus.stop_requested() {
                        return Ok(None);
                    }
                    self.states.send(state)?;
                    if warned.elapsed() > Duration::from_secs(2) {
                        tracing::warn!(tick = state.tick, "waiting for the servo's arm/command");
                        warned = Instant::now();
                    }
                }
                Err(BusError::StopRequested) => return Ok(None),
                Err(e) => return Err(e),
            }
        }
    }

    /// Publishes what the cell did, in order, holding the cell clock first where it says (in
    /// lock-step); false when a stop was requested during a hold.
    fn carry_out(&mut self, sim: &mut SimCell, out: &mut Vec<Output>) -> Result<bool, BusError> {
        for o in out.drain(..) {
            match o {
                Output::Hold(h) => {
                    if !self.held(sim, h)? {
                        return Ok(false);
                    }
                }
                Output::Part(p) => _ = self.parts.send(&p)?,
                Output::Swapped(s) => _ = self.swapped.send(&s)?,
                Output::Landing(l) => _ = self.landings.send(&l)?,
                Output::Frame(f) => {
                    self.frames.send(&f.markers)?;
                    if let Some(l) = self.lockstep.as_mut() {
                        l.frame_sent(f.markers.frame, f.part, f.markers.header.time_ns, f.ends);
                    }
                }
            }
        }
        Ok(true)
    }

    /// Holds the cell clock for `hold`, in lock-step; false when a stop was requested.
    fn held(&mut self, sim: &mut SimCell, hold: Hold) -> Result<bool, BusError> {
        let Some(l) = self.lockstep.as_mut() else {
            return Ok(true);
        };
        match hold {
            Hold::Outcome => l.before_part(&self.bus),
            Hold::Frame => l.before_frame(&self.bus),
            Hold::Route(part) => self.hold_for_route(sim, part),
        }
    }

    /// Holds the clock until the scheduler routes part `part`, and carries the route out. A
    /// scheduler restarted meanwhile is handed the part (and the ones before it) every 10 ms.
    fn hold_for_route(&mut self, sim: &mut SimCell, part: u64) -> Result<bool, BusError> {
        let what = || format!("the scheduler's conveyor/route of part {part}");
        let mut out = Vec::new();
        lockstep::hold(&self.bus, &what, || {
            let Some(r) = self.routes.recv_timeout(Duration::from_millis(10))? else {
                self.parts.update_connections()?;
                return Ok(false);
            };
            sim.route_held(&r, &mut out);
            for o in out.drain(..) {
                if let Output::Landing(l) = o {
                    self.landings.send(&l)?;
                }
            }
            Ok(r.part_id == part)
        })
    }
}

impl Pace {
    /// The tick's work is done: its figures kept (and written, at most once a second, in the
    /// slack of the tick's slot), and in real time the loop waits for the next tick's slot.
    fn tick_done(&mut self, work: Instant, sim: &SimCell) {
        if self.realtime {
            self.clock.worked(work.elapsed());
        }
        if let Some(file) = self.stats.as_mut() {
            self.clock.counted(sim.stepped(), sim.watchdog_stops(), sim.brought());
            if let Err(e) = file.maybe_write(Instant::now(), self.clock.stats()) {
                tracing::warn!(error = %e, "cannot write the loop's figures: no more are written");
                self.stats = None;
            }
        }
        if self.realtime {
            self.next_tick += PERIOD;
            std::thread::sleep(self.next_tick.saturating_duration_since(Instant::now()));
        }
    }

    /// The loop stopped: its figures logged and written.
    fn stopped(&mut self, sim: &SimCell) {
        self.clock.counted(sim.stepped(), sim.watchdog_stops(), sim.brought());
        let f = self.clock.stats().sim.clone().unwrap_or_default();
        let (p, w) = (f.period_us.times(), f.work_us.times());
        tracing::info!(
            event = "sim_stats",
            ticks = f.ticks,
            deadline_misses = f.deadline_misses,
            overruns = f.overruns,
            period_us_min = p.map(|p| p.min),
            period_us_mean = p.map(|p| p.mean),
            period_us_max = p.map(|p| p.max),
            period_us_p99 = p.map(|p| p.p99),
            period_us_p999 = p.map(|p| p.p999),
            max_late_us = f.max_late_us,
            work_us_min = w.map(|w| w.min),
            work_us_mean = w.map(|w| w.mean),
            work_us_p99 = w.map(|w| w.p99),
            work_us_p999 = w.map(|w| w.p999),
            work_us_max = w.map(|w| w.max),
            watchdog_stops = f.watchdog_stops,
            parts = f.parts,
            "simulator stopped"
        );
        if let Some(file) = self.stats.as_mut() {
            if let Err(e) = file.write(Instant::now(), self.clock.stopped()) {
                tracing::warn!(error = %e, "cannot write the loop's figures");
            }
        }
    }
}
