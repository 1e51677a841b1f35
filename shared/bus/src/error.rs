//! Why a bus operation failed.

use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::listener::{ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::{NotifierCreateError, NotifierNotifyError};
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::port::update_connections::ConnectionFailure;
use iceoryx2::port::{ReceiveError, SendError};
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::{PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError};

/// A failed bus operation. Topic names say which service was involved.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// The cell name cannot serve as the bus prefix.
    #[error("cell name {name:?} is not usable as bus prefix: {why}")]
    InvalidPrefix { name: String, why: &'static str },
    /// A file of the cell could not be made owner-only.
    #[error("cannot make {path} owner-only: {source}")]
    Permissions {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// The node name is empty, too long or has characters iceoryx2 refuses.
    #[error("node name {0:?} is not valid")]
    InvalidNodeName(String),
    /// A topic name that iceoryx2 refuses as a service name.
    #[error("{0}: not a valid service name")]
    InvalidTopic(String),
    /// The process could not join the bus.
    #[error("cannot create the bus node: {0}")]
    Node(#[source] NodeCreationFailure),
    /// The cell's nodes could not be listed.
    #[error("cannot list the cell's nodes: {0}")]
    ListNodes(#[source] iceoryx2::node::NodeListFailure),
    /// The topic's service exists with other settings (another layout or delivery) or could not
    /// be created.
    #[error("{topic}: cannot open the topic: {source}")]
    OpenTopic {
        topic: &'static str,
        #[source]
        source: PublishSubscribeOpenOrCreateError,
    },
    /// The topic exists but could not be opened to look at its ports.
    #[error("{topic}: cannot inspect the topic: {source}")]
    Inspect {
        topic: &'static str,
        #[source]
        source: PublishSubscribeOpenError,
    },
    /// The topic's wake-up event service could not be opened.
    #[error("{topic}: cannot open the wake-up event: {source}")]
    OpenEvent {
        topic: &'static str,
        #[source]
        source: EventOpenOrCreateError,
    },
    /// No publisher port (e.g. the topic's publisher limit is reached).
    #[error("{topic}: cannot create a publisher: {source}")]
    CreatePublisher {
        topic: &'static str,
        #[source]
        source: PublisherCreateError,
    },
    /// No subscriber port (e.g. the topic's subscriber limit is reached).
    #[error("{topic}: cannot create a subscriber: {source}")]
    CreateSubscriber {
        topic: &'static str,
        #[source]
        source: SubscriberCreateError,
    },
    /// No notifier port for the topic's wake-up event.
    #[error("{topic}: cannot create a notifier: {source}")]
    CreateNotifier {
        topic: &'static str,
        #[source]
        source: NotifierCreateError,
    },
    /// No listener port for the topic's wake-up event.
    #[error("{topic}: cannot create a listener: {source}")]
    CreateListener {
        topic: &'static str,
        #[source]
        source: ListenerCreateError,
    },
    /// A lossless sample could not be handed to at least one subscriber within
    /// [`DELIVERY_TIMEOUT`](crate::DELIVERY_TIMEOUT); every other subscriber has it.
    #[error("{topic}: a subscriber took no sample within the delivery timeout; it missed this one")]
    Undelivered { topic: &'static str },
    /// Sending failed.
    #[error("{topic}: send failed: {source}")]
    Send {
        topic: &'static str,
        #[source]
        source: SendError,
    },
    /// Connecting to new subscribers failed.
    #[error("{topic}: updating connections failed: {source}")]
    Connect {
        topic: &'static str,
        #[source]
        source: ConnectionFailure,
    },
    /// The wake-up after a send failed (the sample itself was sent).
    #[error("{topic}: wake-up notification failed: {source}")]
    Notify {
        topic: &'static str,
        #[source]
        source: NotifierNotifyError,
    },
    /// Receiving failed.
    #[error("{topic}: receive failed: {source}")]
    Receive {
        topic: &'static str,
        #[source]
        source: ReceiveError,
    },
    /// Waiting for the topic's wake-up event failed.
    #[error("{topic}: waiting failed: {source}")]
    Wait {
        topic: &'static str,
        #[source]
        source: ListenerWaitError,
    },
    /// SIGINT or SIGTERM arrived (see [`stop_requested`](crate::stop_requested)); the process
    /// shall wind down.
    #[error("termination requested (SIGINT/SIGTERM)")]
    StopRequested,
}
