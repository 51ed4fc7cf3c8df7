//! The link's health, for `glide status`.

use serde::Serialize;

use crate::codec::DropCounts;

/// How the bridge chose the flight controller it talks to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SystemLock {
    /// The configured `target_system_id`.
    Configured,
    /// `target_system_id = 0`: the first autopilot heartbeat heard.
    FirstAutopilotHeard,
}

/// How telemetry samples are stamped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClockMode {
    /// PX4's boot time mapped through the TIMESYNC offset.
    Synced,
    /// TIMESYNC has not answered: samples are held back (`unsynced_wait_s`).
    Waiting,
    /// TIMESYNC has not answered for `unsynced_wait_s`: samples are stamped when received.
    ReceiveTime,
}

/// A snapshot of the autopilot link.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkState {
    /// An autopilot heartbeat arrived within `heartbeat_timeout_s`.
    pub connected: bool,
    /// Seconds since the last autopilot heartbeat; `None` before the first.
    pub heartbeat_age_s: Option<f64>,
    /// The autopilot's system id, once known.
    pub system_id: Option<u8>,
    /// Why that system.
    pub lock: Option<SystemLock>,
    /// How telemetry is stamped now.
    pub clock: ClockMode,
    /// The time error of the telemetry's stamps, seconds (half the sync round trip, or the
    /// configured receive-time error).
    pub stamp_error_s: Option<f64>,
    /// PX4 time − companion time, microseconds (TIMESYNC, min-RTT).
    pub clock_offset_us: Option<i64>,
    /// Round trip of the exchange the offset comes from, microseconds.
    pub clock_rtt_us: Option<i64>,
    /// Frames accepted.
    pub frames_accepted: u64,
    /// Frames dropped, by reason.
    pub frames_dropped: DropCounts,
    /// Telemetry samples dropped because the clock was not synchronised yet.
    pub samples_before_sync: u64,
    /// Vehicle armed (heartbeat).
    pub armed: bool,
    /// PX4 in offboard mode (heartbeat).
    pub offboard_mode: bool,
    /// Where the offboard sequence is (`Debug` of [`crate::OffboardPhase`]), scout only.
    pub offboard_phase: Option<String>,
    /// Whether received frames must be signed.
    pub signing_required: bool,
}

impl LinkState {
    /// One line for `glide status`: connection, heartbeat age, system id, clock offset and
    /// frames dropped by reason.
    pub fn summary(&self) -> String {
        let opt = |v: Option<i64>| v.map_or_else(|| "unknown".to_owned(), |v| v.to_string());
        let d = &self.frames_dropped;
        let lock = match self.lock {
            Some(SystemLock::Configured) => " (configured)",
            Some(SystemLock::FirstAutopilotHeard) => " (first autopilot heard)",
            None => "",
        };
        let clock = match self.clock {
            ClockMode::Synced => "synced",
            ClockMode::Waiting => "waiting for TIMESYNC",
            ClockMode::ReceiveTime => "NO TIMESYNC, receive-time stamps",
        };
        format!(
            "{} system {}{lock} heartbeat {} clock {clock}, offset {} us (rtt {} us); accepted {}, dropped: \
             mavlink1 {} unsigned {} bad-signature {} undecodable {} other-system {}; held back before clock sync {}",
            if self.connected { "connected," } else { "NOT connected," },
            self.system_id.map_or_else(|| "unknown".to_owned(), |s| s.to_string()),
            self.heartbeat_age_s.map_or_else(|| "never".to_owned(), |a| format!("{a:.1} s ago")),
            opt(self.clock_offset_us),
            opt(self.clock_rtt_us),
            self.frames_accepted,
            d.mavlink1,
            d.unsigned,
            d.bad_signature,
            d.undecodable,
            d.other_system,
            self.samples_before_sync,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_names_every_drop_reason_and_the_clock() {
        let state = LinkState {
            connected: true,
            heartbeat_age_s: Some(0.42),
            system_id: Some(7),
            lock: Some(SystemLock::Configured),
            clock: ClockMode::Synced,
            stamp_error_s: Some(0.0004),
            clock_offset_us: Some(-1234),
            clock_rtt_us: Some(800),
            frames_accepted: 99,
            frames_dropped: DropCounts { mavlink1: 1, unsigned: 2, bad_signature: 3, undecodable: 4, other_system: 5 },
            samples_before_sync: 6,
            armed: false,
            offboard_mode: false,
            offboard_phase: None,
            signing_required: true,
        };
        let s = state.summary();
        for part in [
            "connected,",
            "system 7 (configured)",
            "clock synced",
            "0.4 s ago",
            "offset -1234 us",
            "mavlink1 1",
            "unsigned 2",
            "bad-signature 3",
            "undecodable 4",
            "other-system 5",
            "sync 6",
        ] {
            assert!(s.contains(part), "`{part}` missing from `{s}`");
        }
        let lost = LinkState { connected: false, heartbeat_age_s: None, system_id: None, lock: None, ..state };
        assert!(lost.summary().starts_with("NOT connected, system unknown heartbeat never"), "{}", lost.summary());
    }
}
