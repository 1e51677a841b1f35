//! A process's membership in one cell's bus: an iceoryx2 node whose configuration is built in
//! code from the cell's name.

use core::time::Duration;

use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::subscriber::Screen;
use crate::subscriber::HELD_SAMPLES;
use crate::topics::{CellStatus, Header, ProcessState};
use crate::{check_cell_name, stop, BadSamples, BusError, Publisher, Subscriber, Topic, WaitStrategy};

/// Onlookers ([`Bus::onlooker`]) a topic admits at once besides the cell's own subscribers:
/// operator tools, bridges and readers in other languages listening in.
pub const MAX_ONLOOKERS: usize = 16;
/// Subscribers a topic admits at once: [`MAX_ONLOOKERS`] and the cell's own (at most 5 on one
/// topic, `throw/started`, with the recorder's; the rest is room for the port of a restarted
/// process that is not yet cleaned up).
pub const MAX_SUBSCRIBERS: usize = MAX_ONLOOKERS + 8;
/// Nodes (processes, or buses within one process) that may open a topic at once: the cell's
/// processes, the recorder and [`MAX_ONLOOKERS`] tools, each in a process of its own.
pub const MAX_NODES: usize = 32;
/// How long a publisher of a lossless topic waits for a full subscriber before that subscriber
/// misses the sample and [`Publisher::send`] reports [`BusError::Undelivered`].
pub const DELIVERY_TIMEOUT: Duration = Duration::from_secs(1);

/// Event id a new publisher's notifier sends, so that sleeping subscribers attach to it.
pub const NOTIFIER_CREATED: usize = 1;

/// One process's node on the bus of one cell.
///
/// Every file iceoryx2 makes for the bus (shared memory, sockets, node records) starts with the
/// prefix `tc_<cell>_`, so two cells on one host never see each other. Resources left by
/// processes that died are cleaned up when a node is created, when a topic is opened and when a
/// node goes away.
#[derive(Debug)]
pub struct Bus {
    pub(crate) node: Node<ipc::Service>,
    cell: String,
    bad: BadSamples,
    /// `cell/status`, opened by the first [`announce`](Bus::announce).
    status: std::cell::OnceCell<Publisher<CellStatus>>,
}

impl Bus {
    /// Joins the bus of cell `cell` (see [`check_cell_name`]) as node `node_name` (not empty).
    ///
    /// The iceoryx2 configuration is built here, so no configuration file is looked up (and no
    /// warning about a missing one is printed). Installs iceoryx2's SIGINT/SIGTERM handler: see
    /// [`stop_requested`](crate::stop_requested).
    pub fn open(cell: &str, node_name: &str) -> Result<Bus, BusError> {
        let config = config_for(cell)?;
        let invalid_name = || BusError::InvalidNodeName(node_name.to_owned());
        if node_name.is_empty() {
            return Err(invalid_name());
        }
        let name = NodeName::new(node_name).map_err(|_| invalid_name())?;
        stop::install_handler();
        let node = NodeBuilder::new()
            .name(&name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<ipc::Service>()
            .map_err(BusError::Node)?;
        restrict_to_owner(cell)?;
        Ok(Bus {
            node,
            cell: cell.to_owned(),
            bad: BadSamples::default(),
            status: std::cell::OnceCell::new(),
        })
    }

    /// The cell's name this bus belongs to.
    pub fn cell(&self) -> &str {
        &self.cell
    }

    /// This node's name.
    pub fn node_name(&self) -> &str {
        self.node.name().as_str()
    }

    /// Whether SIGINT or SIGTERM asked this process to stop; see
    /// [`stop_requested`](crate::stop_requested).
    pub fn stop_requested(&self) -> bool {
        stop::stop_requested()
    }

    /// A publisher on topic `T`; it wakes blocking subscribers after every send.
    pub fn publisher<T: Topic>(&self) -> Result<Publisher<T>, BusError> {
        Publisher::new(self.topic::<T>()?, &self.wake_event::<T>()?)
    }

    /// A subscriber on topic `T` that waits with `strategy`. It receives the topic's recent
    /// samples sent before it connected (lossless topics: up to 16, others: the newest), once a
    /// publisher sends again or calls [`Publisher::update_connections`]. It hands on only
    /// samples that pass their topic's check and come in their publisher's order; the others
    /// are counted in [`bad_samples`](Self::bad_samples) and logged.
    pub fn subscriber<T: Topic>(&self, strategy: WaitStrategy) -> Result<Subscriber<T>, BusError> {
        let event = match strategy.blocks() {
            true => Some(self.wake_event::<T>()?),
            false => None,
        };
        let screen = Screen::new(self.bad.clone(), self.node_name());
        Subscriber::new(self.topic::<T>()?, event.as_ref(), strategy, Some(screen))
    }

    /// Announces on `cell/status` that this process (named as its node, at most 16 bytes) is
    /// in `state`.
    pub fn announce(&self, state: ProcessState) -> Result<(), BusError> {
        let status = match self.status.get() {
            Some(p) => p,
            None => {
                let p = self.publisher::<CellStatus>()?;
                self.status.get_or_init(|| p)
            }
        };
        let name = self.node_name();
        let sample = CellStatus::new(Header::default(), name, state)
            .ok_or_else(|| BusError::InvalidNodeName(name.to_owned()))?;
        status.send(&sample).map(drop)
    }

    /// The samples this node's subscribers refused so far, by topic.
    pub fn bad_samples(&self) -> &BadSamples {
        &self.bad
    }

    /// A subscriber on topic `T` that the cell never waits for, for operator tools: where a
    /// cell's subscriber on a lossless topic makes a publisher wait while its buffer is full,
    /// an onlooker whose buffer is full misses the sample. It hands on every sample as it came,
    /// bad ones too, for the tool to show. Otherwise it is a [`subscriber`](Bus::subscriber).
    pub fn onlooker<T: Topic>(&self, strategy: WaitStrategy) -> Result<Subscriber<T>, BusError> {
        let event = match strategy.blocks() {
            true => Some(self.wake_event::<T>()?),
            false => None,
        };
        Subscriber::new(self.topic::<T>()?, event.as_ref(), strategy, None)
    }

    /// Opens (or creates) the publish-subscribe service of `T` with its delivery settings.
    fn topic<T: Topic>(&self) -> Result<publish_subscribe::PortFactory<ipc::Service, T, ()>, BusError> {
        let name = ServiceName::new(T::NAME).map_err(|_| BusError::InvalidTopic(T::NAME.to_owned()))?;
        let delivery = T::DELIVERY;
        self.node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .enable_safe_overflow(delivery.overwrites())
            .subscriber_max_buffer_size(delivery.buffer())
            .history_size(delivery.history())
            .subscriber_max_borrowed_samples(HELD_SAMPLES)
            .max_publishers(T::MAX_PUBLISHERS)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
            .map_err(|source| BusError::OpenTopic { topic: T::NAME, source })
    }

    /// Opens (or creates) the wake-up event service `<topic>/event` of `T`.
    fn wake_event<T: Topic>(&self) -> Result<event::PortFactory<ipc::Service>, BusError> {
        let event_name = format!("{}/event", T::NAME);
        let name = ServiceName::new(&event_name).map_err(|_| BusError::InvalidTopic(event_name.clone()))?;
        self.node
            .service_builder(&name)
            .event()
            .max_notifiers(T::MAX_PUBLISHERS)
            .max_listeners(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .notifier_created_event(EventId::new(NOTIFIER_CREATED))
            .open_or_create()
            .map_err(|source| BusError::OpenEvent { topic: T::NAME, source })
    }
}

impl Drop for Bus {
    /// Logs what this node's subscribers refused, a line per topic (`event = "bad_samples"`).
    fn drop(&mut self) {
        for (topic, n) in self.bad.counts() {
            tracing::warn!(
                event = "bad_samples",
                reader = self.node_name(),
                topic,
                invalid = n.invalid,
                stale = n.stale,
                repeated = n.repeated,
                "samples refused"
            );
        }
    }
}

/// Connections a subscriber keeps to publishers that have gone while it still had their samples
/// to read or held. Every receive scans these slots, busy or not: iceoryx2's default of 128
/// makes an empty poll cost about 95 ns here instead of about 25 ns. A cell restarts a
/// publisher rarely, and iceoryx2 wants at least one slot per sample a subscriber may hold.
pub const EXPIRED_CONNECTIONS: usize = HELD_SAMPLES;

/// The iceoryx2 configuration of cell `cell`: defaults, the cell's file prefix, cleanup of dead
/// nodes everywhere and a short list of expired connections.
pub(crate) fn config_for(cell: &str) -> Result<Config, BusError> {
    let invalid = |why| BusError::InvalidPrefix {
        name: cell.to_owned(),
        why,
    };
    check_cell_name(cell).map_err(|e| invalid(e.reason()))?;
    let mut config = Config::default();
    config.global.prefix =
        FileName::new(format!("tc_{cell}_").as_bytes()).map_err(|_| invalid("iceoryx2 refuses it as file prefix"))?;
    config.global.node.cleanup_dead_nodes_on_creation = true;
    config.global.node.cleanup_dead_nodes_on_destruction = true;
    config.global.service.cleanup_dead_nodes_on_open = true;
    config.defaults.publish_subscribe.subscriber_expired_connection_buffer = EXPIRED_CONNECTIONS;
    Ok(config)
}

/// Takes group and other access away from every file of cell `cell`. iceoryx2 makes the node
/// counter in shared memory (`…global_mgmt`) readable and writable by every user; a cell's
/// processes all run as its owner, who keeps it. A file gone meanwhile is no error.
fn restrict_to_owner(cell: &str) -> Result<(), BusError> {
    use std::os::unix::fs::PermissionsExt;
    for file in crate::cell_files(cell)? {
        let Ok(meta) = std::fs::metadata(&file) else { continue };
        let mode = meta.permissions().mode();
        if mode & 0o077 != 0 {
            match std::fs::set_permissions(&file, std::fs::Permissions::from_mode(mode & 0o700)) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(BusError::Permissions {
                        path: file.display().to_string(),
                        source: e,
                    })
                }
                _ => {}
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_names_are_checked() {
        assert!(config_for("cell-A1").is_ok());
        for bad in ["", "a/b", "a b", "a_b", "ä", &"x".repeat(25)] {
            assert!(
                matches!(config_for(bad), Err(BusError::InvalidPrefix { .. })),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn prefix_carries_the_cell_name() {
        let config = config_for("north").unwrap();
        assert_eq!(config.global.prefix.as_bytes(), b"tc_north_");
    }
}
