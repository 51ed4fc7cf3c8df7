//! Geodetic positions in the fleet's ENU frame, true headings as ENU yaw, and the antenna's
//! lever arm.
//!
//! The conversion is the one the autopilot uses for PX4's positions: `map_3d`'s exact
//! WGS84 → ECEF → ENU about the fleet datum (`glide_params::Datum`, ellipsoidal height), so
//! a point means the same on every vehicle of the fleet.

use std::f64::consts::{PI, TAU};

use glide_params::Datum;
use map_3d::Ellipsoid;

use crate::config::AntennaOffset;

/// The fleet datum, ready for conversions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetEnu {
    lat0_rad: f64,
    lon0_rad: f64,
    alt0_m: f64,
}

impl FleetEnu {
    /// About the fleet's datum.
    pub fn new(datum: &Datum) -> Self {
        Self {
            lat0_rad: datum.latitude_deg.to_radians(),
            lon0_rad: datum.longitude_deg.to_radians(),
            alt0_m: datum.altitude_m,
        }
    }

    /// A WGS84 point (degrees, metres above the ellipsoid) as fleet ENU metres `[e, n, u]`.
    pub fn to_enu(&self, latitude_deg: f64, longitude_deg: f64, height_m: f64) -> [f64; 3] {
        let (e, n, u) = map_3d::geodetic2enu(
            latitude_deg.to_radians(),
            longitude_deg.to_radians(),
            height_m,
            self.lat0_rad,
            self.lon0_rad,
            self.alt0_m,
            Ellipsoid::WGS84,
        );
        [e, n, u]
    }

    /// Fleet ENU metres as WGS84 (latitude °, longitude °, metres above the ellipsoid).
    pub fn to_geodetic(&self, enu: [f64; 3]) -> (f64, f64, f64) {
        let (lat, lon, h) =
            map_3d::enu2geodetic(enu[0], enu[1], enu[2], self.lat0_rad, self.lon0_rad, self.alt0_m, Ellipsoid::WGS84);
        (lat.to_degrees(), lon.to_degrees(), h)
    }
}

/// Wrap an angle into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// A true heading (degrees clockwise from north) as ENU yaw (radians, 0 = east, π/2 =
/// north, counter-clockwise), in (−π, π].
pub fn true_heading_to_yaw(heading_deg: f64) -> f64 {
    wrap_pi(PI / 2.0 - heading_deg.to_radians())
}

/// ENU yaw (radians) as a true heading, degrees clockwise from north in [0, 360).
pub fn yaw_to_true_heading(yaw_rad: f64) -> f64 {
    let d = (90.0 - yaw_rad.to_degrees()).rem_euclid(360.0);
    // rem_euclid may round up to exactly 360.0 for tiny negative inputs.
    if d >= 360.0 {
        0.0
    } else {
        d
    }
}

/// The antenna's offset from the body centre, rotated into ENU for a vehicle at `yaw_rad`
/// (level: roll and pitch are not known from GNSS and are small on a cart).
pub fn offset_enu(offset: &AntennaOffset, yaw_rad: f64) -> [f64; 3] {
    let (s, c) = yaw_rad.sin_cos();
    [offset.forward_m * c - offset.left_m * s, offset.forward_m * s + offset.left_m * c, offset.up_m]
}

/// The body centre of a vehicle whose antenna is at `antenna` (ENU) and which heads `yaw_rad`.
pub fn antenna_to_body(antenna: [f64; 3], offset: &AntennaOffset, yaw_rad: f64) -> [f64; 3] {
    let o = offset_enu(offset, yaw_rad);
    [antenna[0] - o[0], antenna[1] - o[1], antenna[2] - o[2]]
}

/// Where the antenna of a vehicle with its body centre at `body` (ENU), heading `yaw_rad`, is.
pub fn body_to_antenna(body: [f64; 3], offset: &AntennaOffset, yaw_rad: f64) -> [f64; 3] {
    let o = offset_enu(offset, yaw_rad);
    [body[0] + o[0], body[1] + o[1], body[2] + o[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_datum_is_the_origin_and_a_point_round_trips() {
        let d = Datum::default();
        let f = FleetEnu::new(&d);
        let o = f.to_enu(d.latitude_deg, d.longitude_deg, d.altitude_m);
        assert!(o.iter().all(|v| v.abs() < 1e-6), "{o:?}");
        let p = [123.4, -56.7, 2.5];
        let (lat, lon, h) = f.to_geodetic(p);
        let q = f.to_enu(lat, lon, h);
        assert!((0..3).all(|i| (p[i] - q[i]).abs() < 1e-6));
    }

    #[test]
    fn headings_map_north_to_half_pi_and_east_to_zero() {
        let cases = [
            (0.0, PI / 2.0),
            (90.0, 0.0),
            (180.0, -PI / 2.0),
            (270.0, PI),
            (45.0, PI / 4.0),
            (359.0, 91f64.to_radians()),
        ];
        for (deg, yaw) in cases {
            assert!((true_heading_to_yaw(deg) - yaw).abs() < 1e-12, "{deg} → {}", true_heading_to_yaw(deg));
            assert!((yaw_to_true_heading(yaw) - deg).abs() < 1e-9, "{yaw} → {}", yaw_to_true_heading(yaw));
        }
    }

    #[test]
    fn the_lever_arm_moves_the_antenna_to_the_centre() {
        // Antenna 1 m ahead and 0.5 m left of centre; the cart heads north.
        let off = AntennaOffset { forward_m: 1.0, left_m: 0.5, up_m: 1.8 };
        let body = antenna_to_body([10.0, 20.0, 2.0], &off, PI / 2.0);
        // Ahead is north, left is west: the centre is 1 m south and 0.5 m east of the antenna.
        assert!((body[0] - 10.5).abs() < 1e-12 && (body[1] - 19.0).abs() < 1e-12 && (body[2] - 0.2).abs() < 1e-12);
        let back = body_to_antenna(body, &off, PI / 2.0);
        assert!((back[0] - 10.0).abs() < 1e-12 && (back[1] - 20.0).abs() < 1e-12);
    }
}
