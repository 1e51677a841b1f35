//! A part on the arm, in the air and landing: loading, release, the camera, the handover of a
//! flight to a plant of its own, and the reports of where parts came to rest.

use crate::cell::{Frame, Hold, Output, SimCell};
use throwcell_bus::topics::ArmLoad;
use throwcell_plant::Presentation;

/// How long after it left the arm a part flies on in a plant of its own, s: clear of the arm.
pub const HANDOVER: f64 = 0.02;

impl SimCell {
    /// Places the part `load` asks for on the arm. A part still in the air (loaded within
    /// [`HANDOVER`] of its release) goes on in a plant of its own first.
    pub(crate) fn load(&mut self, load: &ArmLoad, out: &mut Vec<Output>) {
        if let Some(f) = self.flying.take() {
            match self.plant.take_flight() {
                Some(own) => self.settling.push((f, own)),
                None => self.land(&f, out),
            }
        }
        let Some(c) = self.current.as_mut().filter(|c| c.id == load.part_id && !c.loaded) else {
            tracing::warn!(part = load.part_id, "arm/load for a part that is not waiting");
            return;
        };
        let theta = self.plant.arm().theta;
        let Some(kind) =
            (self.setup.kinds.get(c.lying.kind as usize)).and_then(|k| k.get(c.lying.presentation as usize))
        else {
            tracing::warn!(
                part = c.id,
                lying = %c.lying,
                "cannot load a part of a kind (or lying a way) the plant does not have"
            );
            return;
        };
        if let Err(e) = self.plant.set_camera_markers(&kind.markers) {
            tracing::warn!(part = c.id, error = %e, "the camera cannot see this kind's markers");
        }
        match (self.plant).load_part_as(&kind.part, Presentation::Upright, load.radius, theta, c.target) {
            Ok(()) => {
                (c.loaded, c.loaded_at) = (true, Some(self.plant.time()));
                tracing::info!(part = c.id, radius = load.radius, theta, "part on the arm");
            }
            Err(e) => tracing::warn!(part = c.id, error = %e, "cannot load the part"),
        }
    }

    /// The part that left the arm this tick flies: its nest is taken, and the line is free for
    /// the next.
    pub(crate) fn release(&mut self) {
        if !(self.current.as_ref().is_some_and(|c| c.loaded) && self.plant.released_at().is_some()) {
            return;
        }
        self.flying = self.current.take();
        match self.flying.as_ref().map(|f| (f.id, f.target)) {
            Some((_, Some(nest))) => self.feeder.aimed(nest, &self.setup),
            Some((id, None)) if !self.setup.nests.is_empty() => {
                self.feeder.unrouted.insert(id);
            }
            _ => {}
        }
    }

    /// The camera's frames of this tick: of each flight in a plant of its own, then of the part
    /// in the cell's plant. A frame with markers waits for vision in lock-step.
    pub(crate) fn film(&mut self, out: &mut Vec<Output>) {
        let filming = self.settling.iter_mut().map(|(c, own)| (c, &*own));
        let filming = filming.chain(self.flying.as_mut().or(self.current.as_mut()).map(|c| (c, &self.plant)));
        for (c, seen_by) in filming {
            self.frame_no += 1;
            let seen = seen_by.camera();
            if seen.is_some() {
                out.push(Output::Hold(Hold::Frame));
            }
            let ends = seen.is_none() && c.filmed();
            if let Some(markers) = c.frame(seen, seen_by.time(), self.frame_no) {
                out.push(Output::Frame(Frame {
                    markers,
                    part: c.id,
                    ends,
                }));
            }
        }
    }

    /// Reports the parts that came to rest, hands a flight [`HANDOVER`] old to a plant of its
    /// own, and takes a part never loaded, or left on the arm, off the line.
    pub(crate) fn settle(&mut self, out: &mut Vec<Output>) {
        while let Some(k) = self.settling.iter().position(|(_, own)| own.landing().is_some()) {
            let (f, own) = self.settling.remove(k);
            Self::report_landing(&mut self.feeder, &self.setup, &own, &f, out);
            self.plant.absorb(&own);
        }
        // A part `HANDOVER` after it left the arm flies on in a plant of its own, so that the
        // next part may be loaded whenever it comes (at a tick that does not change the flight).
        let handed_over = (self.plant.released_at()).is_some_and(|t| self.plant.time() - t >= HANDOVER - 1e-9);
        if self.flying.is_some() && handed_over {
            if let Some(own) = self.plant.take_flight() {
                if let Some(f) = self.flying.take() {
                    self.settling.push((f, own));
                }
            }
        }
        if let Some(f) = self.flying.take() {
            if self.plant.landing().is_some() {
                self.land(&f, out);
            } else {
                self.flying = Some(f);
            }
        }
        // Still on the line (a part in flight is `flying`): never loaded, or left on the arm.
        if let Some(c) = self.current.as_ref() {
            if let Some(l) = c.finished(&self.plant) {
                if c.loaded {
                    self.plant.remove_part();
                }
                out.push(Output::Landing(l));
                self.current = None;
            }
        }
    }
}
