//! The control frame: acknowledgements, clock samples and rejection notices.

use glide_messages::VehicleId;

use super::bytes::Reader;
use super::{FrameError, FrameType, Prefix, MAX_ACKS, MAX_NOTICES, SALT_LEN, TAG_LEN};
use crate::key::KeyId;
use crate::reject::RejectReason;
use crate::stream::Stream;

const FLAG_SYNC: u8 = 0b01;
const FLAG_ECHO_REQUEST: u8 = 0b10;
const NO_ECHO: u64 = u64::MAX;

/// The receiver's state of one of the destination's streams in one of its boots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Ack {
    /// The stream.
    pub stream: Stream,
    /// The destination's boot epoch the sequence numbers belong to.
    pub epoch: u32,
    /// Every sequence number up to this one is consumed and durable at the receiver: the
    /// sender may forget them.
    pub cumulative: u64,
    /// Bit `i` set: sequence number `cumulative + 1 + i` has arrived (not yet durable; the
    /// sender keeps it but need not resend it soon). The cumulative number is what is
    /// durable, so the one after it may well have arrived too.
    pub selective: u64,
}

impl Ack {
    /// The sequence numbers the selective bitmap names.
    pub fn selected(&self) -> impl Iterator<Item = u64> + '_ {
        (0..64u64).filter(|i| self.selective & (1 << i) != 0).map(|i| self.cumulative.saturating_add(1 + i))
    }
}

/// An authentic message the receiver will never deliver, and why.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RejectNotice {
    /// Its stream.
    pub stream: Stream,
    /// The destination's boot epoch it was sent in.
    pub epoch: u32,
    /// Its sequence number.
    pub seq: u64,
    /// Why.
    pub reason: RejectReason,
}

/// The latest clock reading the sender received from the destination, echoed back so the
/// destination can bound the sender's clock against its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Echo {
    /// The destination's `now_us` as it arrived.
    pub peer_us: u64,
    /// How long the sender held it before this frame, microseconds.
    pub held_us: u32,
    /// The destination's boot epoch that reading belongs to.
    pub peer_epoch: u32,
}

/// A clock sample: the sender's monotonic time, and the echo of the destination's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SyncBlock {
    /// The sender's monotonic time when it made this frame, microseconds.
    pub now_us: u64,
    /// The destination's latest reading, if the sender has one.
    pub echo: Option<Echo>,
}

/// Everything in a control frame but its tag; all of it is associated data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ControlHeader {
    /// The key that sealed it.
    pub key_id: KeyId,
    /// The sending vehicle.
    pub source: VehicleId,
    /// The vehicle it is for.
    pub dest: VehicleId,
    /// The sender's boot epoch.
    pub epoch: u32,
    /// This control frame's number in the sender's boot (part of the nonce).
    pub serial: u64,
    /// Random bytes, part of the nonce.
    pub salt: [u8; SALT_LEN],
    /// The sender's oldest boot epoch with messages still queued for the destination.
    pub floor_epoch: u32,
    /// The sender asks the destination to answer with a sync block at once.
    pub echo_request: bool,
    /// A clock sample, if present.
    pub sync: Option<SyncBlock>,
    /// Acknowledgements of the destination's streams.
    pub acks: Vec<Ack>,
    /// Rejected messages of the destination's.
    pub notices: Vec<RejectNotice>,
}

impl ControlHeader {
    /// The frame prefix of this header.
    pub fn prefix(&self) -> Prefix {
        Prefix {
            frame_type: FrameType::Control,
            key_id: self.key_id,
            source: self.source,
            dest: self.dest,
            epoch: self.epoch,
        }
    }

    /// Append the header's bytes. Acknowledgements and notices past their limits are left
    /// out (callers keep within them).
    pub fn write(&self, out: &mut Vec<u8>) {
        self.prefix().write(out);
        out.extend_from_slice(&self.serial.to_le_bytes());
        out.extend_from_slice(&self.salt);
        out.extend_from_slice(&self.floor_epoch.to_le_bytes());
        let mut flags = 0;
        if self.sync.is_some() {
            flags |= FLAG_SYNC;
        }
        if self.echo_request {
            flags |= FLAG_ECHO_REQUEST;
        }
        out.push(flags);
        let acks = &self.acks[..self.acks.len().min(MAX_ACKS)];
        let notices = &self.notices[..self.notices.len().min(MAX_NOTICES)];
        out.push(acks.len() as u8);
        out.push(notices.len() as u8);
        if let Some(sync) = self.sync {
            out.extend_from_slice(&sync.now_us.to_le_bytes());
            let (peer_us, held_us, peer_epoch) = match sync.echo {
                Some(e) => (e.peer_us, e.held_us, e.peer_epoch),
                None => (NO_ECHO, 0, 0),
            };
            out.extend_from_slice(&peer_us.to_le_bytes());
            out.extend_from_slice(&held_us.to_le_bytes());
            out.extend_from_slice(&peer_epoch.to_le_bytes());
        }
        for ack in acks {
            out.push(ack.stream.code());
            out.extend_from_slice(&ack.epoch.to_le_bytes());
            out.extend_from_slice(&ack.cumulative.to_le_bytes());
            out.extend_from_slice(&ack.selective.to_le_bytes());
        }
        for notice in notices {
            out.push(notice.stream.code());
            out.extend_from_slice(&notice.epoch.to_le_bytes());
            out.extend_from_slice(&notice.seq.to_le_bytes());
            out.push(notice.reason.code());
        }
    }
}

/// A parsed control frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ControlFrame<'a> {
    /// The header.
    pub header: ControlHeader,
    /// The associated data: every byte before the tag.
    pub aad: &'a [u8],
    /// The authentication tag.
    pub tag: [u8; TAG_LEN],
}

fn stream(r: &mut Reader<'_>) -> Result<Stream, FrameError> {
    let code = r.u8()?;
    Stream::from_code(code).ok_or(FrameError::UnknownStream(code))
}

impl<'a> ControlFrame<'a> {
    pub(super) fn read(prefix: Prefix, mut r: Reader<'a>) -> Result<ControlFrame<'a>, FrameError> {
        let serial = r.u64()?;
        let salt = r.array::<SALT_LEN>()?;
        let floor_epoch = r.u32()?;
        let flags = r.u8()?;
        if flags & !(FLAG_SYNC | FLAG_ECHO_REQUEST) != 0 {
            return Err(FrameError::UnknownFlags(flags));
        }
        let n_acks = r.u8()?;
        if usize::from(n_acks) > MAX_ACKS {
            return Err(FrameError::TooManyAcks(n_acks));
        }
        let n_notices = r.u8()?;
        if usize::from(n_notices) > MAX_NOTICES {
            return Err(FrameError::TooManyNotices(n_notices));
        }
        let sync = if flags & FLAG_SYNC != 0 {
            let now_us = r.u64()?;
            let peer_us = r.u64()?;
            let held_us = r.u32()?;
            let peer_epoch = r.u32()?;
            let echo = (peer_us != NO_ECHO).then_some(Echo { peer_us, held_us, peer_epoch });
            Some(SyncBlock { now_us, echo })
        } else {
            None
        };
        let mut acks = Vec::with_capacity(usize::from(n_acks));
        for _ in 0..n_acks {
            acks.push(Ack { stream: stream(&mut r)?, epoch: r.u32()?, cumulative: r.u64()?, selective: r.u64()? });
        }
        let mut notices = Vec::with_capacity(usize::from(n_notices));
        for _ in 0..n_notices {
            let stream = stream(&mut r)?;
            let epoch = r.u32()?;
            let seq = r.u64()?;
            let code = r.u8()?;
            let reason = RejectReason::from_code(code).ok_or(FrameError::UnknownReason(code))?;
            notices.push(RejectNotice { stream, epoch, seq, reason });
        }
        let aad_len = r.pos();
        if r.remaining() < TAG_LEN {
            return Err(FrameError::Truncated { needed: aad_len + TAG_LEN, actual: r.all().len() });
        }
        if r.remaining() > TAG_LEN {
            return Err(FrameError::TrailingBytes(r.remaining() - TAG_LEN));
        }
        let tag = r.array::<TAG_LEN>()?;
        let header = ControlHeader {
            key_id: prefix.key_id,
            source: prefix.source,
            dest: prefix.dest,
            epoch: prefix.epoch,
            serial,
            salt,
            floor_epoch,
            echo_request: flags & FLAG_ECHO_REQUEST != 0,
            sync,
            acks,
            notices,
        };
        Ok(ControlFrame { header, aad: &r.all()[..aad_len], tag })
    }
}
