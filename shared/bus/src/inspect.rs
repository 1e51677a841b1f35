//! Who is on a topic: the publishers and subscribers of a cell's topic, for operator tools.

use std::collections::HashMap;

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;

use crate::{Bus, BusError, Topic};

/// The process a port belongs to.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct PortOwner {
    /// The node's name (the process's role: `sim`, `servo`, `echo`, …); empty when unknown.
    pub node: String,
    /// The owning process's id; 0 when unknown.
    pub pid: i32,
}

/// The ports a topic has now, in all processes of the cell.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TopicPeers {
    pub publishers: Vec<PortOwner>,
    pub subscribers: Vec<PortOwner>,
}

impl Bus {
    /// The publishers and subscribers of topic `T`; `None` when no process has the topic open.
    /// Opens the topic without creating it and without any port, so the cell does not notice.
    pub fn peers<T: Topic>(&self) -> Result<Option<TopicPeers>, BusError> {
        let name = ServiceName::new(T::NAME).map_err(|_| BusError::InvalidTopic(T::NAME.to_owned()))?;
        let topic = match self.node.service_builder(&name).publish_subscribe::<T>().open() {
            Ok(topic) => topic,
            Err(PublishSubscribeOpenError::DoesNotExist) => return Ok(None),
            Err(source) => return Err(BusError::Inspect { topic: T::NAME, source }),
        };
        let nodes = self.node_names();
        let owner = |id: &UniqueNodeId| {
            nodes.get(id).cloned().unwrap_or(PortOwner {
                node: String::new(),
                pid: 0,
            })
        };
        let mut peers = TopicPeers::default();
        let dynamic = topic.dynamic_config();
        dynamic.list_publishers(|p| {
            peers.publishers.push(owner(&p.node_id));
            CallbackProgression::Continue
        });
        dynamic.list_subscribers(|s| {
            peers.subscribers.push(owner(&s.node_id));
            CallbackProgression::Continue
        });
        peers.publishers.sort();
        peers.subscribers.sort();
        Ok(Some(peers))
    }

    /// The live nodes of the cell by id.
    fn node_names(&self) -> HashMap<UniqueNodeId, PortOwner> {
        let mut names = HashMap::new();
        let _ = Node::<ipc::Service>::list(self.node.config(), |state| {
            if let NodeState::Alive(view) = &state {
                if let Some(details) = view.details() {
                    names.insert(
                        *view.id(),
                        PortOwner {
                            node: details.name().as_str().to_owned(),
                            pid: details.process_id().value(),
                        },
                    );
                }
            }
            CallbackProgression::Continue
        });
        names
    }
}
