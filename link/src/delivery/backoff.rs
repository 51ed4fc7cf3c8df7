//! Round-trip estimate and resend timeouts with capped exponential backoff.
//!
//! The estimate follows RFC 6298: a smoothed round-trip time and its variation, sampled
//! only from frames sent once (Karn's rule: the acknowledgement of a resent frame may
//! answer any of its copies). A frame's n-th resend waits `rto · 2^(n-1)`, at most the cap.

/// Resend timing for one peer.
#[derive(Debug, Clone)]
pub(super) struct RttEstimator {
    srtt_us: Option<u64>,
    rttvar_us: u64,
    initial_us: u64,
    min_us: u64,
    max_us: u64,
}

impl RttEstimator {
    pub(super) fn new(initial_us: u64, min_us: u64, max_us: u64) -> Self {
        Self { srtt_us: None, rttvar_us: 0, initial_us, min_us, max_us: max_us.max(min_us) }
    }

    /// Take one round-trip sample.
    pub(super) fn sample(&mut self, rtt_us: u64) {
        match self.srtt_us {
            None => {
                self.srtt_us = Some(rtt_us);
                self.rttvar_us = rtt_us / 2;
            }
            Some(srtt) => {
                let err = srtt.abs_diff(rtt_us);
                self.rttvar_us = (3 * self.rttvar_us + err) / 4;
                self.srtt_us = Some((7 * srtt + rtt_us) / 8);
            }
        }
    }

    /// The smoothed round-trip time, or the initial timeout before any sample.
    pub(super) fn srtt_us(&self) -> u64 {
        self.srtt_us.unwrap_or(self.initial_us)
    }

    /// The base resend timeout.
    pub(super) fn rto_us(&self) -> u64 {
        let rto = match self.srtt_us {
            None => self.initial_us,
            Some(srtt) => srtt.saturating_add(4 * self.rttvar_us.max(1)),
        };
        rto.clamp(self.min_us, self.max_us)
    }

    /// How long to wait after the `attempt`-th transmission (1 for the first) before the next.
    pub(super) fn backoff_us(&self, attempt: u32) -> u64 {
        let shift = attempt.saturating_sub(1).min(32);
        self.rto_us().saturating_mul(1u64 << shift).min(self.max_us)
    }

    /// The cap.
    pub(super) fn max_us(&self) -> u64 {
        self.max_us
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_from_the_initial_timeout_up_to_the_cap() {
        let rtt = RttEstimator::new(100_000, 10_000, 1_000_000);
        let waits: Vec<u64> = (1..=6).map(|a| rtt.backoff_us(a)).collect();
        assert_eq!(waits, vec![100_000, 200_000, 400_000, 800_000, 1_000_000, 1_000_000]);
        assert_eq!(rtt.backoff_us(u32::MAX), 1_000_000);
    }

    #[test]
    fn samples_bring_the_timeout_near_the_round_trip_but_not_under_the_floor() {
        let mut rtt = RttEstimator::new(200_000, 5_000, 2_000_000);
        for _ in 0..50 {
            rtt.sample(2_000);
        }
        assert_eq!(rtt.srtt_us(), 2_000);
        assert_eq!(rtt.rto_us(), 5_000);
        for _ in 0..50 {
            rtt.sample(40_000);
        }
        assert!((40_000..60_000).contains(&rtt.rto_us()), "{}", rtt.rto_us());
    }
}
