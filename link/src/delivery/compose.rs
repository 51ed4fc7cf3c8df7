//! Numbering and sealing outgoing messages: what an outbox does before it stores one.

use std::collections::BTreeMap;
use std::sync::Arc;

use glide_messages::{encode_frame, FrameError as MessageFrameError, VehicleId, WireMessage};

use crate::frame::{DataHeader, SALT_LEN};
use crate::identity::{EntryKey, Expiry, Outgoing};
use crate::key::Keyring;
use crate::seal::{seal_data, SealError, DATA_OVERHEAD};
use crate::stream::{Stream, StreamClass};

/// Why a message could not be prepared for the link.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ComposeError {
    /// The message does not fit the wire format.
    #[error("message cannot be framed: {0}")]
    Frame(#[from] MessageFrameError),
    /// The message could not be sealed.
    #[error(transparent)]
    Seal(#[from] SealError),
    /// A vehicle does not send to itself.
    #[error("{0} does not send to itself")]
    ToSelf(VehicleId),
}

/// A message framed for the wire but not yet numbered: its sealed size is known, so an
/// outbox can check its quota before a sequence number is spent.
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    stream: Stream,
    plaintext: Vec<u8>,
}

impl Prepared {
    /// Its stream.
    pub fn stream(&self) -> Stream {
        self.stream
    }

    /// The size of its sealed data frame, bytes.
    pub fn sealed_len(&self) -> usize {
        let expiry = if self.stream.class() == StreamClass::Expiring { crate::frame::EXPIRY_LEN } else { 0 };
        DATA_OVERHEAD + expiry + self.plaintext.len()
    }
}

/// Numbers a vehicle's outgoing messages per (destination, stream) in one boot epoch and
/// seals each into its data frame.
#[derive(Debug)]
pub struct Composer {
    source: VehicleId,
    epoch: u32,
    keyring: Keyring,
    scout_task_lifetime_us: u64,
    next_seq: BTreeMap<(VehicleId, Stream), u64>,
}

impl Composer {
    /// A composer for `source`'s boot `epoch`; scout tasks live `scout_task_lifetime_us`.
    pub fn new(source: VehicleId, epoch: u32, keyring: Keyring, scout_task_lifetime_us: u64) -> Self {
        Self { source, epoch, keyring, scout_task_lifetime_us, next_seq: BTreeMap::new() }
    }

    /// The boot epoch it numbers in.
    pub fn epoch(&self) -> u32 {
        self.epoch
    }

    /// Frame a message (validating it) without numbering it.
    pub fn prepare(&self, msg: &WireMessage) -> Result<Prepared, ComposeError> {
        let plaintext = encode_frame(msg)?;
        Ok(Prepared { stream: Stream::of(msg.kind()), plaintext })
    }

    /// Number and seal a prepared message for `dest`, made at `now_us` on this vehicle's
    /// monotonic clock, with a fresh random `salt`.
    pub fn seal(
        &mut self,
        dest: VehicleId,
        prepared: &Prepared,
        now_us: u64,
        salt: [u8; SALT_LEN],
    ) -> Result<Outgoing, ComposeError> {
        if dest == self.source {
            return Err(ComposeError::ToSelf(dest));
        }
        let stream = prepared.stream;
        let expiry = (stream.class() == StreamClass::Expiring)
            .then_some(Expiry { created_us: now_us, lifetime_us: self.scout_task_lifetime_us });
        let seq = self.next_seq.get(&(dest, stream)).copied().unwrap_or(1);
        let header = DataHeader {
            key_id: self.keyring.sealing_id(),
            source: self.source,
            dest,
            epoch: self.epoch,
            stream,
            seq,
            salt,
            expiry,
        };
        let frame = seal_data(&self.keyring, &header, &prepared.plaintext)?;
        self.next_seq.insert((dest, stream), seq + 1);
        Ok(Outgoing { key: EntryKey { dest, stream, epoch: self.epoch, seq }, expiry, frame: Arc::from(frame) })
    }

    /// Prepare and seal in one step.
    pub fn compose(
        &mut self,
        dest: VehicleId,
        msg: &WireMessage,
        now_us: u64,
        salt: [u8; SALT_LEN],
    ) -> Result<Outgoing, ComposeError> {
        let prepared = self.prepare(msg)?;
        self.seal(dest, &prepared, now_us, salt)
    }
}
