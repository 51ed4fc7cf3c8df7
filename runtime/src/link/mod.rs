//! The inter-vehicle link: how actors send and receive [`WireMessage`]s.
//!
//! Actors hold an `Arc<dyn Link>` and never know which implementation is behind it: the
//! [`InProcessHub`] here (tests, several vehicles in one process),
//! or the Zenoh link with its durable outbox (its own crate). Sending never blocks on the
//! network: a message is queued and delivered when the peer is reachable.

mod in_process;

pub use in_process::{InProcessHub, InProcessLink};

use std::sync::Arc;

use glide_messages::{FrameError, VehicleId, WireMessage};
use tokio::sync::broadcast;

/// A message that arrived from another vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Delivery {
    /// The vehicle that sent it.
    pub from: VehicleId,
    /// What it sent.
    pub message: WireMessage,
}

/// Why a message could not be queued.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LinkError {
    /// The message does not fit the wire format.
    #[error("message cannot be framed: {0}")]
    Frame(#[from] FrameError),
    /// The outbox is full: the message was not queued.
    #[error("outbox full ({0} messages queued)")]
    OutboxFull(usize),
    /// The link has been shut down.
    #[error("link closed")]
    Closed,
}

/// Counters a link reports in `glide status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkStats {
    /// Messages handed to the link.
    pub sent: u64,
    /// Messages received from peers.
    pub received: u64,
    /// Messages waiting for a peer to become reachable.
    pub queued: u64,
    /// Received duplicates dropped.
    pub duplicates: u64,
    /// Messages a slow local subscriber missed.
    pub lagged: u64,
}

/// How actors reach the other vehicles.
pub trait Link: Send + Sync + 'static {
    /// This vehicle's id.
    fn vehicle(&self) -> VehicleId;
    /// Queue `msg` for every other vehicle of the fleet.
    fn send(&self, msg: WireMessage) -> Result<(), LinkError>;
    /// Receive every message that arrives from now on.
    fn subscribe(&self) -> Subscription;
    /// Counters.
    fn stats(&self) -> LinkStats;
}

/// A shared link handle.
pub type SharedLink = Arc<dyn Link>;

/// One subscriber's stream of arriving messages; usable from async code (`recv`) and from
/// synchronous code (`try_recv`).
#[derive(Debug)]
pub struct Subscription {
    rx: broadcast::Receiver<Delivery>,
    lagged: u64,
}

impl Subscription {
    pub(crate) fn new(rx: broadcast::Receiver<Delivery>) -> Self {
        Self { rx, lagged: 0 }
    }

    /// The next message; `None` once the link is closed.
    pub async fn recv(&mut self) -> Option<Delivery> {
        loop {
            match self.rx.recv().await {
                Ok(d) => return Some(d),
                Err(broadcast::error::RecvError::Lagged(n)) => self.note_lag(n),
                Err(broadcast::error::RecvError::Closed) => return None,
            }
        }
    }

    /// The next message if one is waiting.
    pub fn try_recv(&mut self) -> Option<Delivery> {
        loop {
            match self.rx.try_recv() {
                Ok(d) => return Some(d),
                Err(broadcast::error::TryRecvError::Lagged(n)) => self.note_lag(n),
                Err(_) => return None,
            }
        }
    }

    /// Messages this subscriber missed because it fell behind.
    pub fn lagged(&self) -> u64 {
        self.lagged
    }

    fn note_lag(&mut self, n: u64) {
        self.lagged += n;
        tracing::warn!(missed = n, "link subscriber fell behind and missed messages");
    }
}
