//! Flight segmentation: which camera frames make up which throw's flight, and when a flight is
//! over. Driven only by the cell's own events and clock (a throw's start, the camera's frames
//! and their times), never by a wall clock, so a replay of the same events closes the same
//! flights.
//!
//! A flight is over when
//! - the camera sends its end frame for the throw (a frame without markers: the part left the
//!   view), or
//! - the camera sees another throw's part (the camera films one flight at a time).
//!
//! The second closes a flight whose end frame was lost, which only happens where frames may be
//! dropped (real time). Another throw's start closes nothing: the next throw starts while the
//! last part still flies, and a start arrives on its own topic, so where it falls among the
//! frames is a matter of timing, which must not decide which frames a flight has.

use std::collections::BTreeMap;

use crate::flight::Flight;

/// Why a flight was closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlightEnd {
    /// The camera's end frame for the throw.
    EndFrame,
    /// A frame of another throw's part arrived.
    OtherFlight,
}

/// A flight that is over, ready to be measured.
#[derive(Debug, Clone)]
pub struct ClosedFlight {
    /// The throw (part id) the frames belong to.
    pub part: u64,
    pub flight: Flight,
    /// Frames of this flight that arrived, posed or not.
    pub frames_received: u32,
    /// Cell time of the flight's last frame, s.
    pub last_time: f64,
    /// The goal's cell time from the throw's start, s; `None` if its start was never seen.
    pub goal_time: Option<f64>,
    pub end: FlightEnd,
}

#[derive(Debug, Clone)]
struct Open {
    flight: Flight,
    frames: u32,
    last_time: f64,
}

/// The open flights and the goal times of started throws. Allocates only when a flight opens or
/// grows; safe to call once per camera frame.
#[derive(Debug, Clone, Default)]
pub struct Segmenter {
    open: BTreeMap<u64, Open>,
    goal_times: BTreeMap<u64, f64>,
}

impl Segmenter {
    pub fn new() -> Self {
        Segmenter::default()
    }

    /// Throw `part` started; its goal is reached at cell time `goal_time` (s).
    pub fn started(&mut self, part: u64, goal_time: f64) {
        if goal_time.is_finite() {
            self.goal_times.insert(part, goal_time);
        }
    }

    /// A camera frame of throw `part` at cell time `time` (s). `seen` holds the marker positions
    /// (m) in the order of the part's marker `layout`; `None` or empty is the end frame. Frames
    /// of throw 0 (no throw) are ignored. Flights that this frame ends go to `closed`.
    pub fn frame(
        &mut self,
        part: u64,
        time: f64,
        layout: &[[f64; 2]],
        seen: Option<&[[f64; 2]]>,
        closed: &mut Vec<ClosedFlight>,
    ) {
        if part == 0 {
            return;
        }
        match seen.filter(|s| !s.is_empty()) {
            None => {
                if let Some(o) = self.open.remove(&part) {
                    closed.push(self.close(part, o, FlightEnd::EndFrame));
                }
            }
            Some(markers) => {
                self.close_others(part, FlightEnd::OtherFlight, closed);
                let o = self.open.entry(part).or_insert_with(|| Open {
                    flight: Flight::new(),
                    frames: 0,
                    last_time: time,
                });
                o.flight.push(time, layout, markers);
                o.frames += 1;
                if time.is_finite() {
                    o.last_time = time;
                }
            }
        }
    }

    /// Throws whose flight is open.
    pub fn open_flights(&self) -> impl Iterator<Item = u64> + '_ {
        self.open.keys().copied()
    }

    fn close_others(&mut self, part: u64, end: FlightEnd, closed: &mut Vec<ClosedFlight>) {
        while let Some(other) = self.open.keys().copied().find(|&id| id != part) {
            if let Some(o) = self.open.remove(&other) {
                closed.push(self.close(other, o, end));
            }
        }
    }

    fn close(&mut self, part: u64, o: Open, end: FlightEnd) -> ClosedFlight {
        ClosedFlight {
            part,
            flight: o.flight,
            frames_received: o.frames,
            last_time: o.last_time,
            goal_time: self.goal_times.remove(&part),
            end,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAYOUT: [[f64; 2]; 2] = [[-0.02, 0.0], [0.02, 0.0]];

    fn markers(t: f64) -> [[f64; 2]; 2] {
        let y = 0.3 - 0.5 * 9.81 * t * t;
        [[-0.02 + t, y], [0.02 + t, y]]
    }

    fn feed(s: &mut Segmenter, part: u64, from: usize, n: usize, out: &mut Vec<ClosedFlight>) {
        for k in from..from + n {
            let t = k as f64 * 1e-3;
            s.frame(part, t, &LAYOUT, Some(&markers(t)), out);
        }
    }

    #[test]
    fn the_end_frame_closes_a_flight_with_its_goal_time() {
        let (mut s, mut out) = (Segmenter::new(), Vec::new());
        s.started(7, 0.25);
        feed(&mut s, 7, 0, 120, &mut out);
        assert!(out.is_empty(), "no flight is over before its end frame");
        assert_eq!(s.open_flights().collect::<Vec<_>>(), [7]);
        s.frame(7, 0.121, &LAYOUT, None, &mut out);
        assert_eq!(out.len(), 1);
        let f = &out[0];
        assert_eq!((f.part, f.frames_received, f.end), (7, 120, FlightEnd::EndFrame));
        assert_eq!(f.flight.len(), 120);
        assert_eq!(f.goal_time, Some(0.25));
        assert!((f.last_time - 0.119).abs() < 1e-12);
        assert_eq!(s.open_flights().count(), 0);
    }

    #[test]
    fn frames_that_give_no_pose_are_counted_as_received() {
        let (mut s, mut out) = (Segmenter::new(), Vec::new());
        feed(&mut s, 3, 0, 10, &mut out);
        s.frame(3, 0.011, &LAYOUT, Some(&[[f64::NAN, 0.0], [0.0, 0.0]]), &mut out);
        s.frame(3, 0.012, &LAYOUT, Some(&[]), &mut out);
        assert_eq!(out.len(), 1, "an empty marker list is the end frame");
        assert_eq!((out[0].frames_received, out[0].flight.len()), (11, 10));
        assert_eq!(out[0].goal_time, None, "its start was never seen");
    }

    #[test]
    fn a_lost_end_frame_is_made_good_by_the_next_flight_and_a_start_closes_nothing() {
        let (mut s, mut out) = (Segmenter::new(), Vec::new());
        s.started(1, 0.2);
        feed(&mut s, 1, 0, 50, &mut out);
        // The next throw starts while part 1 still flies: its flight goes on.
        s.started(2, 1.2);
        assert!(out.is_empty());
        feed(&mut s, 1, 50, 10, &mut out);
        feed(&mut s, 2, 1000, 30, &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(
            (out[0].part, out[0].end, out[0].frames_received),
            (1, FlightEnd::OtherFlight, 60)
        );
        feed(&mut s, 3, 2000, 5, &mut out);
        assert_eq!(out.len(), 2);
        assert_eq!(
            (out[1].part, out[1].end, out[1].frames_received),
            (2, FlightEnd::OtherFlight, 30)
        );
        assert_eq!(out[1].goal_time, Some(1.2));
        assert_eq!(s.open_flights().collect::<Vec<_>>(), [3]);
    }

    #[test]
    fn frames_of_no_throw_and_stray_end_frames_change_nothing() {
        let (mut s, mut out) = (Segmenter::new(), Vec::new());
        feed(&mut s, 0, 0, 20, &mut out);
        s.frame(5, 0.0, &LAYOUT, None, &mut out);
        assert!(out.is_empty());
        assert_eq!(s.open_flights().count(), 0);
    }

    #[test]
    fn the_same_events_close_the_same_flights() {
        let run = || {
            let (mut s, mut out) = (Segmenter::new(), Vec::new());
            for part in 1..=3u64 {
                s.started(part, part as f64 + 0.3);
                feed(&mut s, part, part as usize * 1000, 200, &mut out);
                s.frame(part, part as f64 + 0.2, &LAYOUT, None, &mut out);
            }
            out.iter()
                .map(|f| (f.part, f.frames_received, f.goal_time, f.last_time.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(), run());
        assert_eq!(run().len(), 3);
    }
}
