//! # throwcell-foxglove — a cell in Foxglove
//!
//! Turns the cell's bus samples into Foxglove messages, for a live view of a running cell
//! (`throwcell-foxglove`, a WebSocket server) and for recordings Foxglove opens
//! (`throwcell-foxglove-export`, `RUN_DIR/foxglove.mcap`). Both log through one [`Bridge`],
//! so they carry the same channels with the same schemas:
//!
//! - `/scene` (`foxglove.SceneUpdate`) and `/scene/transforms` (`foxglove.FrameTransforms`):
//!   the cell in its vertical plane ([`scene`]);
//! - one JSON channel per bus topic, named after it (`/arm/state`, …; [`topics`]), and the
//!   derived `/arm/tracking` and `/throw/errors` ([`derived`]);
//! - `/log` (`foxglove.Log`): every process's log lines ([`logs`]).
//!
//! Everything here is pure but the [`Bridge`]'s logging onto its context's channels; the
//! binaries wire it to the bus, the run directory and the sinks.

pub mod bridge;
pub mod derived;
pub mod draw;
pub mod geometry;
pub mod logs;
pub mod num;
pub mod sample;
pub mod scene;
pub mod topics;

pub use bridge::{channel_topics, Bridge};
pub use geometry::Geometry;
pub use sample::Sample;
