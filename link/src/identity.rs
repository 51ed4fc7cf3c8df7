//! Who sent a message, in which boot, in which stream, with which number.

use std::sync::Arc;

use glide_messages::VehicleId;

use crate::frame::{parse, Frame, FrameError};
use crate::stream::Stream;

/// A message's identity fleet-wide: its source vehicle, the source's boot epoch, the
/// stream and the sequence number in that stream (per destination) in that boot.
///
/// A receiver sees each identity at most once after its dedupe; the cores that apply
/// messages can use it to apply each once across their own restarts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MessageId {
    /// The vehicle that sent it.
    pub source: VehicleId,
    /// The source's boot epoch when it was sent.
    pub epoch: u32,
    /// The stream it travels in.
    pub stream: Stream,
    /// Its number in the stream, from 1 in each boot.
    pub seq: u64,
}

/// Where a queued message is in a sender's outbox: destination, stream, boot epoch and
/// sequence number. Ordered by destination, stream, then (epoch, seq): the stream's order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EntryKey {
    /// The vehicle it is for.
    pub dest: VehicleId,
    /// The stream it travels in.
    pub stream: Stream,
    /// The sender's boot epoch when it was queued.
    pub epoch: u32,
    /// Its number in the stream.
    pub seq: u64,
}

/// The lifetime of an expiring message, on its sender's monotonic clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Expiry {
    /// When the sender made it, microseconds on the sender's monotonic clock in that boot.
    pub created_us: u64,
    /// How long it stays worth delivering, microseconds.
    pub lifetime_us: u64,
}

impl Expiry {
    /// The sender's time from which the message is expired.
    pub fn deadline_us(self) -> u64 {
        self.created_us.saturating_add(self.lifetime_us)
    }

    /// True when, at the sender's time `now_us`, the message is expired.
    pub fn expired_at(self, now_us: u64) -> bool {
        now_us >= self.deadline_us()
    }
}

/// A sealed data frame ready for the wire, as the outbox holds it: sent byte for byte the
/// same on every resend.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Outgoing {
    /// Where it sits in the outbox.
    pub key: EntryKey,
    /// Its lifetime, for the expiring stream.
    pub expiry: Option<Expiry>,
    /// The whole sealed frame.
    pub frame: Arc<[u8]>,
}

impl Outgoing {
    /// Rebuild an outbox entry from its sealed frame (as stored), reading the key and the
    /// lifetime from the frame's header.
    pub fn from_sealed(frame: Arc<[u8]>) -> Result<Outgoing, FrameError> {
        match parse(&frame)? {
            Frame::Data(data) => {
                let h = data.header;
                let key = EntryKey { dest: h.dest, stream: h.stream, epoch: h.epoch, seq: h.seq };
                Ok(Outgoing { key, expiry: h.expiry, frame: frame.clone() })
            }
            Frame::Control(_) => Err(FrameError::NotData),
        }
    }
}
