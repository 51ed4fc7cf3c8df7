//! Why a line was not a usable sentence, and the counts of each reason.

use std::fmt;

/// The sentence types a malformed or empty sentence is counted under.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SentenceKind {
    /// GGA.
    Gga,
    /// RMC.
    Rmc,
    /// GST.
    Gst,
    /// HDT.
    Hdt,
    /// THS.
    Ths,
    /// Any other type.
    Other,
}

impl SentenceKind {
    /// The kind of a sentence type (`"GGA"`).
    pub fn of(sentence_type: &str) -> Self {
        match sentence_type {
            "GGA" => SentenceKind::Gga,
            "RMC" => SentenceKind::Rmc,
            "GST" => SentenceKind::Gst,
            "HDT" => SentenceKind::Hdt,
            "THS" => SentenceKind::Ths,
            _ => SentenceKind::Other,
        }
    }
}

impl fmt::Display for SentenceKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SentenceKind::Gga => "GGA",
            SentenceKind::Rmc => "RMC",
            SentenceKind::Gst => "GST",
            SentenceKind::Hdt => "HDT",
            SentenceKind::Ths => "THS",
            SentenceKind::Other => "other",
        })
    }
}

/// Why one line was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum BadSentence {
    /// Nothing but whitespace.
    #[error("empty line")]
    Empty,
    /// Longer than the line limit.
    #[error("line of {len} bytes is too long")]
    TooLong {
        /// Its length, bytes.
        len: usize,
    },
    /// Bytes outside ASCII (line noise, a wrong baud rate).
    #[error("non-ASCII bytes")]
    NotAscii,
    /// Does not start with `$`.
    #[error("no `$` at the start")]
    NoStart,
    /// No `*HH` checksum at the end.
    #[error("no `*HH` checksum")]
    NoChecksum,
    /// The checksum does not match the sentence.
    #[error("checksum mismatch: calculated {calculated:02X}, found {found:02X}")]
    ChecksumMismatch {
        /// The XOR of the sentence's bytes.
        calculated: u8,
        /// The checksum the line carries.
        found: u8,
    },
    /// The address field is not a talker id and sentence type.
    #[error("not a talker id and sentence type")]
    BadAddress,
    /// The fields do not follow the sentence's format.
    #[error("malformed {0} sentence")]
    Malformed(SentenceKind),
    /// A well-formed sentence that says it has no valid value (an empty or `V` heading).
    #[error("{0} sentence without a valid solution")]
    NoSolution(SentenceKind),
}

/// How many lines were rejected, by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BadCounts {
    /// Empty lines.
    pub empty: u64,
    /// Lines over the limit.
    pub too_long: u64,
    /// Lines with non-ASCII bytes.
    pub not_ascii: u64,
    /// Lines without `$`.
    pub no_start: u64,
    /// Lines without a checksum.
    pub no_checksum: u64,
    /// Lines whose checksum does not match.
    pub checksum_mismatch: u64,
    /// Lines with an unusable address field.
    pub bad_address: u64,
    /// Sentences with malformed fields.
    pub malformed: u64,
    /// Sentences without a valid value.
    pub no_solution: u64,
}

impl BadCounts {
    /// Count one rejection.
    pub fn count(&mut self, why: &BadSentence) {
        *self.slot(why) += 1;
    }

    /// The counter a reason is counted in.
    fn slot(&mut self, why: &BadSentence) -> &mut u64 {
        match why {
            BadSentence::Empty => &mut self.empty,
            BadSentence::TooLong { .. } => &mut self.too_long,
            BadSentence::NotAscii => &mut self.not_ascii,
            BadSentence::NoStart => &mut self.no_start,
            BadSentence::NoChecksum => &mut self.no_checksum,
            BadSentence::ChecksumMismatch { .. } => &mut self.checksum_mismatch,
            BadSentence::BadAddress => &mut self.bad_address,
            BadSentence::Malformed(_) => &mut self.malformed,
            BadSentence::NoSolution(_) => &mut self.no_solution,
        }
    }

    /// Every line rejected, for any reason.
    pub fn total(&self) -> u64 {
        self.empty
            + self.too_long
            + self.not_ascii
            + self.no_start
            + self.no_checksum
            + self.checksum_mismatch
            + self.bad_address
            + self.malformed
            + self.no_solution
    }
}
