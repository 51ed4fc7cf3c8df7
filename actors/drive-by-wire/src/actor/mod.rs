//! The actor shell: runs the [`crate::core::DriveByWire`] core at the command rate over a
//! [`CanBus`], feeding it the frames, commands and requests that arrived in between.
//!
//! [`spawn_loop`] starts the loop as a tokio task and returns a [`DbwHandle`];
//! [`DriveByWireActor`] is the same loop as a ractor actor for the supervision tree, and
//! [`child`] its child spec in a vehicle's tree (with the brake-hold safe state,
//! [`UgvBrakeHold`]). It must restart with no backoff: while it is down nobody commands the
//! brake.

mod ractor_actor;
mod shell;
mod tree;

pub use ractor_actor::{
    alarm_key, DbwActorMsg, DbwActorState, DriveByWireActor, DriveByWireArgs, FirmwareMemory, ModeObserver,
    SafeStateProbe,
};
pub use shell::{run_loop, DbwExit};
pub use tree::{child, DbwPeerMsg, SharedPacmod, UgvBrakeHold, CHILD_NAME};

use glide_messages::local::ControlCommand;
use tokio::sync::{mpsc, watch};

use crate::bus::CanBus;
use crate::codec::PacmodFrame;
use crate::core::{DbwStatus, DriveByWire, OperatorRequest};

/// What the rest of the vehicle sends the drive-by-wire loop.
#[derive(Debug, Clone, PartialEq)]
pub enum DbwMsg {
    /// The tracking controller's latest command.
    Command(ControlCommand),
    /// An operator's engage / disengage.
    Request(OperatorRequest),
    /// The supervisor's safe state, held while `true`.
    SafeState(bool),
}

/// Talks to a running loop.
#[derive(Debug, Clone)]
pub struct DbwHandle {
    /// Where messages go.
    pub inbox: mpsc::Sender<DbwMsg>,
    /// The latest status, updated every period.
    pub status: watch::Receiver<DbwStatus>,
}

/// Start the loop on the current tokio runtime.
pub fn spawn_loop<B>(bus: B, core: DriveByWire) -> (DbwHandle, tokio::task::JoinHandle<DbwExit>)
where
    B: CanBus + 'static,
    B::Frame: 'static,
{
    let (tx, rx) = mpsc::channel(64);
    let (status_tx, status_rx) = watch::channel(core.status());
    let task = tokio::spawn(run_loop(bus, core, rx, status_tx));
    (DbwHandle { inbox: tx, status: status_rx }, task)
}

/// Convert a bus frame to the codec's, if it is one PACMOD could have sent.
pub(crate) fn to_pacmod<F: embedded_can::Frame>(f: &F) -> Option<PacmodFrame> {
    PacmodFrame::from_frame(f).ok()
}
