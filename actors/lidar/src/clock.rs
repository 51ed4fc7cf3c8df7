//! The sensor's timestamps (microseconds past the top of the hour, from its own clock or
//! GPS) on the vehicle's monotonic clock.
//!
//! A packet arrives a little after it was fired: network and scheduling delays are
//! positive and vary. The offset `arrival − timestamp` is therefore smallest for the
//! quickest packets, and the running minimum is the offset to use. It may grow slowly (the
//! two clocks drift, tens of ppm), so the minimum is let up by [`DRIFT_US_PER_PACKET`] each
//! packet; a jump of more than [`RESYNC_US`] (the hour wrapping, the sensor restarting or
//! locking to GPS) starts it afresh.

/// How much the offset estimate may rise per packet, microseconds (about 75 µs per
/// second at 1507 packets a second, above any crystal's drift).
pub const DRIFT_US_PER_PACKET: f64 = 0.05;

/// An offset this far from the estimate restarts it, microseconds.
pub const RESYNC_US: f64 = 1_000_000.0;

/// Maps packet timestamps to the vehicle's clock.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorClock {
    offset_us: Option<f64>,
    resyncs: u64,
}

impl SensorClock {
    /// A clock that has seen no packet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Take a packet stamped `timestamp_us` that arrived at `arrival_us` (vehicle clock);
    /// returns its firing time on the vehicle clock.
    pub fn observe(&mut self, timestamp_us: u32, arrival_us: u64) -> f64 {
        let sample = arrival_us as f64 - f64::from(timestamp_us);
        let offset = match self.offset_us {
            Some(o) if (sample - o).abs() <= RESYNC_US => sample.min(o + DRIFT_US_PER_PACKET),
            Some(_) => {
                self.resyncs += 1;
                sample
            }
            None => sample,
        };
        self.offset_us = Some(offset);
        f64::from(timestamp_us) + offset
    }

    /// The current offset (vehicle − sensor), microseconds, once a packet was seen.
    pub fn offset_us(&self) -> Option<f64> {
        self.offset_us
    }

    /// Times the estimate was restarted.
    pub fn resyncs(&self) -> u64 {
        self.resyncs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quickest_packet_sets_the_offset_and_the_hour_wrap_resyncs() {
        let mut c = SensorClock::new();
        assert_eq!(c.observe(1_000, 5_300), 5_300.0);
        assert_eq!(c.observe(2_000, 6_100), 6_100.0, "a quicker packet lowers the offset to 4100");
        assert_eq!(c.observe(3_000, 9_000), 7_100.05, "a slow one does not raise it");
        let t = c.observe(0, 3_600_000_000 + 7_200);
        assert_eq!((t, c.resyncs()), (3_600_007_200.0, 1));
    }
}
