//! The cell clock in lock-step: what the simulator waits for before it goes on.
//!
//! The simulator owns the cell clock and holds it while a decision it knows of is being made,
//! so that no decision depends on how fast a process computes ([`crate::Hold`]):
//! - from a part's arrival on `conveyor/part` until the scheduler's `conveyor/route` for it
//!   (which follows the part's plan, so planning takes no cell time);
//! - before each camera frame, until vision has acknowledged all but [`FRAMES_AHEAD`] of the
//!   frames sent (`camera/ack`), so none is overwritten unread;
//! - before the next part arrives, until vision's `throw/outcome` of the last flight the camera
//!   saw end (a part that is still flying when the next arrives is waited for before the one
//!   after);
//! - with a recorder, before each tick, until the recorder is at most [`TICKS_AHEAD`] ticks
//!   behind (`record/ack`), so the recording misses no sample.
//!
//! A vision or a recorder restarted after it died acknowledges only what it reads: what was
//! sent to the one that died is waited for no longer once the new one announces itself ready.
//! [`Readers`] keeps that account; the service receives the samples and waits.
//!
//! In real time none of this waits: the clock is the wall's, and a slow process misses samples
//! of the newest-wins topics (arm state, camera frames) as a real cell's would.

use std::collections::VecDeque;
use throwcell_bus::topics::{ArmState, CameraMarkers, CellStatus, FrameAck, ProcessState, RecordAck};
use throwcell_bus::Topic;

/// Camera frames the simulator sends before vision has acknowledged them; fewer than the buffer
/// of `camera/markers` subscribers.
pub const FRAMES_AHEAD: usize = 4;
const _: () = assert!(FRAMES_AHEAD < CameraMarkers::DELIVERY.buffer());

/// Ticks the simulator steps ahead of the recorder's `record/ack`; each tick sends at most one
/// sample of each fast topic, so none of the recorder's buffers fills.
pub const TICKS_AHEAD: usize = 4;
const _: () = assert!(TICKS_AHEAD + 2 < ArmState::DELIVERY.buffer());

/// How far the readers the lock-step clock waits for have read.
#[derive(Debug, Default)]
pub struct Readers {
    /// Frames sent and not yet acknowledged by vision, with their part.
    unacked: VecDeque<(u64, u64)>,
    /// The part whose flight the camera saw end and whose outcome vision has not sent yet.
    outcome_of: Option<u64>,
    recorder: Option<Recorder>,
}

/// The recorder's progress against what was sent.
#[derive(Debug, Default)]
struct Recorder {
    /// The newest progress it reported.
    read: RecordAck,
    /// The last ticks: their cell time and the time of the newest camera frame sent up to
    /// them (0: none), ns.
    ticks: VecDeque<(u64, u64)>,
}

/// What the recorder must have read before a tick: every fast topic up to a tick's cell time
/// and the camera's up to its newest frame's, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recorded {
    pub tick_ns: u64,
    pub frame_ns: u64,
}

impl Readers {
    /// Vision's account, and the recorder's if there is a recorder.
    pub fn new(recorder: bool) -> Readers {
        Readers {
            recorder: recorder.then(Recorder::default),
            ..Readers::default()
        }
    }

    /// A camera frame of `part` (with markers, or the end of its flight), number `frame`, cell
    /// time `time_ns`, was sent. `ends`: it is the empty frame that ends the flight.
    pub fn frame_sent(&mut self, frame: u64, part: u64, time_ns: u64, ends: bool) {
        self.unacked.push_back((frame, part));
        if ends {
            self.outcome_of = Some(part);
        }
        if let Some(tick) = self.recorder.as_mut().and_then(|r| r.ticks.back_mut()) {
            tick.1 = time_ns;
        }
    }

    /// The part whose `throw/outcome` the next part's arrival waits for.
    pub fn outcome_awaited(&self) -> Option<u64> {
        self.outcome_of
    }

    /// The wait for `part`'s outcome is over: vision is done with its flight, whose frames are
    /// no longer waited for.
    pub fn outcome_done(&mut self, part: u64) {
        self.outcome_of = None;
        self.unacked.retain(|&(_, p)| p > part);
    }

    /// Vision read every frame up to `a`'s.
    pub fn frame_acked(&mut self, a: &FrameAck) {
        self.unacked.retain(|&(f, _)| f > a.frame);
    }

    /// Vision is fewer than [`FRAMES_AHEAD`] frames behind: the next frame may go.
    pub fn frame_room(&self) -> bool {
        self.unacked.len() < FRAMES_AHEAD
    }

    /// A process announced itself: a vision ready again is sent no frame before it, a recorder
    /// no sample. Whether it was a recorder (its predecessor's progress is then forgotten, and
    /// a tick held for it goes on).
    pub fn announced(&mut self, s: &CellStatus) -> bool {
        match (s.state(), s.process_name()) {
            (Some(ProcessState::Ready), Some("vision")) => self.unacked.clear(),
            (Some(ProcessState::Ready), Some("record")) => {
                if let Some(r) = self.recorder.as_mut() {
                    *r = Recorder::default();
                    return true;
                }
            }
            _ => {}
        }
        false
    }

    /// The tick at cell time `now_ns` is about to start: what the recorder must have read
    /// first, if it is over [`TICKS_AHEAD`] ticks behind.
    pub fn tick(&mut self, now_ns: u64) -> Option<Recorded> {
        let r = self.recorder.as_mut()?;
        let frames_up_to_now = r.ticks.back().map_or(0, |t| t.1);
        r.ticks.push_back((now_ns, frames_up_to_now));
        if r.ticks.len() <= TICKS_AHEAD {
            return None;
        }
        let (tick_ns, frame_ns) = r.ticks.pop_front()?;
        Some(Recorded { tick_ns, frame_ns })
    }

    /// The recorder reported progress `a` (its threads report apart: each topic's newest
    /// counts).
    pub fn recorded(&mut self, a: &RecordAck) {
        if let Some(r) = self.recorder.as_mut() {
            let read = &mut r.read;
            *read = RecordAck {
                header: a.header,
                state_ns: read.state_ns.max(a.state_ns),
                command_ns: read.command_ns.max(a.command_ns),
                markers_ns: read.markers_ns.max(a.markers_ns),
                frame_ack_ns: read.frame_ack_ns.max(a.frame_ack_ns),
            };
        }
    }

    /// The recorder has read what `due` says (or there is none).
    pub fn caught_up(&self, due: Recorded) -> bool {
        self.recorder.as_ref().is_none_or(|r| {
            let a = &r.read;
            a.state_ns >= due.tick_ns
                && a.command_ns >= due.tick_ns
                && a.markers_ns >= due.frame_ns
                && a.frame_ack_ns >= due.frame_ns
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use throwcell_bus::topics::Header;

    fn ready(process: &str) -> CellStatus {
        CellStatus::new(Header::default(), process, ProcessState::Ready).unwrap()
    }

    #[test]
    fn frames_wait_for_vision_and_the_next_part_for_its_outcome() {
        let mut r = Readers::new(false);
        for frame in 1..=FRAMES_AHEAD as u64 {
            assert!(r.frame_room());
            r.frame_sent(frame, 1, frame * 1000, false);
        }
        assert!(!r.frame_room());
        r.frame_acked(&FrameAck {
            frame: 1,
            ..FrameAck::default()
        });
        assert!(r.frame_room());
        r.frame_sent(9, 1, 9000, true);
        assert_eq!(r.outcome_awaited(), Some(1));
        r.outcome_done(1);
        assert_eq!(r.outcome_awaited(), None);
        assert!(r.unacked.is_empty());
        // A vision ready again is waited for only from then on.
        r.frame_sent(10, 2, 10_000, false);
        assert!(!r.announced(&ready("vision")));
        assert!(r.unacked.is_empty());
    }

    #[test]
    fn ticks_wait_for_a_recorder_at_most_a_few_ticks_behind() {
        let mut r = Readers::new(true);
        for k in 1..=TICKS_AHEAD as u64 {
            assert_eq!(r.tick(k * 1000), None);
        }
        r.frame_sent(1, 1, 1500, false);
        let due = r.tick(5000).unwrap();
        assert_eq!(
            due,
            Recorded {
                tick_ns: 1000,
                frame_ns: 0
            }
        );
        assert!(!r.caught_up(due));
        let ack = |state_ns, command_ns| RecordAck {
            state_ns,
            command_ns,
            ..RecordAck::default()
        };
        // The recorder's threads report apart: the newest of each counts.
        r.recorded(&ack(1000, 0));
        r.recorded(&ack(0, 1000));
        assert!(r.caught_up(due));
        assert!(r.announced(&ready("record")));
        assert_eq!(r.tick(6000), None);
        assert!(Readers::new(false).tick(1000).is_none());
    }
}
