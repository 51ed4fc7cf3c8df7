//! The ground vehicle's own config file (`config/ugv.toml`), read by the lock-step
//! simulation as `glide run` reads it: the simulated mission runs the cores with the
//! parameters that ship.

use std::path::{Path, PathBuf};

use glide_drive_by_wire::DriveByWireConfig;
use glide_messages::VehicleId;
use glide_params::{load_toml_then, ConfigError, FleetConfig, Role, Validate, Validator};
use glide_roles::ugv::UgvConfig;
use serde::Deserialize;

/// The sections of the UGV's vehicle file that the lock-step mission takes: the cores'
/// (shared with the role's flow), drive-by-wire's, and the fleet file it names. The file's other
/// sections (supervisor, shared memory, isolation, …) are the live process's and are not
/// read here; `glide check-config` validates the whole file.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(default)]
pub struct UgvFile {
    /// The fleet file the vehicle file names, relative to it.
    #[serde(rename = "fleet")]
    pub fleet_file: Option<PathBuf>,
    /// The fleet: vehicle ids and roles (loaded from `fleet_file`; the default fleet without).
    #[serde(skip)]
    pub fleet: FleetConfig,
    /// The cores' sections.
    #[serde(flatten)]
    pub cores: UgvConfig,
    /// PACMOD over SocketCAN (the simulated PACMOD answers the same frames).
    pub drive_by_wire: DriveByWireConfig,
}

impl UgvFile {
    /// Load and validate `path` and the fleet file it names.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        load_toml_then(path, |file: &mut Self| {
            file.fleet = FleetConfig::load_named(path, file.fleet_file.as_deref())?;
            Ok(())
        })
    }

    /// The ground vehicle's fleet id (the fleet's `ugv` entry; 1 when the fleet has none).
    pub fn ugv_id(&self) -> VehicleId {
        self.id_of(Role::Ugv).unwrap_or(VehicleId(1))
    }

    /// The terrain scout's fleet id, if the fleet has one.
    pub fn scout_id(&self) -> Option<VehicleId> {
        self.id_of(Role::UavScout)
    }

    fn id_of(&self, role: Role) -> Option<VehicleId> {
        self.fleet.vehicles.iter().find(|v| v.role == role).map(|v| VehicleId(v.id))
    }
}

impl Validate for UgvFile {
    fn validate(&self, v: &mut Validator) {
        self.cores.validate(v);
        v.section("drive_by_wire", &self.drive_by_wire);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_is_read_and_its_ids_found() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/ugv.toml");
        let file = UgvFile::load(&path).unwrap();
        assert_eq!(file.ugv_id(), VehicleId(1));
        assert_eq!(file.scout_id(), Some(VehicleId(3)));
        assert_eq!(file.fleet, FleetConfig::default(), "config/fleet.toml states the default fleet");
        assert_eq!(UgvFile { fleet_file: None, ..file }, UgvFile::default(), "config/ugv.toml states the defaults");
    }

    #[test]
    fn a_bad_value_names_its_key() {
        let e = glide_params::parse_toml::<UgvFile>(Path::new("ugv.toml"), "[tracking]\nrate_hz = -1.0\n").unwrap_err();
        assert_eq!(e.key_path, "tracking.rate_hz");
    }
}
