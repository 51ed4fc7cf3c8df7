//! The link frame: what travels between two vehicles, parsed without trusting a byte.
//!
//! Every frame starts with the same prefix, little-endian:
//!
//! ```text
//! offset  size  field
//! 0       1     version (LINK_VERSION)
//! 1       1     frame type: 1 data, 2 control
//! 2       1     key id: which fleet key sealed it
//! 3       2     source vehicle
//! 5       2     destination vehicle
//! 7       4     source boot epoch
//! ```
//!
//! A **data** frame carries one message ([`DataHeader`]):
//!
//! ```text
//! 11      1     stream
//! 12      8     sequence number in (source, epoch, destination, stream), from 1
//! 20      16    salt: random, part of the nonce
//! 36      16    only in the expiring stream: created_us (8), lifetime_us (8), on the
//!               sender's monotonic clock
//! ..      n     ciphertext of the message's glide-messages frame (encode_frame)
//! ..      16    Poly1305 tag; associated data: every byte before the ciphertext
//! ```
//!
//! A **control** frame carries acknowledgements and clock samples ([`ControlHeader`]); it
//! is authenticated, not encrypted (its whole body is associated data):
//!
//! ```text
//! 11      8     serial: this control frame's number in the source's boot
//! 19      16    salt
//! 35      4     floor epoch: the source's oldest boot with messages still queued for
//!               the destination (older boots' frames are replays)
//! 39      1     flags: bit 0 a sync block follows, bit 1 echo requested
//! 40      1     number of acknowledgements (at most MAX_ACKS)
//! 41      1     number of rejection notices (at most MAX_NOTICES)
//! 42      24    sync block, if flagged: now_us (8), echo_us (8; u64::MAX: none),
//!               echo_held_us (4), echo_epoch (4)
//! ..      21×n  acknowledgements: stream (1), epoch (4), cumulative seq (8),
//!               selective bitmap (8; bit i: seq cumulative + 1 + i received)
//! ..      14×m  rejection notices: stream (1), epoch (4), seq (8), reason (1)
//! ..      16    Poly1305 tag over every byte before it
//! ```
//!
//! [`parse`] checks every length, code and count and returns a typed [`FrameError`]; it
//! never panics, whatever the bytes. It does not authenticate: see [`crate::seal`].

mod bytes;
mod control;
mod data;

pub use control::{Ack, ControlFrame, ControlHeader, Echo, RejectNotice, SyncBlock};
pub use data::{DataFrame, DataHeader};

use glide_messages::VehicleId;

use crate::key::KeyId;
use bytes::Reader;

/// The frame format this build writes and reads.
pub const LINK_VERSION: u8 = 1;
/// Bytes of the prefix every frame starts with.
pub const PREFIX_LEN: usize = 11;
/// Bytes of the random salt in every frame.
pub const SALT_LEN: usize = 16;
/// Bytes of the authentication tag that ends every frame.
pub const TAG_LEN: usize = 16;
/// Bytes of a data frame's header, before the expiry block.
pub const DATA_HEADER_LEN: usize = 36;
/// Bytes of the expiry block of the expiring stream's data frames.
pub const EXPIRY_LEN: usize = 16;
/// Bytes of a control frame's fixed part.
pub const CONTROL_HEADER_LEN: usize = 42;
/// Bytes of a control frame's sync block.
pub const SYNC_LEN: usize = 24;
/// Bytes of one acknowledgement in a control frame.
pub const ACK_LEN: usize = 21;
/// Bytes of one rejection notice in a control frame.
pub const NOTICE_LEN: usize = 14;
/// Most acknowledgements one control frame carries.
pub const MAX_ACKS: usize = 32;
/// Most rejection notices one control frame carries.
pub const MAX_NOTICES: usize = 16;
/// The largest message frame a data frame carries (glide-messages' limit).
pub const MAX_PLAINTEXT_LEN: usize = glide_messages::MAX_FRAME_LEN;
/// The largest link frame of either type.
pub const MAX_LINK_FRAME_LEN: usize = DATA_HEADER_LEN + EXPIRY_LEN + MAX_PLAINTEXT_LEN + TAG_LEN;

/// The second byte of every frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum FrameType {
    /// One sealed message.
    Data = 1,
    /// Acknowledgements, clock samples, rejection notices.
    Control = 2,
}

/// Why bytes are not a link frame.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Fewer bytes than the frame's fields need.
    #[error("link frame truncated: need {needed} bytes, have {actual}")]
    Truncated {
        /// Bytes the frame needs so far.
        needed: usize,
        /// Bytes given.
        actual: usize,
    },
    /// Longer than [`MAX_LINK_FRAME_LEN`].
    #[error("link frame of {0} bytes exceeds the {MAX_LINK_FRAME_LEN}-byte limit")]
    Oversized(usize),
    /// A version this build does not read.
    #[error("unsupported link frame version {0} (this build reads {LINK_VERSION})")]
    UnsupportedVersion(u8),
    /// A frame type byte that names no frame type.
    #[error("unknown link frame type {0}")]
    UnknownFrameType(u8),
    /// A stream code that names no stream.
    #[error("unknown stream {0}")]
    UnknownStream(u8),
    /// Flag bits this build does not know.
    #[error("unknown control flags {0:#04x}")]
    UnknownFlags(u8),
    /// More acknowledgements than [`MAX_ACKS`].
    #[error("{0} acknowledgements exceed the limit of {MAX_ACKS}")]
    TooManyAcks(u8),
    /// More rejection notices than [`MAX_NOTICES`].
    #[error("{0} rejection notices exceed the limit of {MAX_NOTICES}")]
    TooManyNotices(u8),
    /// A rejection reason code that names no reason.
    #[error("unknown rejection reason {0}")]
    UnknownReason(u8),
    /// Bytes left between a control frame's last entry and its tag.
    #[error("{0} unexpected bytes before the control frame's tag")]
    TrailingBytes(usize),
    /// A sequence number of 0 (sequences start at 1).
    #[error("sequence number 0")]
    ZeroSequence,
    /// A control frame where a data frame was expected.
    #[error("not a data frame")]
    NotData,
}

/// The prefix every frame starts with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Prefix {
    /// Data or control.
    pub frame_type: FrameType,
    /// The key that sealed it.
    pub key_id: KeyId,
    /// The sending vehicle.
    pub source: VehicleId,
    /// The vehicle it is for.
    pub dest: VehicleId,
    /// The sender's boot epoch.
    pub epoch: u32,
}

impl Prefix {
    fn write(&self, out: &mut Vec<u8>) {
        out.push(LINK_VERSION);
        out.push(self.frame_type as u8);
        out.push(self.key_id.0);
        out.extend_from_slice(&self.source.0.to_le_bytes());
        out.extend_from_slice(&self.dest.0.to_le_bytes());
        out.extend_from_slice(&self.epoch.to_le_bytes());
    }

    fn read(r: &mut Reader<'_>) -> Result<Prefix, FrameError> {
        let version = r.u8()?;
        if version != LINK_VERSION {
            return Err(FrameError::UnsupportedVersion(version));
        }
        let frame_type = match r.u8()? {
            1 => FrameType::Data,
            2 => FrameType::Control,
            other => return Err(FrameError::UnknownFrameType(other)),
        };
        Ok(Prefix {
            frame_type,
            key_id: KeyId(r.u8()?),
            source: VehicleId(r.u16()?),
            dest: VehicleId(r.u16()?),
            epoch: r.u32()?,
        })
    }
}

/// A parsed, not yet authenticated, link frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Frame<'a> {
    /// One sealed message.
    Data(DataFrame<'a>),
    /// Acknowledgements and clock samples.
    Control(ControlFrame<'a>),
}

impl Frame<'_> {
    /// The prefix of either type.
    pub fn prefix(&self) -> Prefix {
        match self {
            Frame::Data(d) => d.header.prefix(),
            Frame::Control(c) => c.header.prefix(),
        }
    }
}

/// Parse one whole link frame (exactly one). Never panics.
pub fn parse(bytes: &[u8]) -> Result<Frame<'_>, FrameError> {
    if bytes.len() > MAX_LINK_FRAME_LEN {
        return Err(FrameError::Oversized(bytes.len()));
    }
    let mut r = Reader::new(bytes);
    let prefix = Prefix::read(&mut r)?;
    match prefix.frame_type {
        FrameType::Data => DataFrame::read(prefix, r).map(Frame::Data),
        FrameType::Control => ControlFrame::read(prefix, r).map(Frame::Control),
    }
}
