//! The latest vehicle state, written by whichever actor knows it (pose, tracking,
//! autopilot) and read by the heartbeat at its own rate.

use std::sync::{Arc, Mutex};

use glide_messages::wire::VehicleMode;
use glide_messages::Pose2;

/// What the vehicle state message carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSnapshot {
    /// ENU pose.
    pub pose: Pose2,
    /// Altitude above ground, metres (0 for the UGV).
    pub altitude_m: f32,
    /// ENU velocity, m/s.
    pub velocity_mps: [f32; 3],
    /// What the vehicle is doing.
    pub mode: VehicleMode,
}

impl Default for StateSnapshot {
    fn default() -> Self {
        Self { pose: Pose2::default(), altitude_m: 0.0, velocity_mps: [0.0; 3], mode: VehicleMode::Standby }
    }
}

/// Shared latest state; cheap to clone. Outlives heartbeat restarts.
#[derive(Debug, Clone, Default)]
pub struct StateBoard {
    inner: Arc<Mutex<StateSnapshot>>,
}

impl StateBoard {
    /// Standby at the origin.
    pub fn new() -> Self {
        Self::default()
    }

    /// Replace the state.
    pub fn set(&self, s: StateSnapshot) {
        *self.inner.lock().unwrap_or_else(|p| p.into_inner()) = s;
    }

    /// Change where the vehicle is and how it moves, keeping the mode.
    pub fn set_motion(&self, pose: Pose2, altitude_m: f32, velocity_mps: [f32; 3]) {
        let mut s = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        (s.pose, s.altitude_m, s.velocity_mps) = (pose, altitude_m, velocity_mps);
    }

    /// Change only the mode.
    pub fn set_mode(&self, mode: VehicleMode) {
        self.inner.lock().unwrap_or_else(|p| p.into_inner()).mode = mode;
    }

    /// The latest state.
    pub fn get(&self) -> StateSnapshot {
        *self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
}
