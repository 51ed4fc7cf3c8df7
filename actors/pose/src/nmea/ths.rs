//! THS: true heading and status, `$--THS,x.x,a*hh` (IEC 61162-1 / NMEA 0183 4.x).
//!
//! The `nmea` crate has no THS, so it is decoded here: field 1 is the heading in degrees
//! from true north, field 2 the mode indicator.

use super::error::{BadSentence, SentenceKind};
use super::TrueHeading;

/// THS's mode indicator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ThsMode {
    /// `A`: autonomous, a measured heading.
    Autonomous,
    /// `E`: estimated (dead reckoning), the unit is coasting on its gyro.
    Estimated,
    /// `M`: entered by hand.
    Manual,
    /// `S`: the unit's simulator.
    Simulator,
    /// `V`: not valid.
    NotValid,
}

impl ThsMode {
    /// The mode of an indicator letter.
    pub fn from_letter(letter: &str) -> Option<Self> {
        Some(match letter {
            "A" => ThsMode::Autonomous,
            "E" => ThsMode::Estimated,
            "M" => ThsMode::Manual,
            "S" => ThsMode::Simulator,
            "V" => ThsMode::NotValid,
            _ => return None,
        })
    }

    /// The indicator letter.
    pub const fn letter(self) -> char {
        match self {
            ThsMode::Autonomous => 'A',
            ThsMode::Estimated => 'E',
            ThsMode::Manual => 'M',
            ThsMode::Simulator => 'S',
            ThsMode::NotValid => 'V',
        }
    }

    /// Whether a heading in this mode measures the vehicle (autonomous, or estimated: an INS
    /// coasting for a short while is still a heading).
    pub const fn is_measured(self) -> bool {
        matches!(self, ThsMode::Autonomous | ThsMode::Estimated)
    }
}

/// Decode THS's fields (after `THS,`).
pub fn parse(fields: &str) -> Result<TrueHeading, BadSentence> {
    let kind = SentenceKind::Ths;
    let mut it = fields.split(',');
    let (Some(heading), Some(mode), None) = (it.next(), it.next(), it.next()) else {
        return Err(BadSentence::Malformed(kind));
    };
    let mode = ThsMode::from_letter(mode).ok_or(BadSentence::Malformed(kind))?;
    if mode == ThsMode::NotValid || !mode.is_measured() || heading.is_empty() {
        return Err(BadSentence::NoSolution(kind));
    }
    let deg: f64 = heading.parse().map_err(|_| BadSentence::Malformed(kind))?;
    if !(deg.is_finite() && (0.0..=360.0).contains(&deg)) {
        return Err(BadSentence::Malformed(kind));
    }
    Ok(TrueHeading { heading_deg: deg.rem_euclid(360.0), mode })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_and_values() {
        assert_eq!(parse("77.52,A"), Ok(TrueHeading { heading_deg: 77.52, mode: ThsMode::Autonomous }));
        assert_eq!(parse("360.0,E").unwrap().heading_deg, 0.0);
        assert_eq!(parse(",V"), Err(BadSentence::NoSolution(SentenceKind::Ths)));
        assert_eq!(parse("12.0,V"), Err(BadSentence::NoSolution(SentenceKind::Ths)));
        assert_eq!(parse("12.0,M"), Err(BadSentence::NoSolution(SentenceKind::Ths)));
        assert_eq!(parse("12.0,X"), Err(BadSentence::Malformed(SentenceKind::Ths)));
        assert_eq!(parse("400,A"), Err(BadSentence::Malformed(SentenceKind::Ths)));
        assert_eq!(parse("12.0"), Err(BadSentence::Malformed(SentenceKind::Ths)));
        assert_eq!(parse("1,A,2"), Err(BadSentence::Malformed(SentenceKind::Ths)));
    }
}
