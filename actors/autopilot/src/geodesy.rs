//! WGS84 to the fleet's ENU frame and back, through `map_3d` (ECEF-based, exact).

use glide_params::Datum;
use map_3d::Ellipsoid;
use nalgebra::Vector3;

/// The fleet's geodetic datum, ready for conversions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetDatum {
    lat0_rad: f64,
    lon0_rad: f64,
    alt0_m: f64,
}

impl FleetDatum {
    /// From the fleet config.
    pub fn new(datum: &Datum) -> Self {
        Self {
            lat0_rad: datum.latitude_deg.to_radians(),
            lon0_rad: datum.longitude_deg.to_radians(),
            alt0_m: datum.altitude_m,
        }
    }

    /// A WGS84 point (degrees, metres above the ellipsoid) in fleet ENU metres.
    pub fn to_enu(&self, latitude_deg: f64, longitude_deg: f64, altitude_m: f64) -> Vector3<f64> {
        let (e, n, u) = map_3d::geodetic2enu(
            latitude_deg.to_radians(),
            longitude_deg.to_radians(),
            altitude_m,
            self.lat0_rad,
            self.lon0_rad,
            self.alt0_m,
            Ellipsoid::WGS84,
        );
        Vector3::new(e, n, u)
    }

    /// A fleet ENU point as WGS84 (latitude °, longitude °, metres above the ellipsoid).
    pub fn to_geodetic(&self, enu: Vector3<f64>) -> (f64, f64, f64) {
        let (lat, lon, alt) =
            map_3d::enu2geodetic(enu.x, enu.y, enu.z, self.lat0_rad, self.lon0_rad, self.alt0_m, Ellipsoid::WGS84);
        (lat.to_degrees(), lon.to_degrees(), alt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn datum_is_origin_and_round_trips() {
        let d = FleetDatum::new(&Datum::default());
        let o = Datum::default();
        assert!(d.to_enu(o.latitude_deg, o.longitude_deg, o.altitude_m).norm() < 1e-6);
        let p = Vector3::new(120.0, -45.0, 15.0);
        let (lat, lon, alt) = d.to_geodetic(p);
        assert!((d.to_enu(lat, lon, alt) - p).norm() < 1e-6);
    }

    #[test]
    fn one_millidegree_north_is_about_111_m() {
        // Hand check: a meridian degree at 32.9° N is 110.9 km (WGS84 tables), so 0.001° ≈ 110.9 m.
        let o = Datum::default();
        let d = FleetDatum::new(&o);
        let p = d.to_enu(o.latitude_deg + 0.001, o.longitude_deg, o.altitude_m);
        assert!((p.y - 110.9).abs() < 0.2 && p.x.abs() < 1e-6 && p.z.abs() < 0.01, "{p:?}");
    }
}
