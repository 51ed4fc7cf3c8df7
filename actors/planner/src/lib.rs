//! The ground vehicle's planner (DESIGN.md §1): a pure core called directly by
//! the lock-step simulator and the benchmarks.
//!
//! - [`Planner`]: A* over (x, y, heading) on the planning window
//!   ([`glide_messages::grid::GridView`]), motion primitives at the minimum turning radius
//!   ([`lattice`]), cost = travel time, heuristic [`HeuristicKind::Combined`] (default) or
//!   [`HeuristicKind::Paper`]. Unknown cells are traversable, occupied ones hard obstacles.
//!   "No path" is [`glide_messages::local::PlanStatus::NoPath`], never a panic.
//! - [`proxy_goal`]: a victim outside the window becomes a point on its boundary.
//! - [`distance_field`]: the 2D Dijkstra field from a goal cell, public for victim ordering;
//!   [`LazyField`]: the same values grown only as far as a search asks (the heuristic's).
//! - [`ReplanRule`]: when to replan, and when not to.
//!
//! [`actor`] is the thin ractor shell (the only module that imports ractor).

#![warn(missing_docs, unreachable_pub)]

#[cfg(feature = "shell")]
pub mod actor;
mod config;
pub mod core;
mod distance_field;
mod heuristic;
#[cfg(feature = "shell")]
pub mod isolated;
pub mod lattice;
mod lazy_field;
mod planner;
mod proxy;
mod replan;
mod state_index;

pub use config::{HeuristicKind, PlannerConfig};
pub use distance_field::{distance_field, DistanceField, DIAGONAL_UNITS, SIDE_UNITS, UNREACHABLE};
pub use heuristic::Heuristic;
pub use lattice::Lattice;
pub use lazy_field::{FieldBound, LazyField};
pub use planner::{Planner, SearchResult, SearchStats};
pub use proxy::{proxy_goal, GoalKind, ProxyGoal};
pub use replan::{nearest_pose, ReplanReason, ReplanRule};
