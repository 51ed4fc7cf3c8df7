//! The data frame: one sealed message.

use glide_messages::VehicleId;

use super::bytes::Reader;
use super::{FrameError, FrameType, Prefix, SALT_LEN, TAG_LEN};
use crate::identity::{EntryKey, Expiry, MessageId};
use crate::key::KeyId;
use crate::stream::{Stream, StreamClass};

/// Everything of a data frame before its ciphertext; all of it is associated data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DataHeader {
    /// The key that sealed it.
    pub key_id: KeyId,
    /// The sending vehicle.
    pub source: VehicleId,
    /// The vehicle it is for.
    pub dest: VehicleId,
    /// The sender's boot epoch.
    pub epoch: u32,
    /// The stream it travels in.
    pub stream: Stream,
    /// Its number in (source, epoch, dest, stream), from 1.
    pub seq: u64,
    /// Random bytes that make the nonce unique even where an identity repeats (a wiped
    /// outbox, a duplicated vehicle id).
    pub salt: [u8; SALT_LEN],
    /// The lifetime; present exactly in the expiring stream.
    pub expiry: Option<Expiry>,
}

impl DataHeader {
    /// The frame prefix of this header.
    pub fn prefix(&self) -> Prefix {
        Prefix {
            frame_type: FrameType::Data,
            key_id: self.key_id,
            source: self.source,
            dest: self.dest,
            epoch: self.epoch,
        }
    }

    /// The identity of the message it carries.
    pub fn message_id(&self) -> MessageId {
        MessageId { source: self.source, epoch: self.epoch, stream: self.stream, seq: self.seq }
    }

    /// Where the message sits in its sender's outbox.
    pub fn entry_key(&self) -> EntryKey {
        EntryKey { dest: self.dest, stream: self.stream, epoch: self.epoch, seq: self.seq }
    }

    /// Append the header's bytes.
    pub fn write(&self, out: &mut Vec<u8>) {
        self.prefix().write(out);
        out.push(self.stream.code());
        out.extend_from_slice(&self.seq.to_le_bytes());
        out.extend_from_slice(&self.salt);
        if let Some(expiry) = self.expiry {
            out.extend_from_slice(&expiry.created_us.to_le_bytes());
            out.extend_from_slice(&expiry.lifetime_us.to_le_bytes());
        }
    }
}

/// A parsed data frame: its header and the byte ranges sealing works on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DataFrame<'a> {
    /// The header.
    pub header: DataHeader,
    /// The associated data: every byte before the ciphertext.
    pub aad: &'a [u8],
    /// The sealed message.
    pub ciphertext: &'a [u8],
    /// The authentication tag.
    pub tag: [u8; TAG_LEN],
}

impl<'a> DataFrame<'a> {
    pub(super) fn read(prefix: Prefix, mut r: Reader<'a>) -> Result<DataFrame<'a>, FrameError> {
        let code = r.u8()?;
        let stream = Stream::from_code(code).ok_or(FrameError::UnknownStream(code))?;
        let seq = r.u64()?;
        if seq == 0 {
            return Err(FrameError::ZeroSequence);
        }
        let salt = r.array::<SALT_LEN>()?;
        let expiry = match stream.class() {
            StreamClass::Expiring => Some(Expiry { created_us: r.u64()?, lifetime_us: r.u64()? }),
            StreamClass::NeverDrop | StreamClass::LatestOnly => None,
        };
        let aad_len = r.pos();
        if r.remaining() < TAG_LEN {
            return Err(FrameError::Truncated { needed: aad_len + TAG_LEN, actual: r.all().len() });
        }
        let ciphertext = r.take(r.remaining() - TAG_LEN)?;
        let tag = r.array::<TAG_LEN>()?;
        let header = DataHeader {
            key_id: prefix.key_id,
            source: prefix.source,
            dest: prefix.dest,
            epoch: prefix.epoch,
            stream,
            seq,
            salt,
            expiry,
        };
        Ok(DataFrame { header, aad: &r.all()[..aad_len], ciphertext, tag })
    }
}
