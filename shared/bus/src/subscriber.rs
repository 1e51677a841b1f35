//! The receiving end of a topic, with its wait strategy.

use core::cell::RefCell;
use core::time::Duration;
use std::time::Instant;

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::subscriber::Subscriber as Port;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::screen::Order;
use crate::{stop, BadSamples, BusError, Topic, WaitStrategy};

/// Longest single sleep on the wake-up event: a stop request raised on another thread (which
/// does not interrupt this one's sleep) is noticed within this time.
const SLEEP_SLICE: Duration = Duration::from_millis(50);

/// The port name of an onlooker's subscriber (see [`Bus::onlooker`](crate::Bus::onlooker)): the
/// publishers of lossless topics drop a sample for it rather than wait.
pub const ONLOOKER: &str = "onlooker";
/// Polls between two looks at the clock while spinning.
const POLLS_PER_CLOCK: u32 = 8;
/// Polls between two looks at the stop request while spinning (well under 1 ms).
const POLLS_PER_STOP_CHECK: u32 = 256;
/// Polls `Spin` makes without pause (about 1 µs) before it yields between polls: a peer on
/// another core answers within them, one on the same core gets to run soon after.
const SPIN_BUSY_POLLS: u32 = 16;

/// Samples a subscriber keeps borrowed before it hands them back to the publisher, all at once.
/// A hand-back is a write to memory the publisher reads on its next send; batching it spares
/// that send the cache miss on most samples: a round trip between two spinning processes takes
/// 1.9–2.0 µs with 8 and 2.3 µs with 1.
pub const HELD_SAMPLES: usize = 8;

/// Receives samples of topic `T` as copies.
#[derive(Debug)]
pub struct Subscriber<T: Topic> {
    topic: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    port: Port<ipc::Service, T, ()>,
    /// The shared-memory samples last received, handed back to the publisher all at once when
    /// [`HELD_SAMPLES`] are held, on the receive after: that keeps hand-backs off the path
    /// from receiving to answering, and off most of the publisher's sends.
    held: RefCell<Vec<Sample<ipc::Service, T, ()>>>,
    listener: Option<Listener<ipc::Service>>,
    strategy: WaitStrategy,
    /// A cell's subscriber refuses bad samples; an onlooker's has none.
    screen: Option<RefCell<Screen>>,
}

/// A cell subscriber's check of what it receives (see [`crate::screen`]).
#[derive(Debug)]
pub(crate) struct Screen {
    bad: BadSamples,
    reader: String,
    order: Order,
}

impl Screen {
    pub(crate) fn new(bad: BadSamples, reader: &str) -> Screen {
        Screen {
            bad,
            reader: reader.to_owned(),
            order: Order::default(),
        }
    }
}

impl<T: Topic> Subscriber<T> {
    pub(crate) fn new(
        topic: publish_subscribe::PortFactory<ipc::Service, T, ()>,
        wake: Option<&event::PortFactory<ipc::Service>>,
        strategy: WaitStrategy,
        screen: Option<Screen>,
    ) -> Result<Self, BusError> {
        let builder = topic.subscriber_builder();
        let builder = match screen.is_none() {
            true => {
                let name = PortName::new(ONLOOKER).map_err(|_| BusError::InvalidTopic(ONLOOKER.to_owned()))?;
                builder.name(&name)
            }
            false => builder,
        };
        let port = builder
            .create()
            .map_err(|source| BusError::CreateSubscriber { topic: T::NAME, source })?;
        let listener = match wake {
            Some(wake) => Some(
                wake.listener_builder()
                    .create()
                    .map_err(|source| BusError::CreateListener { topic: T::NAME, source })?,
            ),
            None => None,
        };
        Ok(Subscriber {
            topic,
            port,
            held: RefCell::new(Vec::with_capacity(HELD_SAMPLES)),
            listener,
            strategy,
            screen: screen.map(RefCell::new),
        })
    }

    /// The strategy [`recv_timeout`](Self::recv_timeout) waits with.
    pub fn strategy(&self) -> WaitStrategy {
        self.strategy
    }

    /// Publishers the topic has now, in all processes of the cell.
    ///
    /// A subscriber attaches to a new publisher on its next receive (a sleeping one is woken for
    /// that when the publisher is created). Until then a lossless publisher can get 64 samples
    /// ahead of it, no more: a process that must not miss a burst from a starting peer waits
    /// until `publishers()` counts it, calls [`try_recv`](Self::try_recv) once, and only then
    /// announces itself ready on `cell/status`.
    pub fn publishers(&self) -> usize {
        self.topic.dynamic_config().number_of_publishers()
    }

    /// The oldest sample not yet received, without waiting; samples refused on the way (see
    /// [`Bus::subscriber`](crate::Bus::subscriber)) are counted and passed over.
    pub fn try_recv(&self) -> Result<Option<T>, BusError> {
        let mut held = self.held.borrow_mut();
        loop {
            if held.len() >= HELD_SAMPLES {
                held.clear();
            }
            let sample = match self.port.receive() {
                Ok(Some(sample)) => sample,
                Ok(None) => return Ok(None),
                Err(source) => return Err(BusError::Receive { topic: T::NAME, source }),
            };
            let copy = *sample.payload();
            let origin = sample.origin().value();
            held.push(sample);
            let Some(screen) = &self.screen else {
                return Ok(Some(copy));
            };
            let mut screen = screen.borrow_mut();
            match screen.order.admit(origin, &copy) {
                Ok(()) => return Ok(Some(copy)),
                Err(why) => screen.bad.refused(T::NAME, &screen.reader, &why),
            }
        }
    }

    /// Receives and drops every sample that comes within `within`: what a restarted process's
    /// subscriber is handed of the samples sent before it joined (each publisher hands them
    /// over at its next send or [`update_connections`](crate::Publisher::update_connections)).
    /// The samples dropped.
    pub fn pass_over(&self, within: Duration) -> Result<usize, BusError> {
        let end = Instant::now() + within;
        let mut dropped = 0;
        while let Some(left) = end.checked_duration_since(Instant::now()).filter(|d| !d.is_zero()) {
            if self.recv_timeout(left.min(Duration::from_millis(5)))?.is_some() {
                dropped += 1;
            }
        }
        Ok(dropped)
    }

    /// The newest sample not yet received, skipping older ones, without waiting.
    pub fn try_recv_latest(&self) -> Result<Option<T>, BusError> {
        let mut latest = None;
        while let Some(sample) = self.try_recv()? {
            latest = Some(sample);
        }
        Ok(latest)
    }

    /// The oldest sample not yet received, waiting up to `timeout` with the subscriber's
    /// strategy; `Ok(None)` when none arrived in time.
    ///
    /// Fails with [`BusError::StopRequested`] when SIGINT or SIGTERM arrives while waiting.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Option<T>, BusError> {
        if let Some(sample) = self.try_recv()? {
            return Ok(Some(sample));
        }
        let start = Instant::now();
        let deadline = start.checked_add(timeout);
        let (spin_end, listener) = match (self.strategy.spin_us(), &self.listener) {
            (Some(spin_us), Some(listener)) => {
                let spin = Duration::from_micros(u64::from(spin_us));
                (earlier(start.checked_add(spin), deadline), Some(listener))
            }
            _ => (deadline, None),
        };
        if self.strategy != WaitStrategy::Block {
            if let Some(sample) = self.spin_until(spin_end)? {
                return Ok(Some(sample));
            }
        }
        match listener {
            Some(listener) => self.sleep_until(listener, deadline),
            None => Ok(None),
        }
    }

    /// Polls until a sample arrives or `end` (`None`: forever).
    fn spin_until(&self, end: Option<Instant>) -> Result<Option<T>, BusError> {
        let busy_polls = match self.strategy {
            WaitStrategy::Spin => SPIN_BUSY_POLLS,
            _ => 0,
        };
        let mut polls = 0u32;
        loop {
            if let Some(sample) = self.try_recv()? {
                return Ok(Some(sample));
            }
            polls = polls.wrapping_add(1);
            if polls.is_multiple_of(POLLS_PER_CLOCK) && end.is_some_and(|end| Instant::now() >= end) {
                return Ok(None);
            }
            if polls.is_multiple_of(POLLS_PER_STOP_CHECK) && stop::stop_requested() {
                return Err(BusError::StopRequested);
            }
            if polls < busy_polls {
                core::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
    }

    /// Sleeps on the wake-up event until a sample arrives or `deadline` (`None`: forever).
    fn sleep_until(&self, listener: &Listener<ipc::Service>, deadline: Option<Instant>) -> Result<Option<T>, BusError> {
        loop {
            if stop::stop_requested() {
                return Err(BusError::StopRequested);
            }
            let slice = match deadline {
                Some(deadline) => match deadline.checked_duration_since(Instant::now()) {
                    Some(left) if !left.is_zero() => left.min(SLEEP_SLICE),
                    _ => return Ok(None),
                },
                None => SLEEP_SLICE,
            };
            match listener.timed_wait(|_| {}, slice) {
                Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                Err(source) => return Err(BusError::Wait { topic: T::NAME, source }),
            }
            if let Some(sample) = self.try_recv()? {
                return Ok(Some(sample));
            }
        }
    }
}

/// The earlier of two optional instants, where `None` is "never".
fn earlier(a: Option<Instant>, b: Option<Instant>) -> Option<Instant> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}
