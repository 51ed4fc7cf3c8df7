//! `[heartbeat]`: how often the vehicle tells the fleet it is alive.

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// The heartbeat actor's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeartbeatConfig {
    /// Heartbeat and VehicleState messages per second (each tick sends one of each).
    pub rate_hz: f64,
}

impl Default for HeartbeatConfig {
    /// 1 Hz, MAVLink's heartbeat rate: a peer notices a silent vehicle within seconds at
    /// about 100 bytes per second on the link.
    fn default() -> Self {
        Self { rate_hz: 1.0 }
    }
}

impl HeartbeatConfig {
    /// The tick period.
    pub fn period(&self) -> std::time::Duration {
        std::time::Duration::from_secs_f64(1.0 / self.rate_hz.clamp(0.1, 50.0))
    }
}

impl Validate for HeartbeatConfig {
    fn validate(&self, v: &mut Validator) {
        // Above 50 Hz the heartbeat alone would crowd a lossy radio link.
        v.range("rate_hz", self.rate_hz, 0.1, 50.0);
    }
}
