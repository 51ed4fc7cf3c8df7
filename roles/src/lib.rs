//! Each vehicle role's data flow, written once.
//!
//! A role's wiring says which output of which core becomes which input of which other core,
//! with the small transformations between them, as pure code: no actors, channels or clocks.
//! Two executors run it: the live actor tree of `glide run` (one supervised actor per core,
//! each delivery through the receiving actor's stable handle) and the lock-step simulator
//! (`glide sim`, `glide ablation`), so what the simulator measures is the flow the vehicle
//! runs.
//!
//! Every delivery is declared [`Edge::Latest`] (only the newest value matters) or
//! [`Edge::Event`] (every message matters, in order); see [`Edge`].

#![warn(missing_docs, unreachable_pub)]

mod edge;
pub mod lockstep;
pub mod ugv;

pub use edge::Edge;
