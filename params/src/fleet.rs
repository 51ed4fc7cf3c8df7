//! The fleet every vehicle's config shares: one fleet file (`config/fleet.toml`) that each
//! vehicle file names (`fleet = "fleet.toml"`, relative to the vehicle file).

use glide_messages::{Area, Point2};
use serde::{Deserialize, Serialize};

use crate::{Validate, Validator};

/// What a vehicle does in the fleet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// The ground ego-vehicle (golf cart under PACMOD).
    Ugv,
    /// A goal-searching UAV: detection and georeferencing.
    UavSearch,
    /// A terrain-scouting UAV: flies ahead of the ground vehicle's plan.
    UavScout,
}

impl Role {
    /// The name used in config files and service names.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Ugv => "ugv",
            Role::UavSearch => "uav-search",
            Role::UavScout => "uav-scout",
        }
    }
}

/// The common ENU origin of the fleet (WGS84).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Datum {
    /// Latitude, degrees.
    pub latitude_deg: f64,
    /// Longitude, degrees.
    pub longitude_deg: f64,
    /// Altitude above the WGS84 ellipsoid, metres.
    pub altitude_m: f64,
}

impl Default for Datum {
    fn default() -> Self {
        // UC San Diego, where the paper's field trials ran.
        Self { latitude_deg: 32.8801, longitude_deg: -117.2340, altitude_m: 100.0 }
    }
}

/// One vehicle of the fleet.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleEntry {
    /// Unique name, used in service names (`glide/<fleet>/<vehicle>/…`).
    pub name: String,
    /// Unique number on the wire.
    pub id: u16,
    /// What it does.
    pub role: Role,
}

/// What all vehicles of one fleet agree on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FleetConfig {
    /// Fleet name, the first part of every service name.
    pub name: String,
    /// The common ENU origin.
    pub datum: Datum,
    /// Every vehicle of the fleet.
    pub vehicles: Vec<VehicleEntry>,
    /// The operating area no vehicle leaves, as fleet ENU vertices `[[east, north], ...]`
    /// in metres; at most one of this and `area_wgs84_deg`. Empty (both): no area.
    pub area_enu_m: Vec<[f64; 2]>,
    /// The operating area as WGS84 vertices `[[latitude, longitude], ...]` in degrees,
    /// converted to fleet ENU with the datum.
    pub area_wgs84_deg: Vec<[f64; 2]>,
}

impl Default for FleetConfig {
    fn default() -> Self {
        Self {
            name: "glide".into(),
            datum: Datum::default(),
            vehicles: vec![
                VehicleEntry { name: "ugv".into(), id: 1, role: Role::Ugv },
                VehicleEntry { name: "uav-search".into(), id: 2, role: Role::UavSearch },
                VehicleEntry { name: "uav-scout".into(), id: 3, role: Role::UavScout },
            ],
            area_enu_m: Vec::new(),
            area_wgs84_deg: Vec::new(),
        }
    }
}

impl FleetConfig {
    /// The fleet a vehicle file at `vehicle_file` names (`file`, relative to the vehicle
    /// file's folder), loaded and validated; the default fleet when it names none.
    pub fn load_named(
        vehicle_file: &std::path::Path,
        file: Option<&std::path::Path>,
    ) -> Result<Self, crate::ConfigError> {
        match file {
            None => Ok(Self::default()),
            Some(f) => {
                let base = vehicle_file.parent().unwrap_or_else(|| std::path::Path::new("."));
                crate::load_toml(&base.join(f))
            }
        }
    }

    /// The operating area in fleet ENU, when the file gives one; an error names what is
    /// wrong with it (validation reports the same).
    pub fn area(&self) -> Result<Option<Area>, String> {
        let ring: Vec<Point2> = match (self.area_enu_m.is_empty(), self.area_wgs84_deg.is_empty()) {
            (true, true) => return Ok(None),
            (false, false) => return Err("give `area_enu_m` or `area_wgs84_deg`, not both".into()),
            (false, true) => self.area_enu_m.iter().map(|v| Point2::new(v[0], v[1])).collect(),
            (true, false) => {
                let d = &self.datum;
                let (lat0, lon0) = (d.latitude_deg.to_radians(), d.longitude_deg.to_radians());
                self.area_wgs84_deg
                    .iter()
                    .map(|v| {
                        let (lat, lon) = (v[0].to_radians(), v[1].to_radians());
                        let (e, n, _) = map_3d::geodetic2enu(
                            lat,
                            lon,
                            d.altitude_m,
                            lat0,
                            lon0,
                            d.altitude_m,
                            map_3d::Ellipsoid::WGS84,
                        );
                        Point2::new(e, n)
                    })
                    .collect()
            }
        };
        Area::new(ring).map(Some).map_err(|e| e.to_string())
    }

    /// The vehicle called `name`.
    pub fn vehicle(&self, name: &str) -> Option<&VehicleEntry> {
        self.vehicles.iter().find(|v| v.name == name)
    }

    /// The first vehicle with `role`.
    pub fn first_with_role(&self, role: Role) -> Option<&VehicleEntry> {
        self.vehicles.iter().find(|v| v.role == role)
    }
}

fn is_service_name_part(s: &str) -> bool {
    !s.is_empty() && s.len() <= 64 && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
}

impl Validate for FleetConfig {
    fn validate(&self, v: &mut Validator) {
        v.check("name", is_service_name_part(&self.name), "must be 1-64 characters of a-z, A-Z, 0-9, '-' or '_'");
        v.range("datum.latitude_deg", self.datum.latitude_deg, -90.0, 90.0);
        v.range("datum.longitude_deg", self.datum.longitude_deg, -180.0, 180.0);
        v.range("datum.altitude_m", self.datum.altitude_m, -500.0, 9000.0);
        v.check("vehicles", !self.vehicles.is_empty(), "the fleet needs at least one vehicle");
        if let Err(why) = self.area() {
            let key = if self.area_enu_m.is_empty() { "area_wgs84_deg" } else { "area_enu_m" };
            v.fail(key, why);
        }
        for (i, a) in self.vehicles.iter().enumerate() {
            let key = format!("vehicles[{i}]");
            v.check(
                &format!("{key}.name"),
                is_service_name_part(&a.name),
                "must be 1-64 characters of a-z, 0-9, '-' or '_'",
            );
            if self.vehicles[..i].iter().any(|b| b.name == a.name) {
                v.fail(&format!("{key}.name"), format!("duplicate vehicle name `{}`", a.name));
            }
            if self.vehicles[..i].iter().any(|b| b.id == a.id) {
                v.fail(&format!("{key}.id"), format!("duplicate vehicle id {}", a.id));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_area_in_wgs84_lands_where_the_same_area_in_enu_does() {
        let d = Datum::default();
        // About 111 m per 0.001 degree of latitude; a degree of longitude is cos(lat) shorter.
        let (dlat, dlon) = (0.001, 0.001);
        let wgs = FleetConfig {
            area_wgs84_deg: vec![
                [d.latitude_deg, d.longitude_deg],
                [d.latitude_deg, d.longitude_deg + dlon],
                [d.latitude_deg + dlat, d.longitude_deg + dlon],
                [d.latitude_deg + dlat, d.longitude_deg],
            ],
            ..FleetConfig::default()
        };
        let area = wgs.area().unwrap().unwrap();
        let (min, max) = area.bounds();
        assert!(min.distance(Point2::new(0.0, 0.0)) < 0.01, "{min:?}");
        let east = 111_320.0 * dlon * d.latitude_deg.to_radians().cos();
        assert!((max.x - east).abs() < 0.5 && (max.y - 110.9).abs() < 0.5, "{max:?}");
        assert!(area.contains(Point2::new(east / 2.0, 50.0)));
    }

    #[test]
    fn a_bad_area_is_a_validation_error_naming_its_key() {
        let both = FleetConfig {
            area_enu_m: vec![[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]],
            area_wgs84_deg: vec![[32.0, -117.0], [32.0, -117.1], [32.1, -117.0]],
            ..FleetConfig::default()
        };
        assert!(both.area().unwrap_err().contains("not both"));
        let bowtie = FleetConfig {
            area_enu_m: vec![[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]],
            ..FleetConfig::default()
        };
        let mut v = Validator::default();
        bowtie.validate(&mut v);
        let problems = v.into_problems();
        assert!(problems.iter().any(|(k, why)| k == "area_enu_m" && why.contains("intersects itself")), "{problems:?}");
        assert_eq!(FleetConfig::default().area(), Ok(None));
    }
}
