//! Records onto a recorder: postcard for core inputs, JSON for views, each at the log time
//! its mission time maps to.

use std::time::SystemTime;

use glide_recorder::foxglove as fg;
use glide_recorder::{codec, ChannelId, Pushed, Recorder, RecorderQueue};

/// The UTC instant simulated time 0 is recorded at, nanoseconds since the Unix epoch
/// (2025-01-01T00:00:00Z).
pub(crate) const SIM_EPOCH_UTC_NS: u64 = 1_735_689_600_000_000_000;

/// Where records go: the file itself (the lock-step mission) or a live vehicle's queue.
pub(crate) trait Output: Send + 'static {
    /// Write `data` on `channel` at `log_ns`.
    fn put(&mut self, log_ns: u64, channel: ChannelId, data: &[u8]) -> Result<(), String>;
}

impl Output for Recorder {
    fn put(&mut self, log_ns: u64, channel: ChannelId, data: &[u8]) -> Result<(), String> {
        self.write(log_ns, channel, data).map(|_| ()).map_err(|e| e.to_string())
    }
}

impl Output for RecorderQueue {
    /// A full queue is the queue's to count (a lost core input marks the file); only a
    /// stopped writer is an error.
    fn put(&mut self, log_ns: u64, channel: ChannelId, data: &[u8]) -> Result<(), String> {
        match self.push(log_ns, channel, data.to_vec()) {
            Pushed::Closed => Err("the recorder has stopped".to_owned()),
            Pushed::Queued | Pushed::ViewDropped | Pushed::CoreInputLost => Ok(()),
        }
    }
}

/// Mission time (microseconds: simulated time, or the vehicle's monotonic clock) to log time
/// (UTC nanoseconds).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LogClock {
    zero_utc_ns: u64,
    zero_us: u64,
}

impl LogClock {
    /// Simulated time from [`SIM_EPOCH_UTC_NS`].
    pub(crate) fn simulated() -> Self {
        Self { zero_utc_ns: SIM_EPOCH_UTC_NS, zero_us: 0 }
    }

    /// The vehicle's monotonic clock, placed on UTC by the system clock (the vehicle's synced
    /// clock) now: log times keep the monotonic clock's steps, so the vehicles' files share
    /// one timeline to within their clocks' sync.
    pub(crate) fn vehicle() -> Self {
        let utc = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
        Self { zero_utc_ns: u64::try_from(utc).unwrap_or(u64::MAX), zero_us: glide_runtime::clock::monotonic_us() }
    }

    /// The UTC instant (nanoseconds) and the mission time (microseconds) that coincide.
    pub(crate) fn epoch(&self) -> (u64, u64) {
        (self.zero_utc_ns, self.zero_us)
    }

    /// The log time of mission time `t_us`.
    pub(crate) fn ns(&self, t_us: u64) -> u64 {
        self.zero_utc_ns.saturating_add(t_us.saturating_sub(self.zero_us).saturating_mul(1000))
    }
}

/// Encodes records onto an [`Output`]; keeps the first error.
pub(crate) struct Writer<O> {
    /// Where records go.
    pub(crate) out: O,
    clock: LogClock,
    buf: Vec<u8>,
    error: Option<String>,
}

impl<O: Output> Writer<O> {
    /// Records onto `out`, at log times from `clock`.
    pub(crate) fn new(out: O, clock: LogClock) -> Self {
        Self { out, clock, buf: Vec::new(), error: None }
    }

    /// A Foxglove timestamp of mission time `t_us`.
    pub(crate) fn stamp(&self, t_us: u64) -> fg::Time {
        fg::Time::from_ns(self.clock.ns(t_us))
    }

    /// A core input (postcard) at mission time `t_us`.
    pub(crate) fn core<T: serde::Serialize>(&mut self, t_us: u64, channel: ChannelId, value: &T) {
        if let Err(e) = codec::encode_into(value, &mut self.buf) {
            self.error.get_or_insert(e.to_string());
            return;
        }
        self.put(t_us, channel);
    }

    /// A view (JSON) at mission time `t_us`.
    pub(crate) fn view<T: serde::Serialize>(&mut self, t_us: u64, channel: ChannelId, value: &T) {
        self.buf.clear();
        if let Err(e) = serde_json::to_writer(&mut self.buf, value) {
            self.error.get_or_insert(e.to_string());
            return;
        }
        self.put(t_us, channel);
    }

    fn put(&mut self, t_us: u64, channel: ChannelId) {
        if let Err(e) = self.out.put(self.clock.ns(t_us), channel, &self.buf) {
            self.error.get_or_insert(e);
        }
    }

    /// The first error met since the last call, if any.
    pub(crate) fn take_error(&mut self) -> Option<String> {
        self.error.take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_times_follow_mission_time_from_the_base() {
        let sim = LogClock::simulated();
        assert_eq!(sim.ns(0), SIM_EPOCH_UTC_NS);
        assert_eq!(sim.ns(1_500_000), SIM_EPOCH_UTC_NS + 1_500_000_000);
        let live = LogClock::vehicle();
        let now = glide_runtime::clock::monotonic_us();
        assert!(live.ns(now + 2_000_000) - live.ns(now) == 2_000_000_000, "steps of the monotonic clock");
        assert!(live.ns(now) > SIM_EPOCH_UTC_NS, "after 2025, on the system clock");
    }
}
