//! The sending end of a topic.

use core::cell::{Cell, RefCell};
use iceoryx2::port::backpressure_strategy::BackpressureStrategy;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher as Port;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::port::{BackpressureAction, BackpressureInfo, SendError};
use iceoryx2::prelude::*;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use std::collections::HashSet;
use std::sync::{Arc, Mutex};

use crate::subscriber::ONLOOKER;
use crate::{stop, BusError, Delivery, Topic, DELIVERY_TIMEOUT};

/// Subscriber port ids of a topic's onlookers, which a lossless publisher does not wait for.
type Onlookers = Arc<Mutex<HashSet<u128>>>;

/// Sends samples of topic `T` and wakes the subscribers that block on it.
///
/// On a lossless topic a send waits while a subscriber's buffer is full, up to
/// [`DELIVERY_TIMEOUT`] (or until a stop is requested), unless the subscriber is an
/// [onlooker](crate::Bus::onlooker), which then misses the sample; on the other topics it never
/// waits.
///
/// The shared-memory sample of the next send is loaned, and its memory written, right after
/// each send, while the peers work: reclaiming the samples that subscribers handed back and
/// taking the sample's cache lines from the core that last read them stay off the path from
/// sending to the peer's answer.
#[derive(Debug)]
pub struct Publisher<T: Topic> {
    topic: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    port: Port<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    next: RefCell<Option<SampleMut<ipc::Service, T, ()>>>,
    /// Lossless topics: the onlookers among the subscribers.
    onlookers: Option<Onlookers>,
    /// Samples sent: the last sequence number given.
    sent: Cell<u64>,
}

impl<T: Topic> Publisher<T> {
    pub(crate) fn new(
        topic: publish_subscribe::PortFactory<ipc::Service, T, ()>,
        wake: &event::PortFactory<ipc::Service>,
    ) -> Result<Self, BusError> {
        let builder = topic.publisher_builder().max_loaned_samples(1);
        let onlookers: Option<Onlookers> = match T::DELIVERY {
            Delivery::Lossless => Some(Arc::default()),
            Delivery::LatestWins => None,
        };
        let builder = match &onlookers {
            Some(set) => {
                let set = set.clone();
                builder
                    .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
                    .set_backpressure_handler(move |info: &BackpressureInfo| backpressure(&set, info))
            }
            None => builder.backpressure_strategy(BackpressureStrategy::DiscardData),
        };
        let port = builder
            .create()
            .map_err(|source| BusError::CreatePublisher { topic: T::NAME, source })?;
        // Creating the notifier wakes the topic's sleeping subscribers, which then attach to
        // the new publisher.
        let notifier = wake
            .notifier_builder()
            .create()
            .map_err(|source| BusError::CreateNotifier { topic: T::NAME, source })?;
        let publisher = Publisher {
            topic,
            port,
            notifier,
            next: RefCell::new(None),
            onlookers,
            sent: Cell::new(0),
        };
        publisher.update_connections()?;
        publisher.loan_next();
        Ok(publisher)
    }

    /// Subscribers the topic has now, in all processes of the cell.
    pub fn subscribers(&self) -> usize {
        self.topic.dynamic_config().number_of_subscribers()
    }

    /// Sends a copy of `sample` to every subscriber, then wakes the blocking ones. Returns the
    /// number of subscribers that received it. The copy's `header.seq` is this publisher's
    /// count of samples sent, from 1: its readers refuse a number they had from it before.
    ///
    /// [`BusError::Undelivered`]: on a lossless topic, a subscriber whose buffer stayed full for
    /// [`DELIVERY_TIMEOUT`] misses this sample; all others have it and were woken.
    pub fn send(&self, sample: &T) -> Result<usize, BusError> {
        let mut numbered = *sample;
        self.sent.set(self.sent.get() + 1);
        numbered.header_mut().seq = self.sent.get();
        self.send_as_is(&numbered)
    }

    /// [`send`](Self::send) with the sequence number `sample` carries, for tools that replay
    /// or test what readers do with numbers out of order.
    pub fn send_as_is(&self, sample: &T) -> Result<usize, BusError> {
        self.find_onlookers();
        let loaned = self.next.borrow_mut().take();
        let sent = match loaned {
            Some(mut next) => {
                *next.payload_mut() = *sample;
                next.send()
            }
            None => self.port.send_copy(*sample),
        };
        let woken = self.notifier.notify();
        self.loan_next();
        let reached = sent.map_err(|source| match source {
            SendError::UnableToDeliver => BusError::Undelivered { topic: T::NAME },
            source => BusError::Send { topic: T::NAME, source },
        })?;
        woken.map_err(|source| BusError::Notify { topic: T::NAME, source })?;
        Ok(reached)
    }

    /// Loans the sample of the next send and writes it once. When no sample can be had now
    /// (every one is still held by subscribers), the next send loans its own and reports what
    /// stops it.
    fn loan_next(&self) {
        *self.next.borrow_mut() = self
            .port
            .loan_uninit()
            .ok()
            .map(|uninit| uninit.write_payload(T::default()));
    }

    /// Connects subscribers that appeared since the last send, hands them the topic's recent
    /// samples and wakes them. Sending does this too; a publisher that sends rarely calls it
    /// periodically so that late subscribers get the recent samples without waiting for the
    /// next send.
    pub fn update_connections(&self) -> Result<(), BusError> {
        self.find_onlookers();
        self.port
            .update_connections()
            .map_err(|source| BusError::Connect { topic: T::NAME, source })?;
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|source| BusError::Notify { topic: T::NAME, source })
    }
}

impl<T: Topic> Publisher<T> {
    /// Lossless topics, which carry a few samples a part: looks the onlookers up before each
    /// send (a read of the topic's shared memory).
    fn find_onlookers(&self) {
        let Some(Ok(mut set)) = self.onlookers.as_ref().map(|s| s.lock()) else {
            return;
        };
        set.clear();
        self.topic.dynamic_config().list_subscribers(|s| {
            if s.subscriber_name.as_str() == ONLOOKER {
                set.insert(s.subscriber_id.value());
            }
            CallbackProgression::Continue
        });
    }
}

/// A full subscriber of a lossless topic: an onlooker misses the sample at once; for any other
/// the delivery is retried until [`DELIVERY_TIMEOUT`] or a stop request, then that subscriber
/// is skipped and the send fails.
fn backpressure(onlookers: &Mutex<HashSet<u128>>, info: &BackpressureInfo) -> BackpressureAction {
    if onlookers.lock().is_ok_and(|set| set.contains(&info.receiver_port_id)) {
        return BackpressureAction::DiscardData;
    }
    if info.elapsed_time >= DELIVERY_TIMEOUT || stop::stop_requested() {
        BackpressureAction::DiscardDataAndFail
    } else {
        BackpressureAction::Retry
    }
}
