//! [`SimCell`]: the simulated cell, one tick at a time, without a bus or a clock of its own.

use crate::feeder::Feeder;
use crate::part::{off_the_line, Part};
use crate::{ns, Resumed, Setup};
use std::collections::VecDeque;
use throwcell_bus::topics::{
    ArmCommand, ArmLoad, ArmState, CameraMarkers, CellLanding, ConveyorPart, Header, PalletSwapped, ThrowStarted,
};
use throwcell_config::{Arrivals, Lying};
use throwcell_plant::{Conveyor, Plant, PlantError, PlantParams};

/// What the service must wait for in lock-step before it publishes what follows (in real time
/// it waits for none of these).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    /// Before a part arrives: vision's `throw/outcome` of the last flight the camera saw end.
    Outcome,
    /// After part `0` arrived: the scheduler's `conveyor/route` of it. Every route that comes
    /// meanwhile goes to [`SimCell::route_held`].
    Route(u64),
    /// Before a camera frame with markers: vision few enough frames behind (`camera/ack`).
    Frame,
}

/// What the cell does, in the order the service carries it out.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    Hold(Hold),
    Part(ConveyorPart),
    Swapped(PalletSwapped),
    Landing(CellLanding),
    Frame(Frame),
}

/// A camera frame for `camera/markers`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub markers: CameraMarkers,
    /// The part filmed.
    pub part: u64,
    /// It is the empty frame that ends the part's flight.
    pub ends: bool,
}

/// What the service received for a tick, once its command is in.
#[derive(Debug, Clone, Copy, Default)]
pub struct Inputs<'a> {
    /// The servo's command for the tick; `None`: none came in time (the drive holds the last).
    pub command: Option<&'a ArmCommand>,
    /// `arm/load` requests, in the order they came.
    pub loads: &'a [ArmLoad],
    /// `throw/started` announcements.
    pub starts: &'a [ThrowStarted],
}

/// The simulated cell: the plant, the conveyor and its pallet feeder, and the parts in it.
///
/// A tick, as the service drives it: [`SimCell::finished`] (lock-step: the clock stops once
/// every part is done), [`SimCell::open`] (pallets replaced, a part brought), the routes
/// received ([`SimCell::route`]), [`SimCell::state`] to publish, then, with the servo's
/// command, [`SimCell::step`]. Each appends what to publish, and what to wait for first, to
/// `out`.
pub struct SimCell {
    pub(crate) plant: Plant,
    pub(crate) setup: Setup,
    pub(crate) feeder: Feeder,
    conveyor: Conveyor,
    /// The parts in the arm's reach, oldest first: how each lies and when it came on.
    reach: VecDeque<(Lying, f64)>,
    /// Parts drawn into `reach` so far (brought, or still in it).
    drawn: u64,
    pub(crate) tick: u64,
    /// Ticks stepped so far: a tick the stop cut short before its command was started, not
    /// stepped.
    stepped: u64,
    /// Parts brought so far.
    fed: u64,
    /// The parts an earlier incarnation brought (a sort resumed from its journal).
    fed_before: u64,
    /// Ticks with a part filmed (or not) so far, each a camera frame number.
    pub(crate) frame_no: u64,
    /// The servo's last command held the arm.
    pub(crate) arm_at_rest: bool,
    /// The part from its arrival until it leaves the arm.
    pub(crate) current: Option<Part>,
    /// The part in flight in the cell's plant.
    pub(crate) flying: Option<Part>,
    /// Parts that left the arm, each flying on in a plant of its own until it comes to rest.
    pub(crate) settling: Vec<(Part, Plant)>,
}

impl SimCell {
    /// The cell of plant `params`, the arm at rest at `setup.home`, the conveyor at its start.
    pub fn new(params: &PlantParams, setup: Setup) -> Result<SimCell, PlantError> {
        let mut plant = Plant::new(params)?;
        plant.reset(setup.home)?;
        let conveyor = match setup.in_order {
            true => Conveyor::in_order(setup.mix.clone()),
            false => Conveyor::new(setup.mix.clone(), setup.seed),
        };
        // The stream of arrival times has a seed of its own, so that it leaves the kinds' alone.
        let conveyor = match setup.arrivals {
            Arrivals::OnDemand => conveyor,
            Arrivals::Every(t) => conveyor.every(t),
            Arrivals::Poisson(t) => conveyor.poisson(t, setup.seed.wrapping_add(1)),
        };
        Ok(SimCell {
            plant,
            setup,
            feeder: Feeder::default(),
            conveyor,
            reach: VecDeque::new(),
            drawn: 0,
            tick: 0,
            stepped: 0,
            fed: 0,
            fed_before: 0,
            frame_no: 0,
            arm_at_rest: false,
            current: None,
            flying: None,
            settling: Vec::new(),
        })
    }

    /// Goes on from where a journalled sort stood: the conveyor after the last part brought,
    /// the nests taken (a full pallet is replaced now), and the parts under way off the line.
    pub fn resume(&mut self, r: &Resumed, out: &mut Vec<Output>) {
        for _ in 0..r.arrived {
            self.draw();
            self.conveyor.take(0.0);
        }
        self.drawn = r.arrived;
        self.fed = r.arrived;
        self.fed_before = r.arrived;
        self.feeder.thrown_at = r.taken.clone();
        for &nest in &r.taken {
            self.feeder.replace_if_full(nest, 0.0, &self.setup);
        }
        for &part in &r.under_way {
            tracing::warn!(
                part,
                "resumed: the part under way when the cell stopped is taken off the line"
            );
            out.push(Output::Landing(off_the_line(part, 0.0)));
        }
        tracing::info!(
            parts = r.arrived,
            nests_taken = r.taken.len(),
            "resumed from the journal"
        );
    }

    /// Every part was brought and is done, and the servo holds the arm.
    pub fn finished(&self) -> bool {
        self.fed == self.setup.parts
            && self.current.is_none()
            && self.flying.is_none()
            && self.settling.is_empty()
            && self.arm_at_rest
    }

    /// The start of a tick: the pallets whose replacement is done are swapped, and the conveyor
    /// brings the first part in the arm's reach that a nest is free for, when the last one is
    /// done (or, feeding in flight, has left the arm).
    pub fn open(&mut self, out: &mut Vec<Output>) {
        self.swap_due(out);
        let now = self.plant.time();
        let line_free = self.current.is_none()
            && (self.setup.feed_in_flight || (self.flying.is_none() && self.settling.is_empty()));
        if !line_free {
            return;
        }
        self.fill_reach(now);
        let (feeder, setup) = (&self.feeder, &self.setup);
        if let Some(i) = self.reach.iter().position(|(l, _)| feeder.may_feed(l.kind, setup)) {
            out.push(Output::Hold(Hold::Outcome));
            self.bring(i, now, out);
        }
    }

    /// The conveyor moves the parts that came on up into the arm's reach, as many as it holds.
    fn fill_reach(&mut self, now: f64) {
        while self.reach.len() < self.setup.buffer.max(1)
            && self.drawn < self.setup.parts
            && self.conveyor.has_part(now)
        {
            let lying = self.draw();
            let on_conveyor = self.conveyor.take(now).unwrap_or(now);
            self.reach.push_back((lying, on_conveyor));
            self.drawn += 1;
        }
    }

    /// The next part's kind and how it lies.
    fn draw(&mut self) -> Lying {
        let kind = self.conveyor.next_kind();
        // Outside the sort and the assembly, whose scheduler reads how a part lies, every part
        // lies as its outline is given.
        let ways = match self.setup.presentations {
            true => self.setup.kinds.get(kind as usize).map_or(1, Vec::len),
            false => 1,
        };
        Lying::new(kind, self.conveyor.next_presentation(ways))
    }

    /// The conveyor brings the arm the part at `index` in its reach at `now`, s.
    fn bring(&mut self, index: usize, now: f64, out: &mut Vec<Output>) {
        let Some((lying, on_conveyor)) = self.reach.remove(index) else {
            return;
        };
        self.fed += 1;
        let id = self.fed;
        out.push(Output::Part(ConveyorPart {
            header: Header::new(id, ns(now), id),
            part_id: id,
            kind: lying.kind,
            presentation: lying.presentation,
            on_conveyor_ns: ns(on_conveyor),
        }));
        let waiting = self.conveyor.waiting(now);
        let (kind, presentation) = (lying.kind, lying.presentation);
        // `passed`: the parts in reach it went past, their kinds' pallets being replaced.
        tracing::info!(
            part = id,
            kind,
            presentation,
            on_conveyor,
            waiting,
            passed = index,
            "part arrived"
        );
        let turn = (self.setup.kinds.get(kind as usize))
            .and_then(|k| k.get(presentation as usize))
            .map_or(0.0, |k| k.turn);
        self.current = Some(Part::arrived(id, lying, turn));
        out.push(Output::Hold(Hold::Route(id)));
    }

    /// Replaces the pallets whose swap is due and tells the cell.
    fn swap_due(&mut self, out: &mut Vec<Output>) {
        let now = self.plant.time();
        while let Some((index, pallet)) = self.feeder.swap_due(now, &self.setup) {
            if let Err(e) = self.plant.swap_pallet(index) {
                tracing::error!(pallet, error = %e, "cannot replace the pallet");
            }
            out.push(Output::Swapped(PalletSwapped {
                header: Header::new(self.tick, ns(now), 0),
                pallet_id: pallet,
                _pad: 0,
            }));
            tracing::info!(
                event = "pallet_swapped",
                pallet,
                "an empty pallet stands in the full one's place"
            );
        }
    }

    /// The tick's `arm/state`: the next tick starts.
    pub fn state(&mut self) -> ArmState {
        self.tick += 1;
        let reading = self.plant.arm();
        ArmState {
            header: Header::new(
                self.tick,
                ns(self.plant.time()),
                self.current.as_ref().map_or(0, |c| c.id),
            ),
            tick: self.tick,
            theta: reading.theta,
            theta_dot: reading.theta_dot,
            tau_applied: reading.tau_applied,
        }
    }

    /// Ticks started so far.
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    /// Ticks stepped so far, each with the servo's command or a deadline miss.
    pub fn stepped(&self) -> u64 {
        self.stepped
    }

    /// Parts the conveyor brought, in this run and the one it resumed.
    pub fn parts(&self) -> u64 {
        self.fed
    }

    /// Parts the conveyor brought since this cell started (not those of the run it resumed):
    /// the figure each incarnation's stats add up.
    pub fn brought(&self) -> u64 {
        self.fed - self.fed_before
    }

    /// Times the simulated drive's watchdog stopped the arm.
    pub fn watchdog_stops(&self) -> u64 {
        self.plant.watchdog_stops()
    }

    /// The cell's plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The plants of the parts that left the arm and fly on, or settle, in a plant of their own.
    pub fn settling(&self) -> impl Iterator<Item = &Plant> {
        self.settling.iter().map(|(_, own)| own)
    }

    /// Carries the tick out with the servo's command (or without one): loads the parts asked
    /// for, steps the plant and each flight of its own, films what flies, and reports what
    /// landed.
    pub fn step(&mut self, input: &Inputs, out: &mut Vec<Output>) {
        self.stepped += 1;
        if let Some(c) = input.command {
            self.arm_at_rest = c.mode() == Some(throwcell_bus::topics::ArmMode::Hold);
        }
        for load in input.loads {
            self.load(load, out);
        }
        for s in input.starts {
            if let Some(c) = self.current.as_mut().filter(|c| c.id == s.part_id) {
                c.goal_time = Some(s.goal_ns as f64 * 1e-9);
            }
        }
        match input.command {
            Some(c) => {
                self.plant.step(c.tau);
            }
            None => {
                // The drive holds the last command; without any for its watchdog's time it stops.
                let stops = self.plant.watchdog_stops();
                self.plant.step_uncommanded();
                if self.plant.watchdog_stops() > stops {
                    tracing::warn!(
                        tick = self.tick,
                        "no arm/command: the drive's watchdog brakes the arm to rest"
                    );
                }
            }
        }
        for (_, own) in &mut self.settling {
            own.step(0.0);
        }
        self.release();
        self.film(out);
        self.settle(out);
    }

    /// Reports the landing of part `f`, which flew in `plant` (the cell's, or its own), and
    /// tells the feeder.
    pub(crate) fn report_landing(feeder: &mut Feeder, setup: &Setup, plant: &Plant, f: &Part, out: &mut Vec<Output>) {
        if let Some(l) = f.finished(plant) {
            out.push(Output::Landing(l));
        }
        if let Some(nest) = f.target {
            feeder.landed(nest, plant.time(), setup);
        }
    }

    /// Reports the landing of the part that flew in the cell's plant and takes it out.
    pub(crate) fn land(&mut self, f: &Part, out: &mut Vec<Output>) {
        Self::report_landing(&mut self.feeder, &self.setup, &self.plant, f, out);
        self.plant.remove_part();
    }
}
