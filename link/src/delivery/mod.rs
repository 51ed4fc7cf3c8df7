//! The delivery protocol as a sans-IO core.
//!
//! An [`Endpoint`] is one vehicle's side of the link to all its peers. It is a step
//! function: [`Endpoint::handle`] takes the time on this vehicle's monotonic clock and one
//! [`Input`] (bytes that arrived from a peer, a message the outbox made durable, a commit
//! of the receiver's marks that completed, or just the passing of time) and returns the
//! [`Output`]s: frames to put on the wire per peer, messages to deliver, marks to make
//! durable, outbox entries to forget. It reads no clock, does no I/O and draws no random
//! numbers, so the same inputs give the same outputs; a shell (the Zenoh session, or a
//! lock-step test's simulated medium) moves the bytes and calls
//! [`Endpoint::next_deadline`] to know when to call it again.
//!
//! Per (destination, stream) the sender numbers messages from 1 in each boot epoch
//! ([`Composer`]), keeps each until the destination acknowledges it, resends with capped
//! exponential backoff (and at once when a silent peer is heard again), keeps at most a
//! window of frames in flight per stream, and, when more is queued than goes at once,
//! serves streams by [`Priority`](crate::Priority): victims and recovery requests, then
//! the few-message streams, then the map backlog. The receiver deduplicates by a
//! high-water mark per (source, epoch, stream), buffers out-of-order arrivals so each
//! never-drop stream is delivered in order, and acknowledges only what its durable store
//! has committed ([`Output::Persist`] / [`Input::Durable`]).

mod backoff;
mod bucket;
mod clock;
mod compose;
mod counters;
mod endpoint;
mod incoming;
mod outgoing;
mod peer;

pub use bucket::Bandwidth;
pub use compose::{ComposeError, Composer, Prepared};
pub use counters::Counters;
pub use endpoint::{Endpoint, EndpointSetup};

use std::sync::Arc;

use glide_messages::{VehicleId, WireMessage};

use crate::identity::{EntryKey, MessageId, Outgoing};
use crate::stream::Stream;

/// The protocol's tunables.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeliveryConfig {
    /// Most data frames in flight (sent, not acknowledged) per (peer, stream).
    pub window: usize,
    /// The resend timeout before any round trip was measured, microseconds.
    pub initial_rto_us: u64,
    /// The least resend timeout, microseconds.
    pub min_rto_us: u64,
    /// The cap of the backed-off resend timeout, microseconds.
    pub max_rto_us: u64,
    /// A control frame goes to each peer at least this often, microseconds.
    pub keepalive_us: u64,
    /// A peer not heard from this long is taken as gone; when it is heard again, every
    /// frame in flight to it is resent at once.
    pub peer_silence_us: u64,
    /// How far past a never-drop stream's high-water mark arrivals are buffered.
    pub reorder_limit: u64,
    /// Expiring messages per peer held while its clock is not yet bounded.
    pub held_limit: usize,
    /// The radio bandwidth cap per peer; `None`: no cap.
    pub bandwidth: Option<Bandwidth>,
}

impl Default for DeliveryConfig {
    fn default() -> Self {
        Self {
            window: 64,
            initial_rto_us: 200_000,
            min_rto_us: 10_000,
            max_rto_us: 2_000_000,
            keepalive_us: 250_000,
            peer_silence_us: 1_000_000,
            reorder_limit: 1024,
            held_limit: 16,
            bandwidth: None,
        }
    }
}

/// A receiver's durable high-water mark of one (source, epoch, stream).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Mark {
    /// The sending vehicle.
    pub source: VehicleId,
    /// Its boot epoch.
    pub epoch: u32,
    /// The stream.
    pub stream: Stream,
    /// Every sequence number up to this one is consumed (never-drop: delivered in order;
    /// latest-only and expiring: this is the newest taken).
    pub hwm: u64,
}

/// A source's floor: its frames from boots older than `epoch` are replays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Floor {
    /// The sending vehicle.
    pub source: VehicleId,
    /// Its oldest boot epoch still sending.
    pub epoch: u32,
}

/// What a vehicle's durable store held when the endpoint started.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Restored {
    /// Outbox entries not yet acknowledged, in any order.
    pub outbox: Vec<Outgoing>,
    /// The receiver's high-water marks.
    pub marks: Vec<Mark>,
    /// The receiver's floors.
    pub floors: Vec<Floor>,
}

/// Marks to commit durably before the endpoint acknowledges them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Persist {
    /// Answer [`Input::Durable`] with this once committed; commits complete in token order,
    /// and a token says every earlier one is durable too.
    pub token: u64,
    /// High-water marks to store (each only ever rises).
    pub marks: Vec<Mark>,
    /// Floors to store (each only ever rises); marks of older epochs can go.
    pub floors: Vec<Floor>,
}

/// A message for this vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Delivered {
    /// Its identity: who sent it, in which boot, stream and number.
    pub id: MessageId,
    /// The message.
    pub message: WireMessage,
}

/// One step's input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Input<'a> {
    /// Bytes that arrived from the transport.
    Received(&'a [u8]),
    /// A message the outbox made durable: send it.
    Queued(Outgoing),
    /// An entry the outbox evicted (its quota): stop sending it.
    Withdrawn(EntryKey),
    /// Every [`Persist`] up to this token is durable.
    Durable(u64),
    /// Nothing but the passing of time.
    Tick,
}

/// One step's output.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// Put these bytes on the wire to `to`.
    Transmit {
        /// The peer.
        to: VehicleId,
        /// A whole link frame.
        frame: Arc<[u8]>,
    },
    /// A message for this vehicle's cores.
    Deliver(Delivered),
    /// Commit these marks, then answer with [`Input::Durable`].
    Persist(Persist),
    /// The destination has every entry up to `cumulative` of (`stream`, `epoch`): the
    /// outbox may delete them.
    Acknowledged {
        /// The peer that acknowledged.
        dest: VehicleId,
        /// The stream.
        stream: Stream,
        /// This vehicle's boot epoch the entries belong to.
        epoch: u32,
        /// The cumulative sequence number.
        cumulative: u64,
    },
    /// An expiring entry outlived its lifetime unsent or unacknowledged: the outbox may
    /// delete it.
    Expired(EntryKey),
}
