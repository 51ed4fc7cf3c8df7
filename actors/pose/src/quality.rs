//! How good a position fix is: the GGA fix-quality indicator, ordered worst to best.
//!
//! The geolocation actor's `GnssFix` follows MAVLink's `GPS_FIX_TYPE` (2D / 3D fix) and has
//! no place for NMEA's dead-reckoning, manual and simulated codes nor the name "single" an
//! operator reads on a receiver's display, so the pose sources have their own scale, named
//! as NMEA names them.

use std::fmt;

use serde::{Deserialize, Serialize};

/// A fix quality, worst to best (the order `min_fix` compares in).
///
/// The GGA codes (field 6): 0 invalid, 1 single, 2 DGPS, 3 PPS, 4 RTK fixed, 5 RTK float,
/// 6 dead reckoning, 7 manual input, 8 simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FixQuality {
    /// No position (GGA 0).
    Invalid,
    /// A position typed in by hand (GGA 7): nothing measured it.
    Manual,
    /// A receiver's simulator mode (GGA 8).
    Simulation,
    /// Dead reckoning (GGA 6): an INS coasting without GNSS.
    DeadReckoning,
    /// Single-point GNSS (GGA 1), metres of error.
    Single,
    /// Differential GNSS: SBAS or DGPS corrections (GGA 2).
    Dgps,
    /// Precise positioning service (GGA 3).
    Pps,
    /// RTK with float ambiguities (GGA 5), decimetres.
    RtkFloat,
    /// RTK with fixed ambiguities (GGA 4), centimetres.
    RtkFixed,
}

impl FixQuality {
    /// The quality of a GGA fix-quality code; `None` for codes outside 0..=8.
    pub const fn from_gga(code: u8) -> Option<Self> {
        Some(match code {
            0 => FixQuality::Invalid,
            1 => FixQuality::Single,
            2 => FixQuality::Dgps,
            3 => FixQuality::Pps,
            4 => FixQuality::RtkFixed,
            5 => FixQuality::RtkFloat,
            6 => FixQuality::DeadReckoning,
            7 => FixQuality::Manual,
            8 => FixQuality::Simulation,
            _ => return None,
        })
    }

    /// The GGA fix-quality code of this quality.
    pub const fn gga_code(self) -> u8 {
        match self {
            FixQuality::Invalid => 0,
            FixQuality::Single => 1,
            FixQuality::Dgps => 2,
            FixQuality::Pps => 3,
            FixQuality::RtkFixed => 4,
            FixQuality::RtkFloat => 5,
            FixQuality::DeadReckoning => 6,
            FixQuality::Manual => 7,
            FixQuality::Simulation => 8,
        }
    }

    /// Every quality, worst to best.
    pub const ALL: [FixQuality; 9] = [
        FixQuality::Invalid,
        FixQuality::Manual,
        FixQuality::Simulation,
        FixQuality::DeadReckoning,
        FixQuality::Single,
        FixQuality::Dgps,
        FixQuality::Pps,
        FixQuality::RtkFloat,
        FixQuality::RtkFixed,
    ];

    /// How an operator reads it ("RTK fixed", "single").
    pub const fn describe(self) -> &'static str {
        match self {
            FixQuality::Invalid => "no fix",
            FixQuality::Manual => "manual input",
            FixQuality::Simulation => "simulation",
            FixQuality::DeadReckoning => "dead reckoning",
            FixQuality::Single => "single",
            FixQuality::Dgps => "DGPS",
            FixQuality::Pps => "PPS",
            FixQuality::RtkFloat => "RTK float",
            FixQuality::RtkFixed => "RTK fixed",
        }
    }
}

impl fmt::Display for FixQuality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.describe())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gga_codes_round_trip_and_order_is_worst_to_best() {
        for code in 0..=8 {
            assert_eq!(FixQuality::from_gga(code).unwrap().gga_code(), code);
        }
        assert_eq!(FixQuality::from_gga(9), None);
        assert!(FixQuality::RtkFixed > FixQuality::RtkFloat);
        assert!(FixQuality::RtkFloat > FixQuality::Dgps);
        assert!(FixQuality::Dgps > FixQuality::Single);
        assert!(FixQuality::Single > FixQuality::DeadReckoning);
        assert!(FixQuality::ALL.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn config_names_are_kebab_case() {
        #[derive(Deserialize)]
        struct T {
            q: FixQuality,
        }
        let t: T = toml::from_str("q = \"rtk-fixed\"").unwrap();
        assert_eq!(t.q, FixQuality::RtkFixed);
        assert!(toml::from_str::<T>("q = \"rtk\"").is_err());
    }
}
