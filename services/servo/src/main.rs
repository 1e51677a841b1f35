//! `throwcell-servo`: the 1 kHz servo loop. Reads `arm/state` and answers every tick with an
//! `arm/command` (read → update → write). Plans from `plan/trajectory` go to the throw
//! sequencer of `throwcell-control`, which moves the arm to each plan's start, asks for the part
//! (`arm/load`), announces the throw (`throw/started`) and executes it; this process only
//! publishes what the sequencer decides.
//!
//! In lock-step `arm/state` is the cell's clock: nothing moves until it comes, so it is never
//! stale. In real time the servo brakes to a safe stop when it has seen no `arm/state` for
//! [`STALE_AFTER_S`] of wall time during a throw or move.
//!
//! A restarted servo takes the arm over as it finds it: moving, or away from home, it first
//! brakes it to rest (a safe stop). It takes no plan sent before it joined: the scheduler asks
//! again for the throws that had not started. A part's plan is taken once, and none of a part
//! the conveyor took off the line unthrown (`cell/landing`): the arm does not throw nothing.
//!
//! With `--stats` it keeps its figures there ([`ServoFigures`]: the ticks it answered, its
//! safe stops on stale input, the throws it finished), rewritten at most once a second and as it
//! stops.

use clap::Parser;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmMode, ArmState, CellLanding, Header, PlanIntent, PlanStatus, PlanTrajectory, ProcessState,
    ThrowStarted,
};
use throwcell_bus::{Bus, BusError, Publisher, Subscriber};
use throwcell_config::Lying;
use throwcell_control::{Command, Event, InputWatch, Mode, Sequencer, SequencerSettings, ThrowPlan, ThrowReference};
use throwcell_process::{main_of, CommonArgs};
use throwcell_telemetry::stats::{ProcessStats, ServoFigures, StatsFile};

#[derive(Parser)]
#[command(name = "throwcell-servo", version, about = "The throwing arm's servo loop")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// The arm runs on a wall clock: arm/state missing for a few ticks is stale.
    #[arg(long)]
    realtime: bool,
}

/// Wall time without `arm/state` after which a real-time servo stops safely, s.
const STALE_AFTER_S: f64 = 0.005;

fn main() -> ExitCode {
    main_of("throwcell-servo", || {
        let args = Args::parse();
        let started = args.common.start("servo")?;
        run(started, args.realtime).map_err(throwcell_process::failed("servo"))
    })
}

fn run(mut started: throwcell_process::Started, realtime: bool) -> Result<(), String> {
    let stats = started.stats.take();
    let config = &started.config;
    let cell = config.cell().map_err(|e| e.to_string())?;
    let sequencer = Sequencer::new(cell, config.servo, SequencerSettings::default());
    serve(&started, sequencer, realtime, stats).map_err(|e| e.to_string())
}

/// The servo's publishers.
struct Out {
    commands: Publisher<ArmCommand>,
    loads: Publisher<ArmLoad>,
    started: Publisher<ThrowStarted>,
    /// The kind of part and its presentation of each plan taken, until its throw starts.
    kinds: std::collections::BTreeMap<u64, Lying>,
    /// Commands carry the time they were sent (real time only).
    realtime: bool,
}

/// The servo's subscriptions.
struct Inputs {
    states: Subscriber<ArmState>,
    plans: Subscriber<PlanTrajectory>,
    landings: Subscriber<CellLanding>,
}

/// The servo loop's FIFO priority in real time: the simulator's loop clock, standing in for
/// the drive, runs at the same.
const LOOP_PRIORITY: u8 = 80;

fn serve(
    started: &throwcell_process::Started,
    sequencer: Sequencer,
    realtime: bool,
    stats: Option<StatsFile>,
) -> Result<(), BusError> {
    let (config, cell_name) = (&started.config, started.cell.as_str());
    let bus = Bus::open(cell_name, "servo")?;
    let inputs = Inputs {
        states: bus.subscriber(config.bus.wait)?,
        plans: bus.subscriber(config.bus.wait)?,
        landings: bus.subscriber(config.bus.wait)?,
    };
    let out = Out {
        commands: bus.publisher()?,
        loads: bus.publisher()?,
        started: bus.publisher()?,
        kinds: Default::default(),
        realtime,
    };
    if started.restarted {
        let passed = inputs.plans.pass_over(throwcell_process::HISTORY_WITHIN)?;
        tracing::info!(passed, "plans sent before the restart passed over");
    }
    bus.announce(ProcessState::Ready)?;
    tracing::info!(cell = cell_name, realtime, "servo ready");
    if realtime {
        throwcell_process::realtime_thread("servo", LOOP_PRIORITY);
    }
    let mut servo = Servo {
        sequencer,
        out,
        watch: InputWatch::new(STALE_AFTER_S),
        wall: Instant::now(),
        last: None,
        events: Vec::new(),
        taken: Default::default(),
        gone: Default::default(),
        home: config.servo.home,
        figures: ServoFigures::default(),
        stats,
    };
    loop {
        match inputs.states.recv_timeout(Duration::from_millis(1)) {
            Ok(Some(state)) => servo.tick(&inputs, state)?,
            Ok(None) => servo.silent()?,
            Err(BusError::StopRequested) => break,
            Err(e) => return Err(e),
        }
    }
    servo.write_stats(true);
    let f = servo.figures;
    tracing::info!(
        event = "servo_stats",
        ticks = f.ticks,
        stale_events = f.stale_stops,
        throws = f.throws,
        "servo stopped"
    );
    let _ = bus.announce(ProcessState::Stopping);
    Ok(())
}

/// The servo loop's state between ticks.
struct Servo {
    sequencer: Sequencer,
    out: Out,
    watch: InputWatch,
    /// The wall clock the input watch reads.
    wall: Instant,
    /// The last state answered, and its answer.
    last: Option<(ArmState, ArmCommand)>,
    events: Vec<Event>,
    /// The parts whose plan was taken: a plan sent again for one is passed over.
    taken: std::collections::BTreeSet<u64>,
    /// The parts the conveyor took off the line unthrown: no plan of theirs is thrown.
    gone: std::collections::BTreeSet<u64>,
    home: f64,
    /// What this incarnation counted, and where it keeps it (`--stats`).
    figures: ServoFigures,
    stats: Option<StatsFile>,
}

impl Servo {
    fn wall_s(&self) -> f64 {
        self.wall.elapsed().as_secs_f64()
    }

    /// No `arm/state` came: in real time, stale input during a throw or move is a safe stop.
    fn silent(&mut self) -> Result<(), BusError> {
        let Some((s, _)) = self.last.filter(|_| self.out.realtime && !self.sequencer.is_idle()) else {
            return Ok(());
        };
        let wall_now = self.wall_s();
        let silent_ms = self.watch.silent_for(wall_now).unwrap_or(0.0) * 1e3;
        if self.watch.expired(wall_now) {
            self.figures.stale_stops += 1;
            tracing::warn!(silent_ms, "arm/state is stale: safe stop");
            let c = self.sequencer.stale(s.theta, s.theta_dot, &mut self.events);
            send_command(&self.out, &s, self.sequencer.part(), c)?;
            publish(&mut self.out, &mut self.events, s.header.time_ns)?;
        }
        Ok(())
    }

    /// Answers `state` with its tick's command.
    fn tick(&mut self, inputs: &Inputs, state: ArmState) -> Result<(), BusError> {
        self.watch.fed(self.wall_s());
        if let Some((_, answer)) = self.last.filter(|(s, _)| s.tick == state.tick) {
            // The same tick again (the simulator repeats a state nobody answered): the same answer.
            self.out.commands.send(&answer)?;
            return Ok(());
        }
        // Landings and plans sent before this tick's state are all here now: reading them after
        // the state makes the tick a plan is taken (or dropped) on independent of how fast it came.
        while let Some(l) = inputs.landings.try_recv()? {
            if !l.was_thrown() && self.gone.insert(l.part_id) {
                self.sequencer.withdraw(l.part_id, &mut self.events);
            }
        }
        while let Some(plan) = inputs.plans.try_recv()? {
            if let Some(p) = throw_plan(&plan).filter(|p| !self.gone.contains(&p.part) && self.taken.insert(p.part)) {
                self.out.kinds.insert(p.part, Lying::new(plan.kind, plan.presentation));
                self.sequencer.offer(p);
            }
        }
        let now = state.header.time_ns as f64 * 1e-9;
        let c = match self.last.is_none() && !at_rest_at(&state, self.home) {
            true => {
                tracing::warn!(
                    theta = state.theta,
                    theta_dot = state.theta_dot,
                    "the arm is not at rest at home: braking it to rest first"
                );
                self.sequencer.stale(state.theta, state.theta_dot, &mut self.events)
            }
            false => self
                .sequencer
                .update(now, state.theta, state.theta_dot, &mut self.events),
        };
        publish(&mut self.out, &mut self.events, state.header.time_ns)?;
        self.figures.ticks += 1;
        if self.figures.ticks.is_multiple_of(64) {
            self.out.loads.update_connections()?;
            self.out.started.update_connections()?;
        }
        let answer = send_command(&self.out, &state, self.sequencer.part(), c)?;
        self.last = Some((state, answer));
        self.write_stats(false);
        Ok(())
    }

    /// Rewrites the stats file: at most once a second while it runs, and as it stops.
    fn write_stats(&mut self, stopped: bool) {
        self.figures.throws = self.sequencer.servo().throws_done();
        let Some(file) = self.stats.as_mut() else { return };
        let stats = ProcessStats {
            stopped,
            servo: Some(self.figures),
            ..ProcessStats::default()
        };
        let written = match stopped {
            true => file.write(Instant::now(), &stats),
            false => file.maybe_write(Instant::now(), &stats),
        };
        if let Err(e) = written {
            tracing::warn!(error = %e, "cannot write the stats file: it is not written again");
            self.stats = None;
        }
    }
}

/// Whether the arm is at rest at `home`, as a servo finds it when it starts.
fn at_rest_at(state: &ArmState, home: f64) -> bool {
    state.theta_dot.abs() < 1e-3 && (state.theta - home).abs() < 1e-3
}

fn send_command(out: &Out, state: &ArmState, part: u64, c: Command) -> Result<ArmCommand, BusError> {
    let answer = ArmCommand {
        header: Header::new(0, state.header.time_ns, part),
        tick: state.tick,
        tau: c.tau,
        mode: arm_mode(c.mode).code(),
        _pad: 0,
        sent_mono_ns: match out.realtime {
            true => throwcell_process::monotonic_ns(),
            false => 0,
        },
    };
    out.commands.send(&answer)?;
    Ok(answer)
}

/// Publishes what the sequencer decided this tick (before the tick's command, so the simulator
/// has it when it steps) and logs the rest.
fn publish(out: &mut Out, events: &mut Vec<Event>, time_ns: u64) -> Result<(), BusError> {
    let ns = |t: f64| (t.max(0.0) * 1e9).round() as u64;
    for e in events.drain(..) {
        match e {
            Event::Load { part, radius } => {
                out.loads.send(&ArmLoad {
                    header: Header::new(0, time_ns, part),
                    part_id: part,
                    radius,
                })?;
            }
            Event::Started {
                part,
                start,
                release,
                goal,
            } => {
                let Lying { kind, presentation } = out.kinds.remove(&part).unwrap_or_default();
                out.started.send(&ThrowStarted {
                    header: Header::new(0, ns(start), part),
                    part_id: part,
                    start_ns: ns(start),
                    release_ns: ns(release),
                    goal_ns: ns(goal),
                    kind,
                    presentation,
                })?;
                tracing::info!(part, "throw started");
            }
            Event::Refused { part, why } => tracing::warn!(part, %why, "plan rejected"),
            Event::MovingToStart { part, theta0 } => tracing::info!(part, theta0, "moving to the start"),
            Event::Retried { part, retries } => {
                tracing::warn!(part, retries, "move to the start interrupted: moving again")
            }
            Event::Abandoned { part, theta, theta0 } => {
                tracing::error!(part, theta, theta0, "the arm cannot reach the start: throw abandoned")
            }
            Event::Done { part } => tracing::info!(part, "throw done, arm home"),
            Event::Aborted { part } => tracing::warn!(part, "throw aborted by a safe stop"),
            Event::Withdrawn { part } => {
                out.kinds.remove(&part);
                tracing::warn!(part, "the part was taken off the line: its plan is dropped");
            }
            Event::SafeStop => {}
        }
    }
    Ok(())
}

/// A plan as the sequencer takes it, or why there is none.
fn throw_plan(plan: &PlanTrajectory) -> Option<ThrowPlan> {
    if plan.intent() != Some(PlanIntent::Throw) {
        return None;
    }
    if plan.status() != Some(PlanStatus::Planned) {
        tracing::info!(part = plan.part_id, status = plan.status, "no trajectory for this part");
        return None;
    }
    let Some(control) = plan.control_points() else {
        tracing::warn!(part = plan.part_id, "plan has no usable control points");
        return None;
    };
    Some(ThrowPlan {
        part: plan.part_id,
        reference: ThrowReference {
            control: control.to_vec(),
            dt: plan.dt,
            braking_deceleration: plan.braking_deceleration,
            radius: plan.release[2],
        },
        flight_time: plan.release[3],
    })
}

/// The servo's mode as the bus spells it.
fn arm_mode(m: Mode) -> ArmMode {
    match m {
        Mode::Holding => ArmMode::Hold,
        Mode::Tracking => ArmMode::Tracking,
        Mode::Braking => ArmMode::Braking,
        Mode::Returning => ArmMode::Returning,
        Mode::SafeStop => ArmMode::SafeStop,
    }
}
