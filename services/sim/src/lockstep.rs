//! The cell clock in lock-step: what the simulator waits for before it goes on.
//!
//! The simulator owns the cell clock and holds it while a decision it knows of is being made,
//! so that no decision depends on how fast a process computes:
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
//!
//! In real time none of this waits: the clock is the wall's, and a slow process misses samples
//! of the newest-wins topics (arm state, camera frames) as a real cell's would.

use std::collections::VecDeque;
use std::time::{Duration, Instant};
use throwcell_bus::topics::{ArmState, CameraMarkers, CellStatus, FrameAck, ProcessState, RecordAck, ThrowOutcome};
use throwcell_bus::{Bus, BusError, Subscriber, Topic, WaitStrategy};

/// Camera frames the simulator sends before vision has acknowledged them; fewer than the buffer
/// of `camera/markers` subscribers.
const FRAMES_AHEAD: usize = 4;
const _: () = assert!(FRAMES_AHEAD < CameraMarkers::DELIVERY.buffer());

/// Ticks the simulator steps ahead of the recorder's `record/ack`; each tick sends at most one
/// sample of each fast topic, so none of the recorder's buffers fills.
const TICKS_AHEAD: usize = 4;
const _: () = assert!(TICKS_AHEAD + 2 < ArmState::DELIVERY.buffer());

/// The readers the simulator waits for, and how far they have read.
pub struct Lockstep {
    acks: Subscriber<FrameAck>,
    /// The processes' announcements: a vision or a recorder ready again.
    peers: Subscriber<CellStatus>,
    outcomes: Subscriber<ThrowOutcome>,
    recorder: Option<Recorder>,
    /// Frames sent and not yet acknowledged by vision, with their part.
    unacked: VecDeque<(u64, u64)>,
    /// The part whose flight the camera saw end and whose outcome vision has not sent yet.
    outcome_of: Option<u64>,
}

/// The recorder's progress against what was sent.
struct Recorder {
    acks: Subscriber<RecordAck>,
    /// The newest progress it reported.
    read: RecordAck,
    /// The last ticks: their cell time and the time of the newest camera frame sent up to
    /// them (0: none), ns.
    ticks: VecDeque<(u64, u64)>,
}

impl Lockstep {
    /// Subscribes to vision's progress and outcomes, and to the recorder's progress if there is
    /// a recorder.
    pub fn new(bus: &Bus, wait: WaitStrategy, recorder: bool) -> Result<Lockstep, BusError> {
        Ok(Lockstep {
            acks: bus.subscriber(wait)?,
            peers: bus.subscriber(wait)?,
            outcomes: bus.subscriber(wait)?,
            recorder: match recorder {
                true => Some(Recorder {
                    acks: bus.subscriber(wait)?,
                    read: RecordAck::default(),
                    ticks: VecDeque::with_capacity(TICKS_AHEAD + 1),
                }),
                false => None,
            },
            unacked: VecDeque::new(),
            outcome_of: None,
        })
    }

    /// A camera frame of `part` (with markers, or the end of its flight), number `frame`, cell
    /// time `time_ns`, was sent.
    /// `ends`: it is the empty frame that ends the flight.
    pub fn frame_sent(&mut self, frame: u64, part: u64, time_ns: u64, ends: bool) {
        self.unacked.push_back((frame, part));
        if ends {
            self.outcome_of = Some(part);
        }
        if let Some(tick) = self.recorder.as_mut().and_then(|r| r.ticks.back_mut()) {
            tick.1 = time_ns;
        }
    }

    /// Before the next part: until vision's outcome of the last flight the camera saw.
    pub fn before_part(&mut self, bus: &Bus) -> Result<bool, BusError> {
        let Some(part) = self.outcome_of else {
            return Ok(true);
        };
        let what = || format!("vision's throw/outcome of part {part}");
        let outcomes = &self.outcomes;
        let done = hold(bus, &what, || {
            Ok(outcomes
                .recv_timeout(Duration::from_millis(10))?
                .is_some_and(|o| o.header.throw_id == part))
        })?;
        self.outcome_of = None;
        // Vision is done with that flight: its frames are no longer waited for.
        self.unacked.retain(|&(_, p)| p > part);
        Ok(done)
    }

    /// Before a camera frame: until vision is fewer than [`FRAMES_AHEAD`] frames behind.
    pub fn before_frame(&mut self, bus: &Bus) -> Result<bool, BusError> {
        let what = || "vision's camera/ack".to_string();
        let (acks, peers, unacked, recorder) = (&self.acks, &self.peers, &mut self.unacked, &mut self.recorder);
        hold(bus, &what, || {
            heard(peers, unacked, recorder)?;
            while let Some(a) = acks.try_recv()? {
                unacked.retain(|&(f, _)| f > a.frame);
            }
            if unacked.len() < FRAMES_AHEAD {
                return Ok(true);
            }
            if let Some(a) = acks.recv_timeout(Duration::from_millis(10))? {
                unacked.retain(|&(f, _)| f > a.frame);
            }
            Ok(unacked.len() < FRAMES_AHEAD)
        })
    }

    /// Before the tick at cell time `now_ns`, with a recorder: until it has read everything
    /// the fast topics carried up to [`TICKS_AHEAD`] ticks before.
    pub fn before_tick(&mut self, bus: &Bus, now_ns: u64) -> Result<bool, BusError> {
        if heard(&self.peers, &mut self.unacked, &mut self.recorder)? {
            return Ok(true);
        }
        let Some(r) = &mut self.recorder else {
            return Ok(true);
        };
        let frames_up_to_now = r.ticks.back().map_or(0, |t| t.1);
        r.ticks.push_back((now_ns, frames_up_to_now));
        if r.ticks.len() <= TICKS_AHEAD {
            return Ok(true);
        }
        let Some((tick_ns, frame_ns)) = r.ticks.pop_front() else {
            return Ok(true);
        };
        let caught_up = |a: &RecordAck| {
            a.state_ns >= tick_ns && a.command_ns >= tick_ns && a.markers_ns >= frame_ns && a.frame_ack_ns >= frame_ns
        };
        let what = || format!("the recorder's record/ack of cell time {tick_ns} ns");
        let (peers, unacked, recorder) = (&self.peers, &mut self.unacked, &mut self.recorder);
        hold(bus, &what, || {
            if heard(peers, unacked, recorder)? {
                return Ok(true);
            }
            let Some(Recorder { acks, read, .. }) = recorder.as_mut() else {
                return Ok(true);
            };
            while let Some(a) = acks.try_recv()? {
                *read = newest(read, &a);
            }
            if caught_up(read) {
                return Ok(true);
            }
            if let Some(a) = acks.recv_timeout(Duration::from_millis(10))? {
                *read = newest(read, &a);
            }
            Ok(caught_up(read))
        })
    }
}

/// Takes the processes' announcements: a vision ready again is sent no frame before it, a
/// recorder no sample. Whether a recorder announced itself (its predecessor's progress is then
/// forgotten, and the tick held for it goes on).
fn heard(
    peers: &Subscriber<CellStatus>,
    unacked: &mut VecDeque<(u64, u64)>,
    recorder: &mut Option<Recorder>,
) -> Result<bool, BusError> {
    let mut recorder_ready = false;
    while let Some(s) = peers.try_recv()? {
        match (s.state(), s.process_name()) {
            (Some(ProcessState::Ready), Some("vision")) => unacked.clear(),
            (Some(ProcessState::Ready), Some("record")) => {
                if let Some(r) = recorder.as_mut() {
                    r.ticks.clear();
                    r.read = RecordAck::default();
                    recorder_ready = true;
                }
            }
            _ => {}
        }
    }
    Ok(recorder_ready)
}

/// The later of two progress reports, topic by topic (the recorder's threads report apart).
fn newest(a: &RecordAck, b: &RecordAck) -> RecordAck {
    RecordAck {
        header: b.header,
        state_ns: a.state_ns.max(b.state_ns),
        command_ns: a.command_ns.max(b.command_ns),
        markers_ns: a.markers_ns.max(b.markers_ns),
        frame_ack_ns: a.frame_ack_ns.max(b.frame_ack_ns),
    }
}

/// Polls `poll` until it says done (true) or a stop is requested (false), warning every 2 s of
/// wall time that the cell clock is held for `what`. The wall clock only paces the warning.
pub fn hold(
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
