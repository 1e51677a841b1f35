//! # throwcell-schedule — which goal each part is thrown to
//!
//! [`ThrowList`] is the simplest schedule: a fixed list of goals, one per arriving part, each
//! thrown once (repeating one goal N times measures the cell's repeatability). It keeps the
//! journal of every part — assigned, thrown, measured — so that none is lost or thrown twice.
//!
//! [`SortRun`] is the sortation scenario's (section VI-C): a [`Layout`] of part kinds and
//! pallets with nests; each arriving part gets the first free nest of its kind
//! ([`Occupancy`]), a φ that its kind's symmetry turns into the reachable band
//! ([`equivalent_in_band`]) and the ẏ whose predicted flight best clears the pallets and the
//! parts already placed ([`choose_y_dot`], with [`clearance`] sweeping the part's polygon along
//! the flight, and [`Curves`] sampling flights from the cell's flight model, eq 11). Every
//! decision is an [`Event`], one JSON line of the journal, and [`SortRun::replay`] rebuilds the
//! run from them after a crash. [`Sorter`] makes the sort's decisions part by part over a
//! [`SortRun`], with the landing curves and flights it predicts cached for the run, and aims
//! each throw with what the throws before taught. Pure bookkeeping and geometry; the scheduler
//! process wires it to the bus and keeps the journal file.

mod clearance;
mod geometry;
mod journal;
mod layout;
mod learning;
mod nests;
mod outstanding;
mod predictor;
mod schedule;
mod sort;
mod sorter;
mod symmetry;
mod throw_list;
mod y_dot;

pub use clearance::{clearance, Clearance, ClearanceError, ClearanceOptions, Obstacle, Owner, PoseAt};
pub use geometry::{check_simple, rest_height, segments_intersect, PolygonError};
pub use journal::{parse_journal, Event, JournalError, Reason};
pub use layout::{Layout, LayoutError, Nest, Pallet, PartKind};
pub use learning::Learning;
pub use nests::{NestError, NestState, Occupancy};
pub use outstanding::{Answer, Outstanding};
pub use predictor::{descent_angle, sample_flight, Curves};
pub use schedule::{Action, Level, Note, Reply, Request, Routing, Schedule};
pub use sort::{nest_goal, Fate, SortError, SortRun, SortSettings, Stage, Summary};
pub use sorter::{PredictionOptions, Presented, Sorter};
pub use symmetry::{equivalent_in_band, SymmetryError};
pub use throw_list::{PartState, ThrowList};
pub use y_dot::{choose_y_dot, Preference, Scene, YDotCandidates, YDotChoice, YDotError};
