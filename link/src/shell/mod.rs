//! The link's shell: a Zenoh peer session driving the delivery core, behind the runtime's
//! [`Link`](glide_runtime::link::Link) (feature `shell`).
//!
//! * [`config`]: the vehicle config's `[link]` section.
//! * [`setup`]: everything a vehicle's link starts from, built from its config and the
//!   fleet file (keys loaded with their permissions checked).
//! * [`session`]: the Zenoh peer session, configured explicitly (no discovery, a short
//!   lease, explicit endpoints).
//! * [`keyexpr`]: `glide/<fleet>/<vehicle>/<kind>`; each vehicle subscribes to the frames
//!   addressed to it.
//! * [`routes`]: which vehicles each kind of message is for.
//! * [`ZenohLink`]: the [`Link`](glide_runtime::link::Link); one task per vehicle owns the
//!   [`Endpoint`](crate::Endpoint) and carries out what it returns.
//! * [`report`]: the operator view in `glide status`.
//! * [`raw`]: raw subscriptions (payload bytes to a callback) on a session apart from the
//!   link's, for non-fleet data such as a ROS 2 stack's topics.
//!
//! Every frame is put with congestion control `Drop` (a stalled transport drops, it never
//! blocks or closes): end-to-end delivery is the core's job, so Zenoh's own reliability is
//! only an optimisation here.

mod backlog;
pub mod config;
mod error;
mod fanout;
pub mod keyexpr;
mod link;
pub mod raw;
pub mod report;
pub mod routes;
pub mod session;
pub mod setup;
mod shared;
mod task;
mod wire;

pub use config::{LinkConfig, LinkKind};
pub use error::ShellError;
pub use link::{ZenohLink, PANEL};
pub use raw::{RawSample, RawSession, RawSubscriber};
pub use report::LinkReport;
pub use routes::Routes;
pub use setup::ShellSetup;
pub use shared::{QUOTA_ALARM, STORE_ALARM};
