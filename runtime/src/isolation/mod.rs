//! Process isolation: an actor hosted in a child process of the supervisor.
//!
//! Native code that may crash (ONNX Runtime inference) runs in its own process: the same
//! `glide` binary, started with the hidden subcommand [`CHILD_SUBCOMMAND`], hosting one
//! [`IsolatedActor`] ([`run_child`]). The supervisor side is an ordinary supervised actor
//! ([`ProcessChildActor`], declared with [`process_child`]) that owns the process and talks
//! to it over two iceoryx2 services, `<prefix>/isolation/<name>/requests` and `…/replies`
//! ([`EnvelopeHeader`] + bytes, woken by their event services). The process's exit —
//! SIGKILL, a segfault, any exit — fails that actor, and the supervisor restarts it (a new
//! process) by its restart type and intensity, like any actor; `glide status` lists it with
//! kind `process`. Bulk data (camera frames) does not go through this channel: the child
//! subscribes to the shm services itself, zero-copy.

mod actor;
mod client;
mod config;
mod envelope;
mod error;
mod host;
mod process;

pub use actor::{failure, fatal, process_child, IsolatedMsg, ProcessChildActor, ProcessChildState};
pub use client::{IsolatedClient, ProcessChildArgs};
pub use config::{IsolationConfig, CHILD_NAME_ENV, CHILD_PREFIX_ENV, CHILD_SUBCOMMAND};
pub use envelope::{EnvelopeHeader, EnvelopeKind};
pub use error::{CallFailure, HostError, SpawnError};
pub use host::{run_child, ChildArgs, IsolatedActor};
pub use process::{ChildCommand, ExitReport, ProcessChild};
