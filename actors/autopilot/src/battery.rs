//! The companion's low-battery return: a pure state machine over SYS_STATUS's
//! `battery_remaining`, PX4's heartbeat and its COMMAND_ACKs.
//!
//! Below `return_at_percent` for `confirm_s` (one low sample is not enough: PX4's estimate
//! dips under load), flying (armed), the companion commands MAV_CMD_NAV_RETURN_TO_LAUNCH
//! (COMMAND_LONG, as QGroundControl's and MAVSDK's return does), resending it every
//! `command_retry_s` until PX4 accepts it or reports AUTO.RTL / AUTO.LAND. From then on it
//! never commands it again, whatever the pilot does next (the pilot has the vehicle), and
//! the bridge sends no offboard setpoints and no mission commands. Low on the ground
//! (disarmed), nothing is commanded and no flight is started. The threshold is set above
//! PX4's own critical failsafe (BAT_CRIT_THR, which returns to launch by itself) so the
//! return is ours and orderly, with PX4's failsafe as the backstop when the companion is
//! gone.

use mavlink::dialects::common::{MavCmd, MavResult};
use serde::{Deserialize, Serialize};

use glide_params::{Validate, Validator};

use crate::mission::controller::PX4_MAIN_MODE_AUTO;

/// PX4's AUTO sub-mode RTL.
pub const PX4_AUTO_SUB_MODE_RTL: u32 = 5;
/// PX4's AUTO sub-mode LAND.
pub const PX4_AUTO_SUB_MODE_LAND: u32 = 6;

/// Whether a heartbeat's custom mode is PX4 AUTO.RTL or AUTO.LAND (PX4 flies home or down).
pub fn is_returning_or_landing(custom_mode: u32) -> bool {
    let (main, sub) = ((custom_mode >> 16) & 0xff, (custom_mode >> 24) & 0xff);
    main == PX4_MAIN_MODE_AUTO && (sub == PX4_AUTO_SUB_MODE_RTL || sub == PX4_AUTO_SUB_MODE_LAND)
}

/// `[autopilot.battery]`: when the companion sends the UAV home.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatteryConfig {
    /// Command return to launch below this remaining charge, percent (SYS_STATUS
    /// `battery_remaining`); keep it above PX4's BAT_CRIT_THR. 0 = never.
    pub return_at_percent: f64,
    /// The charge must stay below the threshold this long first, seconds.
    pub confirm_s: f64,
    /// Resend an unacknowledged return command after this long, seconds.
    pub command_retry_s: f64,
}

impl Default for BatteryConfig {
    fn default() -> Self {
        Self { return_at_percent: 25.0, confirm_s: 2.0, command_retry_s: 1.0 }
    }
}

impl Validate for BatteryConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("return_at_percent", self.return_at_percent, 0.0, 90.0);
        v.range("confirm_s", self.confirm_s, 0.0, 60.0);
        v.range("command_retry_s", self.command_retry_s, 0.1, 10.0);
    }
}

/// Where the low-battery return is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReturnState {
    /// Above the threshold, or not known yet.
    Normal,
    /// Below it, not for `confirm_s` yet.
    Dipping,
    /// Low, on the ground: no flight is started.
    LowOnGround,
    /// Low, flying: commanding return to launch.
    Commanding,
    /// PX4 returns (or lands): our command was accepted, or PX4 went there itself.
    Returning,
}

/// What the watch says to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatterySend {
    /// MAV_CMD_NAV_RETURN_TO_LAUNCH.
    ReturnToLaunch,
}

/// The `battery_return` field of the `autopilot` panel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatteryReturnStatus {
    /// Where it is.
    pub state: ReturnState,
    /// The threshold, percent.
    pub return_at_percent: f64,
    /// The latest `battery_remaining`, percent.
    pub remaining_pct: Option<i8>,
    /// Return commands sent.
    pub commands_sent: u32,
    /// PX4 was returning before we asked (its own failsafe, or the pilot).
    pub by_px4: bool,
    /// PX4's latest refusal of the command.
    pub last_refusal: Option<String>,
}

/// The companion's battery watch.
#[derive(Debug, Clone)]
pub struct BatteryWatch {
    cfg: BatteryConfig,
    state: ReturnState,
    remaining_pct: Option<i8>,
    below_since_us: Option<u64>,
    last_command_us: Option<u64>,
    commands_sent: u32,
    by_px4: bool,
    last_refusal: Option<String>,
}

impl BatteryWatch {
    /// A watch with `cfg`'s threshold.
    pub fn new(cfg: BatteryConfig) -> Self {
        Self {
            cfg,
            state: ReturnState::Normal,
            remaining_pct: None,
            below_since_us: None,
            last_command_us: None,
            commands_sent: 0,
            by_px4: false,
            last_refusal: None,
        }
    }

    /// Where it is.
    pub fn state(&self) -> ReturnState {
        self.state
    }

    /// Return commands sent so far.
    pub fn commands_sent(&self) -> u32 {
        self.commands_sent
    }

    /// Offboard setpoints and mission commands must stop: PX4 returns, or the charge is too
    /// low to start.
    pub fn stops_work(&self) -> bool {
        matches!(self.state, ReturnState::Returning | ReturnState::LowOnGround)
    }

    /// No new mode commands for the flight (ours would undo the return being asked for).
    pub fn holds_commands(&self) -> bool {
        self.stops_work() || self.state == ReturnState::Commanding
    }

    /// The panel's view.
    pub fn status(&self) -> BatteryReturnStatus {
        BatteryReturnStatus {
            state: self.state,
            return_at_percent: self.cfg.return_at_percent,
            remaining_pct: self.remaining_pct,
            commands_sent: self.commands_sent,
            by_px4: self.by_px4,
            last_refusal: self.last_refusal.clone(),
        }
    }

    /// SYS_STATUS's `battery_remaining` (-1: PX4 does not know) at `now_us`.
    pub fn on_remaining(&mut self, remaining: i8, now_us: u64) {
        if remaining < 0 {
            return;
        }
        self.remaining_pct = Some(remaining);
        let low = self.cfg.return_at_percent > 0.0 && f64::from(remaining) < self.cfg.return_at_percent;
        match (low, self.state) {
            (true, ReturnState::Normal) => {
                self.below_since_us = Some(now_us);
                self.state = ReturnState::Dipping;
            }
            (false, ReturnState::Dipping) => {
                self.below_since_us = None;
                self.state = ReturnState::Normal;
            }
            _ => {}
        }
    }

    /// PX4's COMMAND_ACK.
    pub fn on_command_ack(&mut self, command: MavCmd, result: MavResult) {
        if command != MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH || self.state != ReturnState::Commanding {
            return;
        }
        if result == MavResult::MAV_RESULT_ACCEPTED {
            tracing::warn!("PX4 accepted return to launch: no more setpoints or mission commands");
            self.state = ReturnState::Returning;
        } else {
            let why = format!("{result:?}");
            if self.last_refusal.as_deref() != Some(why.as_str()) {
                tracing::error!(%why, "PX4 refused return to launch; asking again");
            }
            self.last_refusal = Some(why);
        }
    }

    /// One step at `now_us`, with PX4's newest heartbeat (armed, custom mode) while the
    /// link is up.
    pub fn tick(&mut self, now_us: u64, heartbeat: Option<(bool, u32)>) -> Option<BatterySend> {
        let (armed, custom_mode) = heartbeat?;
        let px4_returns = armed && is_returning_or_landing(custom_mode);
        if self.state == ReturnState::Dipping {
            let since = self.below_since_us.unwrap_or(now_us);
            if now_us.saturating_sub(since) as f64 * 1e-6 >= self.cfg.confirm_s {
                let pct = self.remaining_pct.unwrap_or(0);
                if armed {
                    tracing::warn!(
                        remaining_pct = pct,
                        return_at_percent = self.cfg.return_at_percent,
                        "battery low: commanding return to launch"
                    );
                    self.state = ReturnState::Commanding;
                } else {
                    tracing::warn!(
                        remaining_pct = pct,
                        return_at_percent = self.cfg.return_at_percent,
                        "battery low on the ground: no flight is started"
                    );
                    self.state = ReturnState::LowOnGround;
                }
            }
        }
        if self.state == ReturnState::LowOnGround && armed {
            tracing::warn!("armed with the battery low: commanding return to launch");
            self.state = ReturnState::Commanding;
        }
        if px4_returns && matches!(self.state, ReturnState::Dipping | ReturnState::Commanding) {
            if self.commands_sent == 0 {
                tracing::warn!("PX4 is returning or landing by itself (its failsafe or the pilot)");
                self.by_px4 = true;
            }
            self.state = ReturnState::Returning;
        }
        if self.state != ReturnState::Commanding {
            return None;
        }
        let due =
            self.last_command_us.is_none_or(|t| now_us.saturating_sub(t) as f64 * 1e-6 >= self.cfg.command_retry_s);
        if !due {
            return None;
        }
        self.last_command_us = Some(now_us);
        self.commands_sent += 1;
        Some(BatterySend::ReturnToLaunch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: u64 = 1_000_000;
    const RTL: u32 = (PX4_MAIN_MODE_AUTO << 16) | (PX4_AUTO_SUB_MODE_RTL << 24);
    const OFFBOARD: u32 = 6 << 16;

    fn watch() -> BatteryWatch {
        BatteryWatch::new(BatteryConfig::default())
    }

    #[test]
    fn one_low_sample_is_not_enough_a_confirmed_one_commands_until_accepted() {
        let mut w = watch();
        w.on_remaining(24, 0);
        assert_eq!(w.tick(S, Some((true, OFFBOARD))), None);
        w.on_remaining(26, S);
        assert_eq!((w.state(), w.tick(5 * S, Some((true, OFFBOARD)))), (ReturnState::Normal, None));
        w.on_remaining(24, 10 * S);
        assert_eq!(w.tick(11 * S, Some((true, OFFBOARD))), None);
        assert_eq!(w.tick(12 * S, Some((true, OFFBOARD))), Some(BatterySend::ReturnToLaunch));
        assert!(w.holds_commands() && !w.stops_work());
        // Unanswered: again after command_retry_s, not before; refused: again.
        assert_eq!(w.tick(12 * S + 500_000, Some((true, OFFBOARD))), None);
        w.on_command_ack(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, MavResult::MAV_RESULT_TEMPORARILY_REJECTED);
        assert_eq!(w.tick(13 * S, Some((true, OFFBOARD))), Some(BatterySend::ReturnToLaunch));
        w.on_command_ack(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(w.state(), ReturnState::Returning);
        // Never again, even if the pilot takes it out of RTL and the charge falls further.
        w.on_remaining(10, 20 * S);
        assert_eq!(w.tick(30 * S, Some((true, OFFBOARD))), None);
        let st = w.status();
        assert_eq!((st.commands_sent, st.by_px4, st.remaining_pct), (2, false, Some(10)));
        assert_eq!(st.last_refusal.as_deref(), Some("MAV_RESULT_TEMPORARILY_REJECTED"));
    }

    #[test]
    fn low_on_the_ground_starts_nothing_and_px4s_own_return_is_followed() {
        let mut w = watch();
        w.on_remaining(20, 0);
        assert_eq!(w.tick(3 * S, Some((false, 0))), None);
        assert_eq!(w.state(), ReturnState::LowOnGround);
        assert!(w.stops_work());
        let mut w = watch();
        w.on_remaining(20, 0);
        assert_eq!(w.tick(S, Some((true, RTL))), None);
        assert_eq!((w.state(), w.status().by_px4), (ReturnState::Returning, true));
        // No heartbeat (link down): nothing.
        let mut w = watch();
        w.on_remaining(20, 0);
        assert_eq!(w.tick(3 * S, None), None);
        // Unknown charge and a zero threshold never return.
        let mut w = BatteryWatch::new(BatteryConfig { return_at_percent: 0.0, ..Default::default() });
        w.on_remaining(0, 0);
        w.on_remaining(-1, S);
        assert_eq!((w.tick(9 * S, Some((true, OFFBOARD))), w.state()), (None, ReturnState::Normal));
    }
}
