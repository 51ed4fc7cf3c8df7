//! NMEA-0183 sentences from a GNSS/INS receiver, checked and decoded.
//!
//! [`parse_line`] takes one line (without CR/LF), checks its framing and checksum itself
//! ([`frame`]), then decodes:
//!
//! * GGA, RMC, GST and HDT through the `nmea` crate (0.7, the maintained NMEA parser of the
//!   Rust ecosystem, built with only those sentences);
//! * THS here ([`ths`]): the `nmea` crate has no THS parser, and THS — true heading with a
//!   mode indicator, the IEC 61162-1 successor of HDT that dual-antenna units send — is a
//!   two-field sentence, so it is parsed by hand rather than taking a second crate.
//!
//! Any talker is accepted (GP, GN, GL, GA, GB, IN, HE, …): receivers differ in which they
//! use for the same sentence. Other sentence types are [`Sentence::Other`], not errors.
//! Nothing here panics on any input (property-tested and fuzzed).

pub mod error;
pub mod frame;
pub mod ths;

pub use error::{BadCounts, BadSentence};
pub use frame::{checksum, Frame};
pub use ths::ThsMode;

use chrono::{Datelike, NaiveTime, Timelike};

use crate::quality::FixQuality;

/// Knots to metres per second (1 kn = 1852 m / 3600 s).
pub const KNOT_MPS: f64 = 1852.0 / 3600.0;

/// UTC time of day of an epoch, milliseconds since midnight.
pub type UtcMillis = u32;

/// A GGA sentence: the position fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gga {
    /// UTC time of the fix.
    pub utc_ms: Option<UtcMillis>,
    /// Latitude, degrees (north positive); `None` with no fix.
    pub latitude_deg: Option<f64>,
    /// Longitude, degrees (east positive).
    pub longitude_deg: Option<f64>,
    /// Fix quality (field 6).
    pub quality: FixQuality,
    /// Satellites used.
    pub satellites: Option<u32>,
    /// Horizontal dilution of precision (a geometry factor, not an error in metres).
    pub hdop: Option<f64>,
    /// Antenna height above mean sea level (the geoid), metres.
    pub altitude_msl_m: Option<f64>,
    /// Geoid height above the WGS84 ellipsoid, metres.
    pub geoid_separation_m: Option<f64>,
}

impl Gga {
    /// Height above the WGS84 ellipsoid, `H + N` (metres); the geoid separation counts as 0
    /// when the receiver leaves it out (some report ellipsoidal height in the altitude field
    /// and an empty separation).
    pub fn ellipsoidal_height_m(&self) -> Option<f64> {
        self.altitude_msl_m.map(|h| h + self.geoid_separation_m.unwrap_or(0.0))
    }
}

/// An RMC sentence: the recommended minimum, here for speed and course.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rmc {
    /// UTC time of the fix.
    pub utc_ms: Option<UtcMillis>,
    /// Date as (year, month, day).
    pub date: Option<(i32, u32, u32)>,
    /// Status `A` (valid); `V` is a receiver's warning that the data are not to be used.
    pub valid: bool,
    /// Speed over ground, m/s.
    pub speed_mps: Option<f64>,
    /// Course over ground, degrees clockwise from true north.
    pub course_deg: Option<f64>,
}

/// A GST sentence: the receiver's estimate of its position error (1σ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gst {
    /// UTC time of the fix it describes.
    pub utc_ms: Option<UtcMillis>,
    /// Latitude error, metres.
    pub sigma_lat_m: Option<f64>,
    /// Longitude error, metres.
    pub sigma_lon_m: Option<f64>,
}

impl Gst {
    /// The horizontal error as a distance root mean square, √(σ_lat² + σ_lon²), metres.
    pub fn horizontal_sigma_m(&self) -> Option<f64> {
        Some(self.sigma_lat_m?.hypot(self.sigma_lon_m?))
    }
}

/// A true heading from HDT or THS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueHeading {
    /// Degrees clockwise from true north, in [0, 360).
    pub heading_deg: f64,
    /// THS's mode indicator; HDT has none and counts as autonomous.
    pub mode: ThsMode,
}

/// One decoded sentence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sentence {
    /// A position fix.
    Gga(Gga),
    /// Speed and course.
    Rmc(Rmc),
    /// Position error.
    Gst(Gst),
    /// True heading (HDT or THS).
    Heading(TrueHeading),
    /// A well-formed sentence of a type this source does not use (GSV, VTG, proprietary…).
    Other,
}

/// Parse one line (the CR/LF already removed; surrounding whitespace is tolerated).
pub fn parse_line(line: &[u8]) -> Result<Sentence, BadSentence> {
    let frame = Frame::parse(line)?;
    match frame.sentence_type {
        "GGA" => decode_gga(&frame).map(Sentence::Gga),
        "RMC" => decode_rmc(&frame).map(Sentence::Rmc),
        "GST" => decode_gst(&frame).map(Sentence::Gst),
        "HDT" => decode_hdt(&frame).map(Sentence::Heading),
        "THS" => ths::parse(frame.fields).map(Sentence::Heading),
        _ => Ok(Sentence::Other),
    }
}

/// Hand a checked frame to the `nmea` crate under the `GP` talker (it knows only a few
/// talker ids, and the talker does not change the fields).
fn crate_parse(frame: &Frame<'_>) -> Result<::nmea::ParseResult, BadSentence> {
    let body = format!("GP{},{}", frame.sentence_type, frame.fields);
    let line = format!("${body}*{:02X}", checksum(body.as_bytes()));
    ::nmea::parse_str(&line).map_err(|_| BadSentence::Malformed(frame.kind()))
}

fn utc_ms(t: Option<NaiveTime>) -> Option<UtcMillis> {
    t.map(|t| t.num_seconds_from_midnight() * 1000 + (t.nanosecond() / 1_000_000).min(999))
}

fn decode_gga(frame: &Frame<'_>) -> Result<Gga, BadSentence> {
    let ::nmea::ParseResult::GGA(g) = crate_parse(frame)? else {
        return Err(BadSentence::Malformed(frame.kind()));
    };
    let code = frame.fields.split(',').nth(5).and_then(|f| f.parse::<u8>().ok());
    let quality = code.and_then(FixQuality::from_gga).ok_or(BadSentence::Malformed(frame.kind()))?;
    let finite = |v: Option<f32>| v.map(f64::from).filter(|v| v.is_finite());
    // The crate reads heights as f32 (7 digits); re-read them as f64 from the fields.
    let field_f64 =
        |i: usize| frame.fields.split(',').nth(i).and_then(|f| f.parse::<f64>().ok()).filter(|v| v.is_finite());
    Ok(Gga {
        utc_ms: utc_ms(g.fix_time),
        latitude_deg: g.latitude,
        longitude_deg: g.longitude,
        quality,
        satellites: g.fix_satellites,
        hdop: finite(g.hdop),
        altitude_msl_m: g.altitude.and(field_f64(8)),
        geoid_separation_m: g.geoid_separation.and(field_f64(10)),
    })
}

fn decode_rmc(frame: &Frame<'_>) -> Result<Rmc, BadSentence> {
    let ::nmea::ParseResult::RMC(r) = crate_parse(frame)? else {
        return Err(BadSentence::Malformed(frame.kind()));
    };
    let finite = |v: Option<f32>| v.map(f64::from).filter(|v| v.is_finite());
    Ok(Rmc {
        utc_ms: utc_ms(r.fix_time),
        date: r.fix_date.map(|d| (d.year(), d.month(), d.day())),
        valid: r.status_of_fix != ::nmea::sentences::rmc::RmcStatusOfFix::Invalid,
        speed_mps: finite(r.speed_over_ground).filter(|v| *v >= 0.0).map(|kn| kn * KNOT_MPS),
        course_deg: finite(r.true_course),
    })
}

fn decode_gst(frame: &Frame<'_>) -> Result<Gst, BadSentence> {
    let ::nmea::ParseResult::GST(s) = crate_parse(frame)? else {
        return Err(BadSentence::Malformed(frame.kind()));
    };
    let sigma = |v: Option<f32>| v.map(f64::from).filter(|v| v.is_finite() && *v >= 0.0);
    Ok(Gst { utc_ms: utc_ms(s.time), sigma_lat_m: sigma(s.lat_sd), sigma_lon_m: sigma(s.long_sd) })
}

fn decode_hdt(frame: &Frame<'_>) -> Result<TrueHeading, BadSentence> {
    let ::nmea::ParseResult::HDT(h) = crate_parse(frame)? else {
        return Err(BadSentence::Malformed(frame.kind()));
    };
    // Re-read as f64 for the same reason as GGA's heights.
    let deg = frame.fields.split(',').next().and_then(|f| f.parse::<f64>().ok());
    match (h.heading, deg) {
        (Some(_), Some(d)) if d.is_finite() && (0.0..=360.0).contains(&d) => {
            Ok(TrueHeading { heading_deg: d.rem_euclid(360.0), mode: ThsMode::Autonomous })
        }
        // An empty heading field: the unit has no heading solution.
        (None, _) => Err(BadSentence::NoSolution(frame.kind())),
        _ => Err(BadSentence::Malformed(frame.kind())),
    }
}
