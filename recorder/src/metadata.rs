//! The metadata records every file of a recording starts with.

use std::collections::BTreeMap;

/// Named string maps written as MCAP metadata records at the start of every file (after a
/// rotation too, so each file stands on its own).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FileMetadata {
    records: Vec<(String, BTreeMap<String, String>)>,
}

/// The metadata record naming the binary: `version`, `commit`, `target` (the triple).
pub const BUILD: &str = "glide.build";
/// The metadata record of the vehicle: `name`, `role`, `config` (the vehicle file's text).
pub const VEHICLE: &str = "glide.vehicle";
/// The metadata record of the fleet datum: `latitude_deg`, `longitude_deg`, `altitude_m`.
pub const DATUM: &str = "glide.datum";
/// The metadata record of the log-time base: `clock`, and `epoch_utc_ns` when simulated.
pub const CLOCK: &str = "glide.clock";
/// The metadata record that marks a file as not replayable: `lost_core_inputs`, `reason`.
pub const NOT_REPLAYABLE: &str = "glide.not_replayable";
/// The metadata record of a slice of another recording (`glide replay --extract`):
/// `source` (the recording's file name), `from_s`, `to_s` (the span asked for, seconds of
/// mission time) and `keyframe_s` (where the slice starts: its keyframe's time, 0 for the
/// setup).
pub const SLICE: &str = "glide.slice";

impl FileMetadata {
    /// Only the [`BUILD`] record (this binary's version, commit and target).
    pub fn new() -> Self {
        let build =
            [("version", crate::build::VERSION), ("commit", crate::build::COMMIT), ("target", crate::build::TARGET)];
        Self::default().record(BUILD, build)
    }

    /// With the vehicle's `name`, `role` and the text of its config file.
    pub fn vehicle(self, name: &str, role: &str, config_text: &str) -> Self {
        self.record(VEHICLE, [("name", name), ("role", role), ("config", config_text)])
    }

    /// With the fleet datum (WGS84).
    pub fn datum(self, latitude_deg: f64, longitude_deg: f64, altitude_m: f64) -> Self {
        let (lat, lon, alt) = (latitude_deg.to_string(), longitude_deg.to_string(), altitude_m.to_string());
        self.record(DATUM, [("latitude_deg", lat.as_str()), ("longitude_deg", &lon), ("altitude_m", &alt)])
    }

    /// With a record `name` of `entries` (a later record of the same name is written too).
    pub fn record<K: Into<String>, V: Into<String>>(
        mut self,
        name: &str,
        entries: impl IntoIterator<Item = (K, V)>,
    ) -> Self {
        let map = entries.into_iter().map(|(k, v)| (k.into(), v.into())).collect();
        self.records.push((name.to_owned(), map));
        self
    }

    /// The records, in order.
    pub fn records(&self) -> &[(String, BTreeMap<String, String>)] {
        &self.records
    }
}
