//! The departure check: before it first sets off, a ground vehicle with a terrain scout
//! waits for the scout's first look at the ground around it.
//!
//! At the start of a mission the map is empty, and the scout's first frames reach it one
//! every half second, each missing some of what is there (a detector's recall is not 1):
//! a U's back wall with one box missed reads as a gap. A vehicle that sets off on the first
//! frame plans through such gaps and drives into traps its scout was about to report. So
//! the commands of tracking are held (a stop with the holding brake) until the fleet link
//! has delivered `scout_frames` observed areas, or `max_wait_s` after the first command,
//! whichever comes first (a scout that never reports must not keep the vehicle standing).
//! The check is made once: after the vehicle has set off, nothing holds it again. A
//! vehicle without a scout never waits.
//!
//! Recovery sees the held command, not tracking's, so standing at the start is not taken
//! for immobilisation.

use glide_messages::local::ControlCommand;
use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// The `[departure]` section of the UGV's vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DepartureConfig {
    /// Observed areas (one per scout frame) to receive before setting off; 0 sets off at once.
    pub scout_frames: u32,
    /// Set off this long after the first command at the latest, seconds.
    pub max_wait_s: f64,
    /// Brake ratio held while waiting.
    pub hold_brake: f64,
}

impl Default for DepartureConfig {
    fn default() -> Self {
        Self { scout_frames: 4, max_wait_s: 5.0, hold_brake: 0.3 }
    }
}

impl Validate for DepartureConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("scout_frames", f64::from(self.scout_frames), 0.0, 1000.0);
        v.range("max_wait_s", self.max_wait_s, 0.0, 600.0);
        v.range("hold_brake", self.hold_brake, 0.0, 1.0);
    }
}

/// Where the departure check stands: frames received, when the first command came, and
/// whether the vehicle has been let go.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DepartureState {
    frames: u32,
    first_us: Option<u64>,
    released: bool,
}

/// The departure check (see the module's documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Departure {
    frames_needed: u32,
    max_wait_us: u64,
    hold_brake: f64,
    state: DepartureState,
}

impl Departure {
    /// The check under `cfg` for a vehicle with a scout (`has_scout`); without one it never
    /// holds.
    pub fn new(cfg: &DepartureConfig, has_scout: bool) -> Self {
        let frames_needed = if has_scout { cfg.scout_frames } else { 0 };
        Self {
            frames_needed,
            max_wait_us: (cfg.max_wait_s * 1e6).round() as u64,
            hold_brake: cfg.hold_brake,
            state: DepartureState { released: frames_needed == 0, ..DepartureState::default() },
        }
    }

    /// A check that never holds.
    pub fn none() -> Self {
        Self::new(&DepartureConfig::default(), false)
    }

    /// One observed area from the fleet link.
    pub fn observed(&mut self) {
        self.state.frames = self.state.frames.saturating_add(1);
    }

    /// The command tracking's `cmd` becomes: itself once the vehicle has been let go, a stop
    /// with the holding brake before.
    pub fn gate(&mut self, cmd: ControlCommand) -> ControlCommand {
        if self.state.released {
            return cmd;
        }
        let first = *self.state.first_us.get_or_insert(cmd.stamp_us);
        let waited_us = cmd.stamp_us.saturating_sub(first);
        if self.state.frames >= self.frames_needed {
            self.state.released = true;
            tracing::info!(
                frames = self.state.frames,
                waited_s = waited_us as f64 * 1e-6,
                "setting off: the scout has looked at the ground around the vehicle"
            );
            return cmd;
        }
        if waited_us >= self.max_wait_us {
            self.state.released = true;
            tracing::warn!(
                frames = self.state.frames,
                wanted = self.frames_needed,
                waited_s = waited_us as f64 * 1e-6,
                "setting off without the scout's first look: too few observed areas arrived"
            );
            return cmd;
        }
        ControlCommand::stop(cmd.stamp_us, self.hold_brake)
    }

    /// Whether the vehicle has been let go.
    pub fn released(&self) -> bool {
        self.state.released
    }

    /// What the check keeps so far.
    pub fn snapshot(&self) -> DepartureState {
        self.state
    }

    /// Take up `state` in place of what the check keeps.
    pub fn restore(&mut self, state: DepartureState) {
        self.state = state;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive(stamp_us: u64) -> ControlCommand {
        ControlCommand { stamp_us, target_speed_mps: 2.0, road_wheel_angle_rad: 0.1, brake: 0.0 }
    }

    #[test]
    fn it_holds_until_the_scouts_frames_arrive_then_never_again() {
        let cfg = DepartureConfig::default();
        let mut d = Departure::new(&cfg, true);
        for f in 0..cfg.scout_frames {
            let held = d.gate(drive(u64::from(f) * 100_000));
            assert_eq!(held, ControlCommand::stop(u64::from(f) * 100_000, cfg.hold_brake));
            d.observed();
        }
        assert_eq!(d.gate(drive(700_000)), drive(700_000));
        assert!(d.released());
        // Released for good: later commands pass whatever arrives.
        assert_eq!(d.gate(drive(800_000)), drive(800_000));
    }

    #[test]
    fn a_silent_scout_holds_the_vehicle_no_longer_than_the_wait() {
        let cfg = DepartureConfig { max_wait_s: 2.0, ..DepartureConfig::default() };
        let mut d = Departure::new(&cfg, true);
        d.observed();
        let start = 5_000_000;
        assert_eq!(d.gate(drive(start)).target_speed_mps, 0.0);
        assert_eq!(d.gate(drive(start + 1_999_999)).target_speed_mps, 0.0);
        assert_eq!(d.gate(drive(start + 2_000_000)), drive(start + 2_000_000));
        assert!(d.released());
    }

    #[test]
    fn without_a_scout_or_frames_to_wait_for_it_never_holds() {
        assert_eq!(Departure::new(&DepartureConfig::default(), false).gate(drive(0)), drive(0));
        assert_eq!(Departure::none().gate(drive(0)), drive(0));
        let zero = DepartureConfig { scout_frames: 0, ..DepartureConfig::default() };
        assert_eq!(Departure::new(&zero, true).gate(drive(0)), drive(0));
    }

    #[test]
    fn the_state_round_trips() {
        let mut d = Departure::new(&DepartureConfig::default(), true);
        d.observed();
        d.gate(drive(42));
        let mut e = Departure::new(&DepartureConfig::default(), true);
        e.restore(d.snapshot());
        assert_eq!(e, d);
        let json = serde_json::to_string(&d.snapshot()).unwrap();
        assert_eq!(serde_json::from_str::<DepartureState>(&json).unwrap(), d.snapshot());
    }

    #[test]
    fn the_config_validates_and_rejects_unknown_keys() {
        let mut v = Validator::new();
        DepartureConfig::default().validate(&mut v);
        assert!(v.into_problems().is_empty());
        let mut v = Validator::new();
        DepartureConfig { hold_brake: 2.0, ..DepartureConfig::default() }.validate(&mut v);
        assert_eq!(v.into_problems()[0].0, "hold_brake");
        assert!(toml::from_str::<DepartureConfig>("frames = 3").is_err());
        let c: DepartureConfig = toml::from_str("scout_frames = 2").unwrap();
        assert_eq!((c.scout_frames, c.max_wait_s), (2, 5.0));
    }
}
