//! The cannelloni datagram format (UDP/SCTP format version 2, github.com/mguentner/cannelloni):
//! CAN frames tunnelled over UDP. Pure encode / decode, no I/O.
//!
//! Everything is big-endian. A datagram is a 5-byte header — version (2), op code (DATA, 0),
//! sequence number (wrapping, one per datagram sent), frame count (u16) — and then `count`
//! frames, each `can_id` (u32, as `<linux/can.h>`: bit 31 extended, bit 30 remote, bit 29
//! error frame), `len` (u8; bit 7 set marks a CAN FD frame, followed by one flags byte, the
//! length being `len & 0x7F`), then `len` data bytes. A remote (RTR) frame carries no data
//! bytes whatever its `len`, as cannelloni's own parser reads it.
//!
//! [`decode`] keeps the frames PACMOD could have sent (classical data frames with an 11-bit
//! identifier) and counts the others as skipped, as [`super::DbwBus`] skips extended-id
//! traffic on SocketCAN. A malformed datagram is a [`CannelloniError`]; nothing panics.

use crate::codec::PacmodFrame;

/// The format version this codec speaks.
pub const VERSION: u8 = 2;
/// Op code of a data datagram (ACK = 1 and NACK = 2 belong to cannelloni's SCTP/TCP use).
pub const OP_DATA: u8 = 0;
/// Header length, bytes.
pub const HEADER_LEN: usize = 5;
/// Largest datagram [`encode`] writes: a 1500-byte Ethernet MTU less the IPv4 and UDP headers.
pub const MAX_DATAGRAM_LEN: usize = 1472;
/// Frames [`encode`] puts in one datagram at most: classical frames of 8 bytes (13 bytes
/// each on the wire) after the header fit [`MAX_DATAGRAM_LEN`].
pub const MAX_FRAMES_PER_DATAGRAM: usize = (MAX_DATAGRAM_LEN - HEADER_LEN) / (FRAME_HEADER_LEN + 8);

/// `can_id` and `len`.
const FRAME_HEADER_LEN: usize = 5;
const CAN_EFF_FLAG: u32 = 0x8000_0000;
const CAN_RTR_FLAG: u32 = 0x4000_0000;
const CAN_ERR_FLAG: u32 = 0x2000_0000;
const CAN_SFF_MASK: u32 = 0x7FF;
/// Bit 7 of `len`: a CAN FD frame (a flags byte follows).
const CANFD_FRAME: u8 = 0x80;
const CAN_MAX_DLEN: u8 = 8;
const CANFD_MAX_DLEN: u8 = 64;

/// A decoded datagram.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Decoded {
    /// The sender's sequence number.
    pub seq: u8,
    /// The PACMOD frames, in datagram order.
    pub frames: Vec<PacmodFrame>,
    /// Frames that were not PACMOD's: extended identifiers, remote frames, error frames,
    /// CAN FD frames.
    pub skipped: usize,
}

/// Why a datagram is not a valid cannelloni data datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CannelloniError {
    /// Shorter than the header.
    #[error("datagram of {0} bytes is shorter than the {HEADER_LEN}-byte cannelloni header")]
    TooShort(usize),
    /// A format version other than [`VERSION`].
    #[error("cannelloni format version {0}, expected {VERSION}")]
    WrongVersion(u8),
    /// An op code other than DATA (ACK and NACK are not used over UDP).
    #[error("cannelloni op code {0} is not DATA ({OP_DATA})")]
    UnknownOpCode(u8),
    /// The datagram ends inside frame `index` (counting from 0) of `count`.
    #[error("cannelloni frame {index} of {count} is truncated")]
    TruncatedFrame {
        /// The frame's index.
        index: u16,
        /// Frames announced in the header.
        count: u16,
    },
    /// A classical frame longer than 8 bytes.
    #[error("cannelloni frame {index}: classical CAN length {len} > 8")]
    ClassicalTooLong {
        /// The frame's index.
        index: u16,
        /// Its length.
        len: u8,
    },
    /// A CAN FD frame longer than 64 bytes.
    #[error("cannelloni frame {index}: CAN FD length {len} > 64")]
    FdTooLong {
        /// The frame's index.
        index: u16,
        /// Its length (without the FD bit).
        len: u8,
    },
    /// Bytes left over after the announced frames.
    #[error("{extra} bytes after the {count} cannelloni frames")]
    TrailingBytes {
        /// Frames announced in the header.
        count: u16,
        /// Bytes left over.
        extra: usize,
    },
}

/// Write one datagram with sequence number `seq` and the first
/// `min(frames.len(), MAX_FRAMES_PER_DATAGRAM)` of `frames` into `out` (replacing its
/// contents), so it never exceeds [`MAX_DATAGRAM_LEN`]. Returns how many frames it holds: send
/// the rest in further datagrams.
pub fn encode(seq: u8, frames: &[PacmodFrame], out: &mut Vec<u8>) -> usize {
    let frames = &frames[..frames.len().min(MAX_FRAMES_PER_DATAGRAM)];
    out.clear();
    out.push(VERSION);
    out.push(OP_DATA);
    out.push(seq);
    // At most MAX_FRAMES_PER_DATAGRAM (112): always a u16.
    out.extend_from_slice(&(frames.len() as u16).to_be_bytes());
    for f in frames {
        out.extend_from_slice(&u32::from(f.id()).to_be_bytes());
        out.push(f.data().len() as u8);
        out.extend_from_slice(f.data());
    }
    frames.len()
}

/// Read one datagram.
pub fn decode(datagram: &[u8]) -> Result<Decoded, CannelloniError> {
    let [version, op_code, seq, c0, c1, ref body @ ..] = *datagram else {
        return Err(CannelloniError::TooShort(datagram.len()));
    };
    if version != VERSION {
        return Err(CannelloniError::WrongVersion(version));
    }
    if op_code != OP_DATA {
        return Err(CannelloniError::UnknownOpCode(op_code));
    }
    let count = u16::from_be_bytes([c0, c1]);
    let mut out =
        Decoded { seq, frames: Vec::with_capacity(usize::from(count).min(body.len() / FRAME_HEADER_LEN)), skipped: 0 };
    let mut rest = body;
    for index in 0..count {
        let truncated = CannelloniError::TruncatedFrame { index, count };
        let [i0, i1, i2, i3, len, ref tail @ ..] = *rest else { return Err(truncated) };
        let can_id = u32::from_be_bytes([i0, i1, i2, i3]);
        let fd = len & CANFD_FRAME != 0;
        let len = len & !CANFD_FRAME;
        let tail = if fd {
            if len > CANFD_MAX_DLEN {
                return Err(CannelloniError::FdTooLong { index, len });
            }
            // The FD flags byte: nothing PACMOD needs.
            tail.get(1..).ok_or(truncated)?
        } else {
            if len > CAN_MAX_DLEN {
                return Err(CannelloniError::ClassicalTooLong { index, len });
            }
            tail
        };
        // A remote frame has a length but no data section.
        let data_len = if can_id & CAN_RTR_FLAG != 0 { 0 } else { usize::from(len) };
        let (data, after) = tail.split_at_checked(data_len).ok_or(truncated)?;
        rest = after;
        match pacmod_frame(can_id, fd, data) {
            Some(f) => out.frames.push(f),
            None => out.skipped += 1,
        }
    }
    if !rest.is_empty() {
        return Err(CannelloniError::TrailingBytes { count, extra: rest.len() });
    }
    Ok(out)
}

/// The frame, if PACMOD could have sent it: a classical data frame with an 11-bit identifier
/// (and no stray bits above it).
fn pacmod_frame(can_id: u32, fd: bool, data: &[u8]) -> Option<PacmodFrame> {
    if fd || can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG) != 0 || can_id & !CAN_SFF_MASK != 0 {
        return None;
    }
    PacmodFrame::new(u16::try_from(can_id).ok()?, data)
}

#[cfg(test)]
mod tests;
