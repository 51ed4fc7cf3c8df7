//! CDR (OMG XCDR version 1, "plain CDR") of `nav_msgs/msg/Odometry`, as rmw_zenoh carries
//! it (Fast-CDR's serialisation).
//!
//! A payload is a 4-byte encapsulation header — `00 01` little endian (what every ROS 2
//! host sends) or `00 00` big endian, then two option bytes, ignored — and the message,
//! each primitive aligned to its own size counted from the byte after the header. A string
//! is a `uint32` length that counts its NUL terminator, the bytes, and the NUL; fixed
//! arrays (`float64[36]`) have no length. Bytes after the message (padding) are ignored.
//!
//! Decoding never panics: every way a payload can be bad is a [`CdrError`]. Values must be
//! finite: a NaN pose or covariance is refused here, not handed to the gate.

use std::fmt;

use super::odometry::{Odometry, Stamp};

/// Encapsulation identifier of CDR big endian.
pub const CDR_BE: [u8; 2] = [0x00, 0x00];
/// Encapsulation identifier of CDR little endian.
pub const CDR_LE: [u8; 2] = [0x00, 0x01];
/// The longest frame id accepted, bytes (a bound on what a bad length can make us copy).
pub const MAX_STRING: usize = 256;

/// The byte order of a payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ByteOrder {
    /// `00 01`.
    Little,
    /// `00 00`.
    Big,
}

/// Which string field was bad.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StringField {
    /// `header.frame_id`.
    FrameId,
    /// `child_frame_id`.
    ChildFrameId,
}

impl fmt::Display for StringField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            StringField::FrameId => "header.frame_id",
            StringField::ChildFrameId => "child_frame_id",
        })
    }
}

/// What is wrong with a string.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StringProblem {
    /// Longer than [`MAX_STRING`].
    TooLong(u32),
    /// The last byte the length covers is not NUL.
    NoTerminator,
    /// Not UTF-8.
    NotUtf8,
}

/// Why a payload is not an `Odometry`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, thiserror::Error)]
pub enum CdrError {
    /// The payload ends before the message does.
    #[error("payload truncated: {needed} bytes needed at offset {at}, {len} in all")]
    Truncated {
        /// Offset (after the header) of the value that did not fit.
        at: usize,
        /// Its size.
        needed: usize,
        /// The payload's length after the header.
        len: usize,
    },
    /// The encapsulation header is not plain CDR (PL_CDR, XCDR2, …).
    #[error("encapsulation {0:02x?} is not plain CDR (00 00 big endian, 00 01 little endian)")]
    BadEncapsulation([u8; 2]),
    /// A string is too long, unterminated or not UTF-8.
    #[error("{field}: {problem}")]
    BadString {
        /// Which string.
        field: StringField,
        /// What is wrong with it.
        problem: StringProblem,
    },
    /// `header.stamp.nanosec` is 10⁹ or more.
    #[error("header.stamp.nanosec {0} is not below 1000000000")]
    BadStamp(u32),
    /// A pose, twist or covariance value is NaN or infinite.
    #[error("{0} is not a finite number")]
    NotFinite(&'static str),
}

impl fmt::Display for StringProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StringProblem::TooLong(n) => write!(f, "{n} bytes is longer than {MAX_STRING}"),
            StringProblem::NoTerminator => f.write_str("not terminated by NUL"),
            StringProblem::NotUtf8 => f.write_str("not UTF-8"),
        }
    }
}

/// A cursor over the message body (after the header); offsets count from its start.
struct Reader<'a> {
    body: &'a [u8],
    at: usize,
    order: ByteOrder,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, align: usize) -> Result<&'a [u8], CdrError> {
        let start = self.at.next_multiple_of(align);
        let end = start.checked_add(n).filter(|e| *e <= self.body.len());
        let truncated = CdrError::Truncated { at: start, needed: n, len: self.body.len() };
        let end = end.ok_or(truncated)?;
        self.at = end;
        Ok(&self.body[start..end])
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], CdrError> {
        let b = self.take(N, N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(b);
        Ok(a)
    }

    fn u32(&mut self) -> Result<u32, CdrError> {
        let b = self.array::<4>()?;
        Ok(match self.order {
            ByteOrder::Little => u32::from_le_bytes(b),
            ByteOrder::Big => u32::from_be_bytes(b),
        })
    }

    fn i32(&mut self) -> Result<i32, CdrError> {
        let b = self.array::<4>()?;
        Ok(match self.order {
            ByteOrder::Little => i32::from_le_bytes(b),
            ByteOrder::Big => i32::from_be_bytes(b),
        })
    }

    fn f64(&mut self, field: &'static str) -> Result<f64, CdrError> {
        let b = self.array::<8>()?;
        let v = match self.order {
            ByteOrder::Little => f64::from_le_bytes(b),
            ByteOrder::Big => f64::from_be_bytes(b),
        };
        if v.is_finite() {
            Ok(v)
        } else {
            Err(CdrError::NotFinite(field))
        }
    }

    fn f64s<const N: usize>(&mut self, field: &'static str) -> Result<[f64; N], CdrError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(field)?;
        }
        Ok(out)
    }

    fn string(&mut self, field: StringField) -> Result<String, CdrError> {
        let bad = |problem| CdrError::BadString { field, problem };
        let len = self.u32()?;
        // A length of 0 is not what Fast-CDR writes for "" (it writes 1 and a NUL), but it
        // is unambiguous: the empty string.
        if len == 0 {
            return Ok(String::new());
        }
        if len as usize > MAX_STRING + 1 {
            return Err(bad(StringProblem::TooLong(len - 1)));
        }
        let bytes = self.take(len as usize, 1)?;
        let (text, nul) = bytes.split_at(bytes.len() - 1);
        if nul != [0] {
            return Err(bad(StringProblem::NoTerminator));
        }
        std::str::from_utf8(text).map(str::to_owned).map_err(|_| bad(StringProblem::NotUtf8))
    }
}

/// Decode one payload (header included).
pub fn decode_odometry(payload: &[u8]) -> Result<Odometry, CdrError> {
    if payload.len() < 4 {
        return Err(CdrError::Truncated { at: 0, needed: 4 - payload.len(), len: 0 });
    }
    let order = match [payload[0], payload[1]] {
        CDR_LE => ByteOrder::Little,
        CDR_BE => ByteOrder::Big,
        other => return Err(CdrError::BadEncapsulation(other)),
    };
    let mut r = Reader { body: &payload[4..], at: 0, order };
    let sec = r.i32()?;
    let nanosec = r.u32()?;
    let frame_id = r.string(StringField::FrameId)?;
    let child_frame_id = r.string(StringField::ChildFrameId)?;
    let position = r.f64s::<3>("pose.pose.position")?;
    let orientation = r.f64s::<4>("pose.pose.orientation")?;
    let pose_covariance = r.f64s::<36>("pose.covariance")?;
    let linear = r.f64s::<3>("twist.twist.linear")?;
    let angular = r.f64s::<3>("twist.twist.angular")?;
    let twist_covariance = r.f64s::<36>("twist.covariance")?;
    // Checked last: a truncated payload says so first.
    if nanosec >= 1_000_000_000 {
        return Err(CdrError::BadStamp(nanosec));
    }
    Ok(Odometry {
        stamp: Stamp { sec, nanosec },
        frame_id,
        child_frame_id,
        position,
        orientation,
        pose_covariance,
        linear,
        angular,
        twist_covariance,
    })
}

/// A writer with the decoder's alignment rules.
struct Writer {
    out: Vec<u8>,
    order: ByteOrder,
}

impl Writer {
    fn pad(&mut self, align: usize) {
        // Offsets count from after the 4-byte header.
        while !(self.out.len() - 4).is_multiple_of(align) {
            self.out.push(0);
        }
    }

    fn u32(&mut self, v: u32) {
        self.pad(4);
        self.out.extend(match self.order {
            ByteOrder::Little => v.to_le_bytes(),
            ByteOrder::Big => v.to_be_bytes(),
        });
    }

    fn f64(&mut self, v: f64) {
        self.pad(8);
        self.out.extend(match self.order {
            ByteOrder::Little => v.to_le_bytes(),
            ByteOrder::Big => v.to_be_bytes(),
        });
    }

    fn string(&mut self, s: &str) {
        // Lengths beyond u32 cannot be written; the decoder refuses them anyway.
        self.u32(u32::try_from(s.len() + 1).unwrap_or(u32::MAX));
        self.out.extend(s.as_bytes());
        self.out.push(0);
    }
}

/// Encode `m` as a payload in byte order `order` (for tests, the fuzz target and the
/// simulator; the layout is the decoder's).
pub fn encode_odometry(m: &Odometry, order: ByteOrder) -> Vec<u8> {
    let header = match order {
        ByteOrder::Little => CDR_LE,
        ByteOrder::Big => CDR_BE,
    };
    let mut w = Writer { out: vec![header[0], header[1], 0, 0], order };
    w.u32(m.stamp.sec as u32);
    w.u32(m.stamp.nanosec);
    w.string(&m.frame_id);
    w.string(&m.child_frame_id);
    let values = m.position.iter().chain(&m.orientation).chain(&m.pose_covariance);
    for v in values.chain(&m.linear).chain(&m.angular).chain(&m.twist_covariance) {
        w.f64(*v);
    }
    w.out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Odometry {
        let mut m = Odometry {
            stamp: Stamp { sec: 1_700_000_000, nanosec: 250_000_000 },
            frame_id: "map".into(),
            child_frame_id: "base_link".into(),
            position: [1.5, -2.25, 0.125],
            orientation: [0.0, 0.0, 0.5f64.sin(), 0.5f64.cos()],
            linear: [1.0, 0.0, 0.0],
            angular: [0.0, 0.0, 0.1],
            ..Odometry::default()
        };
        m.pose_covariance[0] = 0.01;
        m.pose_covariance[7] = 0.04;
        m.twist_covariance[35] = 0.5;
        m
    }

    #[test]
    fn both_byte_orders_round_trip_and_align_f64_to_eight() {
        for order in [ByteOrder::Little, ByteOrder::Big] {
            let b = encode_odometry(&sample(), order);
            // 4 header + 8 stamp + (4 + 4 "map\0") + (4 + 10 "base_link\0") = 34, body 30 →
            // the first f64 at body offset 32: 2 bytes of padding.
            assert_eq!(b.len(), 4 + 32 + (3 + 4 + 36 + 3 + 3 + 36) * 8);
            assert_eq!(decode_odometry(&b), Ok(sample()));
        }
    }

    #[test]
    fn every_truncation_is_an_error() {
        let b = encode_odometry(&sample(), ByteOrder::Little);
        for n in 0..b.len() {
            assert!(matches!(decode_odometry(&b[..n]), Err(CdrError::Truncated { .. })), "{n}");
        }
    }

    #[test]
    fn bad_headers_strings_stamps_and_values_are_named() {
        let mut b = encode_odometry(&sample(), ByteOrder::Little);
        b[1] = 0x07;
        assert_eq!(decode_odometry(&b), Err(CdrError::BadEncapsulation([0, 7])));
        let mut b = encode_odometry(&sample(), ByteOrder::Little);
        b[4 + 8 + 4 + 3] = b'x'; // frame_id's NUL
        let e = decode_odometry(&b).unwrap_err();
        assert_eq!(e, CdrError::BadString { field: StringField::FrameId, problem: StringProblem::NoTerminator });
        assert_eq!(e.to_string(), "header.frame_id: not terminated by NUL");
        let mut b = encode_odometry(&sample(), ByteOrder::Little);
        b[4 + 8 + 4] = 0xff;
        assert!(matches!(decode_odometry(&b), Err(CdrError::BadString { problem: StringProblem::NotUtf8, .. })));
        let mut b = encode_odometry(&sample(), ByteOrder::Little);
        b[4 + 8..4 + 12].copy_from_slice(&4000u32.to_le_bytes());
        assert!(matches!(decode_odometry(&b), Err(CdrError::BadString { problem: StringProblem::TooLong(_), .. })));
        let mut m = sample();
        m.stamp.nanosec = 1_000_000_000;
        assert_eq!(decode_odometry(&encode_odometry(&m, ByteOrder::Big)), Err(CdrError::BadStamp(1_000_000_000)));
        let mut m = sample();
        m.orientation[3] = f64::NAN;
        assert_eq!(
            decode_odometry(&encode_odometry(&m, ByteOrder::Big)),
            Err(CdrError::NotFinite("pose.pose.orientation"))
        );
    }
}
