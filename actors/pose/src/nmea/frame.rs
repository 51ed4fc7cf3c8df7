//! The framing of one NMEA-0183 sentence: `$TTSSS,fields*HH`, checked before any decoding.

use super::error::{BadSentence, SentenceKind};

/// The longest line accepted, bytes. NMEA 3.01 allows 82 including `$` and CR/LF; real
/// receivers exceed it (the `nmea` crate admits 102), proprietary sentences more.
pub const MAX_SENTENCE_LEN: usize = 200;

/// The XOR of `bytes`: the NMEA checksum of everything between `$` and `*`.
pub fn checksum(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0, |c, b| c ^ b)
}

/// A sentence whose framing and checksum are right.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame<'a> {
    /// The talker id (`GP`, `GN`, …); empty for proprietary sentences (`$P…`).
    pub talker: &'a str,
    /// The sentence type (`GGA`); for proprietary sentences the manufacturer's id and type.
    pub sentence_type: &'a str,
    /// Everything after the first comma up to `*`.
    pub fields: &'a str,
}

impl<'a> Frame<'a> {
    /// Check one line's framing and checksum.
    pub fn parse(line: &'a [u8]) -> Result<Self, BadSentence> {
        let line = trim_ascii(line);
        if line.is_empty() {
            return Err(BadSentence::Empty);
        }
        if line.len() > MAX_SENTENCE_LEN {
            return Err(BadSentence::TooLong { len: line.len() });
        }
        if !line.is_ascii() {
            return Err(BadSentence::NotAscii);
        }
        // Checked ASCII above, so this cannot fail; the error arm keeps it panic-free anyway.
        let line = std::str::from_utf8(line).map_err(|_| BadSentence::NotAscii)?;
        let Some(body) = line.strip_prefix('$') else {
            return Err(BadSentence::NoStart);
        };
        let Some((body, sum)) = body.rsplit_once('*') else {
            return Err(BadSentence::NoChecksum);
        };
        let found = match (sum.len(), u8::from_str_radix(sum, 16)) {
            (2, Ok(v)) => v,
            _ => return Err(BadSentence::NoChecksum),
        };
        let calculated = checksum(body.as_bytes());
        if calculated != found {
            return Err(BadSentence::ChecksumMismatch { calculated, found });
        }
        let (address, fields) = body.split_once(',').unwrap_or((body, ""));
        if !address.bytes().all(|b| b.is_ascii_uppercase() || b.is_ascii_digit()) || address.len() < 2 {
            return Err(BadSentence::BadAddress);
        }
        if let Some(proprietary) = address.strip_prefix('P') {
            return Ok(Frame { talker: "", sentence_type: proprietary, fields });
        }
        if address.len() != 5 {
            return Err(BadSentence::BadAddress);
        }
        let (talker, sentence_type) = address.split_at(2);
        Ok(Frame { talker, sentence_type, fields })
    }

    /// Which sentence kind this is, for counting.
    pub fn kind(&self) -> SentenceKind {
        SentenceKind::of(self.sentence_type)
    }
}

fn trim_ascii(mut b: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = b {
        if first.is_ascii_whitespace() {
            b = rest;
        } else {
            break;
        }
    }
    while let [rest @ .., last] = b {
        if last.is_ascii_whitespace() {
            b = rest;
        } else {
            break;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_known_sentence_checks() {
        // The NMEA reference example (gpsd's documentation): checksum 0x47.
        let f = Frame::parse(b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47").unwrap();
        assert_eq!((f.talker, f.sentence_type), ("GP", "GGA"));
        assert!(f.fields.starts_with("123519,"));
    }

    #[test]
    fn framing_errors_are_named() {
        assert_eq!(Frame::parse(b""), Err(BadSentence::Empty));
        assert_eq!(Frame::parse(b"GPGGA,1*00"), Err(BadSentence::NoStart));
        assert_eq!(Frame::parse(b"$GPGGA,1"), Err(BadSentence::NoChecksum));
        assert_eq!(Frame::parse(b"$GPGGA,1*4"), Err(BadSentence::NoChecksum));
        assert!(matches!(Frame::parse(b"$GPGGA,1*00"), Err(BadSentence::ChecksumMismatch { .. })));
        assert_eq!(Frame::parse("$GPGGA,é*00".as_bytes()), Err(BadSentence::NotAscii));
        let body = "gpGGA,1";
        let line = format!("${body}*{:02X}", checksum(body.as_bytes()));
        assert_eq!(Frame::parse(line.as_bytes()), Err(BadSentence::BadAddress));
        assert!(matches!(Frame::parse(&[b'$'; 300]), Err(BadSentence::TooLong { len: 300 })));
    }
}
