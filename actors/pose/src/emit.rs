//! NMEA-0183 from a true pose: what a receiver on the vehicle would send.
//!
//! The simulator emits these over UDP so that the real NMEA source runs in simulation, and
//! tests use them for round trips. Positions are written with 7 decimals of arc minutes
//! (about 0.2 mm), heights with millimetres, headings with a thousandth of a degree.

use glide_params::Datum;

use crate::config::AntennaOffset;
use crate::enu::{body_to_antenna, yaw_to_true_heading, FleetEnu};
use crate::nmea::{checksum, ThsMode, UtcMillis, KNOT_MPS};
use crate::quality::FixQuality;

/// A sentence body (`GNGGA,…`, between `$` and `*`) framed with its checksum.
pub fn frame(body: &str) -> String {
    format!("${body}*{:02X}", checksum(body.as_bytes()))
}

fn hhmmss(utc_ms: UtcMillis) -> String {
    let ms = utc_ms % 86_400_000;
    format!("{:02}{:02}{:02}.{:02}", ms / 3_600_000, ms / 60_000 % 60, ms / 1000 % 60, ms % 1000 / 10)
}

/// `ddmm.mmmmmmm,N` (or `dddmm…,E` with `deg_digits` 3).
fn angle(value_deg: f64, deg_digits: usize, pos: char, neg: char) -> String {
    let hemi = if value_deg < 0.0 { neg } else { pos };
    // Round once, in units of 1e-7 minutes, so 59.99999999' never prints as 60'.
    let units = (value_deg.abs() * 60.0 * 1e7).round() as u64;
    let per_deg = 60 * 10_000_000;
    let (deg, rest) = (units / per_deg, units % per_deg);
    format!("{deg:0deg_digits$}{:02}.{:07},{hemi}", rest / 10_000_000, rest % 10_000_000)
}

/// What one epoch of a simulated receiver says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmitInput {
    /// UTC time of day, milliseconds.
    pub utc_ms: UtcMillis,
    /// UTC date (year, month, day).
    pub date: (i32, u32, u32),
    /// The body centre, fleet ENU metres.
    pub body_enu_m: [f64; 3],
    /// ENU yaw, radians.
    pub yaw_rad: f64,
    /// Speed over ground, m/s.
    pub speed_mps: f64,
    /// The fix quality to report.
    pub quality: FixQuality,
    /// Satellites to report.
    pub satellites: u32,
    /// HDOP to report.
    pub hdop: f64,
}

/// Writes GGA, RMC and HDT for a vehicle about the fleet datum.
#[derive(Debug, Clone)]
pub struct NmeaEmitter {
    enu: FleetEnu,
    antenna: AntennaOffset,
    talker: String,
}

impl NmeaEmitter {
    /// An emitter about `datum` for an antenna at `antenna` on the body; talker `GN`.
    pub fn new(datum: &Datum, antenna: AntennaOffset) -> Self {
        Self { enu: FleetEnu::new(datum), antenna, talker: "GN".into() }
    }

    /// The same, with another talker id (two upper-case letters; others are replaced by `GN`).
    pub fn with_talker(mut self, talker: &str) -> Self {
        if talker.len() == 2 && talker.bytes().all(|b| b.is_ascii_uppercase()) {
            talker.clone_into(&mut self.talker);
        }
        self
    }

    /// The epoch's sentences, in the order GGA, RMC, HDT (no CR/LF).
    pub fn epoch(&self, input: &EmitInput) -> [String; 3] {
        let antenna = body_to_antenna(input.body_enu_m, &self.antenna, input.yaw_rad);
        let (lat, lon, h) = self.enu.to_geodetic(antenna);
        let heading = yaw_to_true_heading(input.yaw_rad);
        [
            self.gga(input.utc_ms, lat, lon, h, input.quality, input.satellites, input.hdop),
            self.rmc(
                input.utc_ms,
                input.date,
                lat,
                lon,
                input.speed_mps,
                heading,
                input.quality != FixQuality::Invalid,
            ),
            self.hdt(heading),
        ]
    }

    /// A GGA sentence. The height is written as altitude `h` with a geoid separation of 0
    /// (ellipsoidal height = altitude + separation, as a receiver without a geoid model does).
    #[allow(clippy::too_many_arguments)]
    pub fn gga(
        &self,
        utc_ms: UtcMillis,
        lat: f64,
        lon: f64,
        h: f64,
        quality: FixQuality,
        satellites: u32,
        hdop: f64,
    ) -> String {
        frame(&format!(
            "{}GGA,{},{},{},{},{:02},{:.1},{:.3},M,0.000,M,,",
            self.talker,
            hhmmss(utc_ms),
            angle(lat, 2, 'N', 'S'),
            angle(lon, 3, 'E', 'W'),
            quality.gga_code(),
            satellites.min(99),
            hdop,
            h
        ))
    }

    /// An RMC sentence (speed in knots, course in degrees true, mode indicator from `valid`).
    #[allow(clippy::too_many_arguments)]
    pub fn rmc(
        &self,
        utc_ms: UtcMillis,
        date: (i32, u32, u32),
        lat: f64,
        lon: f64,
        speed_mps: f64,
        course_deg: f64,
        valid: bool,
    ) -> String {
        let (y, m, d) = date;
        frame(&format!(
            "{}RMC,{},{},{},{},{:.3},{:.3},{:02}{:02}{:02},,,{}",
            self.talker,
            hhmmss(utc_ms),
            if valid { 'A' } else { 'V' },
            angle(lat, 2, 'N', 'S'),
            angle(lon, 3, 'E', 'W'),
            speed_mps.max(0.0) / KNOT_MPS,
            course_deg,
            d,
            m,
            y.rem_euclid(100),
            if valid { 'D' } else { 'N' }
        ))
    }

    /// An HDT sentence.
    pub fn hdt(&self, heading_deg: f64) -> String {
        frame(&format!("{}HDT,{:.3},T", self.talker, heading_deg))
    }

    /// A THS sentence.
    pub fn ths(&self, heading_deg: f64, mode: ThsMode) -> String {
        frame(&format!("{}THS,{:.3},{}", self.talker, heading_deg, mode.letter()))
    }

    /// A GST sentence with the same `sigma_m` in latitude and longitude (and height).
    pub fn gst(&self, utc_ms: UtcMillis, sigma_m: f64) -> String {
        frame(&format!(
            "{}GST,{},{s:.3},{s:.3},{s:.3},0.0,{s:.3},{s:.3},{s:.3}",
            self.talker,
            hhmmss(utc_ms),
            s = sigma_m
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_and_times_are_formatted_as_receivers_do() {
        assert_eq!(angle(48.1173, 2, 'N', 'S'), "4807.0380000,N");
        assert_eq!(angle(-117.234, 3, 'E', 'W'), "11714.0400000,W");
        // Rounding carries into the degrees.
        assert_eq!(angle(32.999_999_999_99, 2, 'N', 'S'), "3300.0000000,N");
        assert_eq!(hhmmss(12 * 3_600_000 + 35 * 60_000 + 19_250), "123519.25");
    }
}
