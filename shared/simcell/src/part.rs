//! A part's life in the cell: it arrives on the conveyor and waits for its route, is loaded on
//! the arm, leaves it and flies (filmed by the camera), and lands, or leaves the line unthrown.

use crate::ns;
use throwcell_bus::topics::{CameraMarkers, CellLanding, Header, MAX_MARKERS};
use throwcell_config::Lying;
use throwcell_plant::{MarkerFrame, Plant};

/// A part routed to be thrown that has not been loaded for this long (cell time), or that was
/// loaded this long ago and is still on the arm (its throw never came, or a safe stop ended
/// it before release), is taken off the line, s. Before its route it waits: the scheduler
/// decides every part.
pub const UNTHROWN: f64 = 5.0;

/// A part from its arrival until it is done.
#[derive(Debug, Clone)]
pub(crate) struct Part {
    pub(crate) id: u64,
    /// Its kind and how it lies, and the angle from the arm's u axis to the kind's then, rad.
    pub(crate) lying: Lying,
    pub(crate) turn: f64,
    /// When the scheduler routed it to be thrown, s.
    pub(crate) routed_at: Option<f64>,
    pub(crate) loaded: bool,
    /// When it was put on the arm, s.
    pub(crate) loaded_at: Option<f64>,
    pub(crate) goal_time: Option<f64>,
    camera_open: bool,
    /// Frames with markers sent during its flight.
    frames: u32,
    /// The nest it is thrown at (the plant's flat index), when its route named one.
    pub(crate) target: Option<usize>,
}

impl Part {
    /// Part `id` that arrived lying as `lying` says (turned by `turn`, rad).
    pub(crate) fn arrived(id: u64, lying: Lying, turn: f64) -> Part {
        Part {
            id,
            lying,
            turn,
            routed_at: None,
            loaded: false,
            loaded_at: None,
            goal_time: None,
            camera_open: false,
            frames: 0,
            target: None,
        }
    }

    /// The camera's frame of this tick (`frame`, counted over every tick with a part) at cell
    /// time `now` (s), if any: the part's markers `seen`, or the empty frame that ends a flight.
    pub(crate) fn frame(&mut self, seen: Option<MarkerFrame>, now: f64, frame: u64) -> Option<CameraMarkers> {
        let Some(f) = seen else {
            if !self.camera_open {
                return None;
            }
            // The flight is over: one empty frame tells the camera fit.
            self.camera_open = false;
            return Some(CameraMarkers {
                header: Header::new(0, ns(now), self.id),
                frame,
                ..Default::default()
            });
        };
        self.camera_open = true;
        self.frames += 1;
        let mut out = CameraMarkers {
            header: Header::new(0, ns(f.time), self.id),
            frame,
            ..Default::default()
        };
        let n = f.markers.len().min(MAX_MARKERS);
        out.markers[..n].copy_from_slice(&f.markers[..n]);
        out.count = n as u32;
        Some(out)
    }

    /// Whether the last frame sent of it had markers (its flight is being filmed).
    pub(crate) fn filmed(&self) -> bool {
        self.camera_open
    }

    /// The report of this part if its run in `plant` is over: where it landed, or that it
    /// leaves the line unthrown (routed to be thrown [`UNTHROWN`] ago and never loaded).
    pub(crate) fn finished(&self, plant: &Plant) -> Option<CellLanding> {
        let now = plant.time();
        if !self.loaded {
            if self.routed_at.is_some_and(|routed| now - routed > UNTHROWN) {
                tracing::warn!(part = self.id, "part never loaded: taken off the line");
                return Some(off_the_line(self.id, now));
            }
            return None;
        }
        if plant.released_at().is_none() && self.loaded_at.is_some_and(|t| now - t > UNTHROWN) {
            tracing::warn!(part = self.id, "part left on the arm unthrown: taken off the line");
            return Some(off_the_line(self.id, now));
        }
        let landing = plant.landing()?;
        let truth = self.goal_time.and_then(|t| plant.true_state_at_time(t)).map(|s| s.z());
        let out = CellLanding {
            header: Header::new(self.id, ns(now), self.id),
            part_id: self.id,
            caught: u32::from(landing.nest().is_some()),
            nest: landing.nest().unwrap_or(0) as u32,
            thrown: 1,
            truth_known: u32::from(truth.is_some()),
            z_true: truth.unwrap_or([0.0; 4]),
            // The kind's own frame, as its nests want it: the body's turned by the presentation.
            rest_pose: [landing.pose.x, landing.pose.y, landing.pose.phi + self.turn],
            frames_published: self.frames,
            clearance_known: u32::from(landing.clearance.is_some()),
            min_clearance: landing.clearance.unwrap_or(0.0),
        };
        tracing::info!(
            part = self.id,
            caught = landing.nest().is_some(),
            site = ?landing.site,
            x = landing.pose.x,
            y = landing.pose.y,
            "part landed"
        );
        Some(out)
    }
}

/// The report of part `part` leaving the cell unthrown at `now`, s.
pub(crate) fn off_the_line(part: u64, now: f64) -> CellLanding {
    CellLanding {
        header: Header::new(part, ns(now), part),
        part_id: part,
        ..CellLanding::default()
    }
}
