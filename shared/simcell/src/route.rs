//! The scheduler's routes (`conveyor/route`): a part to be thrown waits for the arm, aimed at
//! the nest the route names; any other leaves the line unthrown.

use crate::cell::{Output, SimCell};
use crate::part::off_the_line;
use throwcell_bus::topics::{ConveyorRoute, Route};

impl SimCell {
    /// A route received during the tick: carried out for the part waiting, or, for a part
    /// that already left the arm, taken as a late one.
    pub fn route(&mut self, r: &ConveyorRoute, out: &mut Vec<Output>) {
        if !self.route_waiting(r, out) {
            self.late_route(r);
        }
    }

    /// A route received while the clock is held for one ([`crate::Hold::Route`]): carried out
    /// for the part waiting; any other is passed over.
    pub fn route_held(&mut self, r: &ConveyorRoute, out: &mut Vec<Output>) {
        if !self.route_waiting(r, out) {
            tracing::warn!(part = r.part_id, "conveyor/route for a part that is not waiting");
        }
    }

    /// Carries out the route of the part waiting: a part not to be thrown leaves the line.
    /// False if the route is for another part.
    fn route_waiting(&mut self, r: &ConveyorRoute, out: &mut Vec<Output>) -> bool {
        let now = self.plant.time();
        // In real time the servo may have loaded the part already: its route still names its nest.
        let Some(c) = self.current.as_mut().filter(|c| c.id == r.part_id) else {
            return false;
        };
        if c.loaded && r.route() != Some(Route::Throw) {
            tracing::warn!(
                part = c.id,
                code = r.route,
                "conveyor/route off the line for a part already on the arm: ignored"
            );
            return true;
        }
        match r.route() {
            Some(Route::Throw) => {
                c.routed_at = Some(now);
                c.target = r.nest().and_then(|id| self.setup.nests.get(&id).copied());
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
                if let Some(id) = r.nest().filter(|id| self.setup.nests.contains_key(id)) {
                    tracing::info!(part = c.id, nest = id, "the scheduler gave the nest up");
                    self.feeder.given_up(id, now, &self.setup);
                }
                out.push(Output::Landing(off_the_line(c.id, now)));
                self.current = None;
            }
            None => tracing::warn!(part = r.part_id, code = r.route, "unknown conveyor/route code: ignored"),
        }
        true
    }

    /// A route to be thrown that came after its part left the arm (in real time the servo
    /// throws once the plan is in, and the route may come later): the nest it names was thrown
    /// at, and a part still in the air is aimed at it. Any other route for a part not waiting
    /// is passed over.
    fn late_route(&mut self, r: &ConveyorRoute) {
        let nest = r.nest().filter(|_| r.route() == Some(Route::Throw));
        let known = nest.and_then(|id| Some((id, *self.setup.nests.get(&id)?)));
        let Some((id, index)) = known.filter(|_| self.feeder.unrouted.remove(&r.part_id)) else {
            tracing::warn!(part = r.part_id, "conveyor/route for a part that is not waiting");
            return;
        };
        let mut in_air = self.flying.iter_mut().chain(self.settling.iter_mut().map(|(c, _)| c));
        match in_air.find(|c| c.id == r.part_id) {
            Some(c) if c.target.is_none() => {
                c.target = Some(index);
                self.feeder.aimed(index, &self.setup);
            }
            Some(_) => {}
            None => self.feeder.given_up(id, self.plant.time(), &self.setup),
        }
        tracing::info!(
            part = r.part_id,
            nest = id,
            "conveyor/route after the part left the arm"
        );
    }
}
