//! The sending end of a topic.

use core::cell::RefCell;
use iceoryx2::port::backpressure_strategy::BackpressureStrategy;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher as Port;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::port::{BackpressureAction, BackpressureInfo, SendError};
use iceoryx2::prelude::*;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::{stop, BusError, Delivery, Topic, DELIVERY_TIMEOUT};

/// Sends samples of topic `T` and wakes the subscribers that block on it.
///
/// On a lossless topic a send waits while a subscriber's buffer is full, up to
/// [`DELIVERY_TIMEOUT`] (or until a stop is requested); on the other topics it never waits.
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
}

impl<T: Topic> Publisher<T> {
    pub(crate) fn new(
        topic: publish_subscribe::PortFactory<ipc::Service, T, ()>,
        wake: &event::PortFactory<ipc::Service>,
    ) -> Result<Self, BusError> {
        let builder = topic.publisher_builder().max_loaned_samples(1);
        let builder = match T::DELIVERY {
            Delivery::Lossless => builder
                .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
                .set_backpressure_handler(give_up_after_timeout),
            Delivery::LatestWins => builder.backpressure_strategy(BackpressureStrategy::DiscardData),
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
    /// number of subscribers that received it.
    ///
    /// [`BusError::Undelivered`]: on a lossless topic, a subscriber whose buffer stayed full for
    /// [`DELIVERY_TIMEOUT`] misses this sample; all others have it and were woken.
    pub fn send(&self, sample: &T) -> Result<usize, BusError> {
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
        self.port
            .update_connections()
            .map_err(|source| BusError::Connect { topic: T::NAME, source })?;
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|source| BusError::Notify { topic: T::NAME, source })
    }
}

/// Keeps retrying a delivery to a full subscriber until [`DELIVERY_TIMEOUT`] or a stop request,
/// then skips that subscriber and makes the send fail.
fn give_up_after_timeout(info: &BackpressureInfo) -> BackpressureAction {
    if info.elapsed_time >= DELIVERY_TIMEOUT || stop::stop_requested() {
        BackpressureAction::DiscardDataAndFail
    } else {
        BackpressureAction::Retry
    }
}
