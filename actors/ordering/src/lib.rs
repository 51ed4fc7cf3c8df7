//! Victim ordering: which victim the ground vehicle drives to first.
//!
//! The core is pure (no runtime, no clock):
//!
//! 1. [`field::DistanceField`] — a 2D Dijkstra travel-time field over the occupancy grid
//!    (8-connected, seconds at the vehicle's top speed, unknown cells traversable, occupied
//!    cells blocked), on preallocated buffers.
//! 2. [`matrix::MatrixBuilder`] — one field from the vehicle and one per victim give the
//!    pairwise shortest-time [`matrix::TimeMatrix`].
//! 3. [`solve::OrderSolver`] — the visiting order minimising the [`config::Objective`]:
//!    exact Held-Karp (open path from the vehicle) up to `exact_max_victims`, nearest
//!    neighbour + 2-opt / or-opt beyond. Victims the vehicle cannot reach are reported in
//!    [`solve::VisitOrder::unreachable`] and excluded from the sequence.
//! 4. [`core::Ordering`] — keeps the current order and the grid path of each of its legs,
//!    and recomputes only when it must: victims added, removed or moved (at once), or new
//!    obstacles within a cell of a leg (at most every `min_recompute_s`). One victim needs
//!    no matrix at all.
//! 5. [`node::OrderingNode`] — the core driven one message at a time with the time it is
//!    handled at: it keeps the latest window, pose, victim list and reached victims and
//!    emits every changed order; the step function the actor shell and the lock-step
//!    simulator both call.
//!
//! [`actor`] is the thin ractor shell around the node (the only module that imports ractor
//! or reads a clock).

#![warn(missing_docs, unreachable_pub)]

#[cfg(feature = "shell")]
pub mod actor;
pub mod config;
pub mod core;
pub mod field;
pub mod matrix;
pub mod node;
pub mod solve;

pub use config::{Objective, OrderingConfig};
pub use core::{matrix_alters_order, Ordering, OrderingCoreState, RecomputeReason};
pub use field::DistanceField;
pub use matrix::{MatrixBuilder, MatrixError, TimeMatrix};
pub use solve::{Method, OrderSolver, VisitOrder};
