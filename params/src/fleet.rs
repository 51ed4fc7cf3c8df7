//! The fleet every vehicle's config shares: one fleet file (`config/fleet.toml`) that each
//! vehicle file names (`fleet = "fleet.toml"`, relative to the vehicle file).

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
