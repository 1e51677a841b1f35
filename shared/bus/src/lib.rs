//! # throwcell-bus — the cell's bus
//!
//! The processes of a throwing cell (simulator, servo, vision, planner, …) exchange fixed-size
//! samples over iceoryx2 shared memory. Each topic has one `#[repr(C)]` sample type in
//! [`topics`]; a process joins its cell's bus with [`Bus::open`] and opens typed ports:
//!
//! ```no_run
//! use std::time::Duration;
//! use throwcell_bus::{topics::{ArmCommand, ArmState, Header}, Bus, WaitStrategy};
//!
//! let bus = Bus::open("cell-a", "servo")?;
//! let states = bus.subscriber::<ArmState>(WaitStrategy::default())?;
//! let commands = bus.publisher::<ArmCommand>()?;
//! // Only valid samples, in their publisher's order, come out of a cell's subscriber.
//! while let Some(state) = states.recv_timeout(Duration::from_secs(1))? {
//!     let command = ArmCommand { header: Header::new(0, state.header.time_ns, 0), tick: state.tick, ..Default::default() };
//!     commands.send(&command)?;
//! }
//! # Ok::<(), throwcell_bus::BusError>(())
//! ```
//!
//! ## Topics and what may be lost
//!
//! | topic | type | from → to | delivery |
//! | --- | --- | --- | --- |
//! | `arm/state` | [`ArmState`](topics::ArmState) | simulator → servo | newest wins, may drop |
//! | `arm/command` | [`ArmCommand`](topics::ArmCommand) | servo → simulator | newest wins, may drop |
//! | `camera/markers` | [`CameraMarkers`](topics::CameraMarkers) | simulator → vision | newest wins, may drop |
//! | `camera/ack` | [`FrameAck`](topics::FrameAck) | vision → simulator (lock-step) | newest wins, may drop |
//! | `record/ack` | [`RecordAck`](topics::RecordAck) | recorder → simulator (lock-step) | newest wins, may drop |
//! | `cell/status` | [`CellStatus`](topics::CellStatus) | every process | newest wins, may drop |
//! | `conveyor/part` | [`ConveyorPart`](topics::ConveyorPart) | conveyor → cell | lossless |
//! | `conveyor/route` | [`ConveyorRoute`](topics::ConveyorRoute) | scheduler → conveyor | lossless |
//! | `plan/request` | [`PlanRequest`](topics::PlanRequest) | cell → planner | lossless |
//! | `plan/trajectory` | [`PlanTrajectory`](topics::PlanTrajectory) | planner → servo | lossless |
//! | `throw/outcome` | [`ThrowOutcome`](topics::ThrowOutcome) | vision → learning | lossless |
//! | `throw/started` | [`ThrowStarted`](topics::ThrowStarted) | servo → vision, simulator | lossless |
//! | `arm/load` | [`ArmLoad`](topics::ArmLoad) | servo → feeder (simulator) | lossless |
//! | `cell/landing` | [`CellLanding`](topics::CellLanding) | simulator → evaluation | lossless |
//! | `cell/pallet` | [`PalletSwapped`](topics::PalletSwapped) | simulator (the pallet feeder) → scheduler | lossless |
//!
//! *Newest wins* ([`Delivery::LatestWins`]): a subscriber holds 8 samples; when it falls
//! further behind its oldest is overwritten, and a late subscriber gets the newest one.
//! *Lossless* ([`Delivery::Lossless`]): a subscriber holds 64 samples; when full, the publisher
//! waits until there is room (at most [`DELIVERY_TIMEOUT`], after which only that subscriber
//! misses the sample and the send reports [`BusError::Undelivered`]); a late subscriber gets the
//! 16 most recent samples; an [onlooker](Bus::onlooker) (an operator's tool) is never waited
//! for and misses the sample instead. A subscriber attaches to a publisher that appeared after it on its
//! next receive (a sleeping one is woken for that); before, the publisher can get at most 64
//! samples ahead of it, so a process that starts a burst waits until its peers are ready (see
//! [`Subscriber::publishers`]). Every topic admits [`MAX_SUBSCRIBERS`] subscribers (room for
//! [`MAX_ONLOOKERS`] tools listening in) and 4 publishers (`cell/status`: 16).
//!
//! Every publisher numbers its samples (`header.seq`, from 1). A cell's subscriber
//! ([`Bus::subscriber`]) hands on only samples that pass their topic's check and come in their
//! publisher's order; it counts the others by topic in the node's [`BadSamples`] (logged, and
//! logged again as a whole when the [`Bus`] is dropped). A restarted process's publishers are
//! new ports, whose numbers start again. [`Publisher::send_as_is`] keeps a sample's number, for
//! replay and tests; an onlooker sees every sample as it came.
//!
//! [`registry`] lists every topic by name for tools told a topic at run time
//! ([`registry::visit_topic`] runs generic code with the topic's sample type): a new topic is a
//! type in [`topics`] and one line there. [`layout`] describes each sample type's fields (name,
//! offset, size, type, wire enum) from the type's one declaration, for readers outside Rust.
//!
//! ## Waiting
//!
//! A subscriber waits with a [`WaitStrategy`]: spinning, blocking on the topic's wake-up event
//! (`<topic>/event`, notified by the publisher after every send), or spinning briefly and then
//! blocking (the default; see [`WaitStrategy`] for the measurements behind it).
//! [`Subscriber::recv_timeout`] ends with [`BusError::StopRequested`] once SIGINT or SIGTERM
//! arrived; [`stop_requested`] tells the same to loops that do not wait on the bus.
//!
//! ## Cells
//!
//! A cell's name follows [`check_cell_name`] (shared with the configuration's check). [`Bus::open`]
//! builds iceoryx2's configuration in code: all files of a cell carry the prefix
//! `tc_<cell>_`, so two cells on one host are invisible to each other, and the resources of
//! processes that died are cleaned up automatically; [`remove_cell_files`] removes the little
//! that remains once every process of a cell has ended. Samples carry the cell clock
//! ([`topics::Header::time_ns`]), never the host's.

mod bus;
mod cleanup;
mod error;
mod inspect;
pub mod layout;
mod publisher;
mod raw;
pub mod registry;
mod screen;
mod stop;
mod subscriber;
mod topic;
pub mod topics;

pub use bus::{
    Bus, DELIVERY_TIMEOUT, EXPIRED_CONNECTIONS, MAX_NODES, MAX_ONLOOKERS, MAX_SUBSCRIBERS, NOTIFIER_CREATED,
};
pub use cleanup::{cell_files, dead_cells, remove_cell_files, remove_dead_nodes};
pub use error::BusError;
pub use inspect::{PortOwner, TopicPeers};
pub use publisher::Publisher;
pub use raw::RawSample;
pub use screen::{BadCount, BadSamples, Refusal};
pub use stop::{request_stop, stop_requested};
pub use subscriber::{Subscriber, HELD_SAMPLES, ONLOOKER};
pub use throwcell_bus_settings::{check_cell_name, CellNameError, WaitStrategy, DEFAULT_SPIN_US, MAX_CELL_NAME_LEN};
pub use topic::{Delivery, SampleError, Topic};
