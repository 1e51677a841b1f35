//! The cell clock in lock-step (see [`throwcell_simcell::lockstep`]): the samples of the readers
//! the simulator waits for, and the waits.

use std::time::{Duration, Instant};
use throwcell_bus::topics::{CellStatus, FrameAck, RecordAck, ThrowOutcome};
use throwcell_bus::{Bus, BusError, Subscriber, WaitStrategy};
use throwcell_simcell::lockstep::Readers;

/// The readers the simulator waits for, and how far they have read.
pub struct Lockstep {
    acks: Subscriber<FrameAck>,
    /// The processes' announcements: a vision or a recorder ready again.
    peers: Subscriber<CellStatus>,
    outcomes: Subscriber<ThrowOutcome>,
    records: Option<Subscriber<RecordAck>>,
    readers: Readers,
}

/// How long a hold waits for a sample before it looks again.
const POLL: Duration = Duration::from_millis(10);

impl Lockstep {
    /// Subscribes to vision's progress and outcomes, and to the recorder's progress if there is
    /// a recorder.
    pub fn new(bus: &Bus, wait: WaitStrategy, recorder: bool) -> Result<Lockstep, BusError> {
        Ok(Lockstep {
            acks: bus.subscriber(wait)?,
            peers: bus.subscriber(wait)?,
            outcomes: bus.subscriber(wait)?,
            records: match recorder {
                true => Some(bus.subscriber(wait)?),
                false => None,
            },
            readers: Readers::new(recorder),
        })
    }

    /// A camera frame was sent (see [`Readers::frame_sent`]).
    pub fn frame_sent(&mut self, frame: u64, part: u64, time_ns: u64, ends: bool) {
        self.readers.frame_sent(frame, part, time_ns, ends);
    }

    /// Before the next part: until vision's outcome of the last flight the camera saw.
    pub fn before_part(&mut self, bus: &Bus) -> Result<bool, BusError> {
        let Some(part) = self.readers.outcome_awaited() else {
            return Ok(true);
        };
        let what = || format!("vision's throw/outcome of part {part}");
        let outcomes = &self.outcomes;
        let done = hold(bus, &what, || {
            Ok(outcomes.recv_timeout(POLL)?.is_some_and(|o| o.header.throw_id == part))
        })?;
        self.readers.outcome_done(part);
        Ok(done)
    }

    /// Before a camera frame: until vision is few enough frames behind.
    pub fn before_frame(&mut self, bus: &Bus) -> Result<bool, BusError> {
        let what = || "vision's camera/ack".to_string();
        let (acks, peers, readers) = (&self.acks, &self.peers, &mut self.readers);
        hold(bus, &what, || {
            heard(peers, readers)?;
            while let Some(a) = acks.try_recv()? {
                readers.frame_acked(&a);
            }
            if readers.frame_room() {
                return Ok(true);
            }
            if let Some(a) = acks.recv_timeout(POLL)? {
                readers.frame_acked(&a);
            }
            Ok(readers.frame_room())
        })
    }

    /// Before the tick at cell time `now_ns`, with a recorder: until it has read everything
    /// the fast topics carried a few ticks before.
    pub fn before_tick(&mut self, bus: &Bus, now_ns: u64) -> Result<bool, BusError> {
        if heard(&self.peers, &mut self.readers)? {
            return Ok(true);
        }
        let (Some(due), Some(records)) = (self.readers.tick(now_ns), &self.records) else {
            return Ok(true);
        };
        let what = || format!("the recorder's record/ack of cell time {} ns", due.tick_ns);
        let (peers, readers) = (&self.peers, &mut self.readers);
        hold(bus, &what, || {
            if heard(peers, readers)? {
                return Ok(true);
            }
            while let Some(a) = records.try_recv()? {
                readers.recorded(&a);
            }
            if readers.caught_up(due) {
                return Ok(true);
            }
            if let Some(a) = records.recv_timeout(POLL)? {
                readers.recorded(&a);
            }
            Ok(readers.caught_up(due))
        })
    }
}

/// Takes the processes' announcements; whether a recorder announced itself.
fn heard(peers: &Subscriber<CellStatus>, readers: &mut Readers) -> Result<bool, BusError> {
    let mut recorder_ready = false;
    while let Some(s) = peers.try_recv()? {
        recorder_ready |= readers.announced(&s);
    }
    Ok(recorder_ready)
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
