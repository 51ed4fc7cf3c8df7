//! The inter-vehicle link: how actors send and receive [`WireMessage`]s.
//!
//! Actors hold an `Arc<dyn Link>` and never know which implementation is behind it: the
//! [`InProcessHub`] here (tests, several vehicles in one process),
//! or the Zenoh link with its durable outbox (its own crate). Sending never blocks on the
//! network: a message is queued and delivered when the peer is reachable.
//! [`Link::send_with_receipt`] also says when the message is durable.

mod in_process;
mod receipt;

pub use in_process::{InProcessHub, InProcessLink};
pub use receipt::{LinkReceipt, LinkReceiptResolver};

use std::sync::Arc;

use glide_messages::{FrameError, VehicleId, WireMessage};
use tokio::sync::{broadcast, mpsc};

/// Where a delivered message sits in its source's numbering on the link: with the source,
/// its identity fleet-wide. Within one (source, epoch, stream) the link delivers messages
/// in rising `seq` and, once a message was applied, a consumer may drop any message whose
/// `seq` is not above the highest it applied (a redelivery or a replay).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DeliveryId {
    /// The source's boot epoch.
    pub epoch: u32,
    /// The link stream's code (one per kind of guarantee; see the link crate).
    pub stream: u8,
    /// The message's number in its stream.
    pub seq: u64,
}

/// A message that arrived from another vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Delivery {
    /// The vehicle that sent it.
    pub from: VehicleId,
    /// What it sent.
    pub message: WireMessage,
    /// Its identity on a link that numbers messages (`None` on the in-process hub).
    pub id: Option<DeliveryId>,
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
    /// The durable outbox's disk quota is full even after evicting what may go: the
    /// message was not queued.
    #[error("outbox quota full: {used} of {limit} bytes used, {needed} more needed")]
    QuotaFull {
        /// Bytes held.
        used: u64,
        /// The quota.
        limit: u64,
        /// The refused message's sealed size.
        needed: u64,
    },
    /// The durable outbox cannot take writes (a failed commit, a closed store).
    #[error("outbox: {0}")]
    Store(String),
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
    /// Queue `msg` for the other vehicles of the fleet (those it is for). Returns at once.
    fn send(&self, msg: WireMessage) -> Result<(), LinkError>;
    /// Queue `msg` as [`Link::send`] does, with a receipt that resolves once the message is
    /// durable (committed to the outbox; at once on a link without one).
    fn send_with_receipt(&self, msg: WireMessage) -> Result<LinkReceipt, LinkError> {
        self.send(msg).map(|()| LinkReceipt::ready(Ok(())))
    }
    /// Receive every message that arrives from now on; a link that journals what it was
    /// delivered first replays its never-drop messages (each with its [`DeliveryId`]).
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
    rx: Source,
    lagged: u64,
}

/// Where a subscription's messages come from.
#[derive(Debug)]
enum Source {
    /// A shared ring: a subscriber that falls behind misses messages (counted).
    Ring(broadcast::Receiver<Delivery>),
    /// A queue of its own: nothing is missed.
    Queue(mpsc::UnboundedReceiver<Delivery>),
}

impl Subscription {
    pub(crate) fn new(rx: broadcast::Receiver<Delivery>) -> Self {
        Self { rx: Source::Ring(rx), lagged: 0 }
    }

    /// A subscription fed through a queue of its own (a link that must not lose what it
    /// delivers to a slow subscriber); it ends when every sender is dropped.
    pub fn from_queue(rx: mpsc::UnboundedReceiver<Delivery>) -> Self {
        Self { rx: Source::Queue(rx), lagged: 0 }
    }

    /// The next message; `None` once the link is closed.
    pub async fn recv(&mut self) -> Option<Delivery> {
        loop {
            let rx = match &mut self.rx {
                Source::Queue(rx) => return rx.recv().await,
                Source::Ring(rx) => rx,
            };
            match rx.recv().await {
                Ok(d) => return Some(d),
                Err(broadcast::error::RecvError::Lagged(n)) => self.note_lag(n),
                Err(broadcast::error::RecvError::Closed) => return None,
            }
        }
    }

    /// The next message if one is waiting.
    pub fn try_recv(&mut self) -> Option<Delivery> {
        loop {
            let rx = match &mut self.rx {
                Source::Queue(rx) => return rx.try_recv().ok(),
                Source::Ring(rx) => rx,
            };
            match rx.try_recv() {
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
