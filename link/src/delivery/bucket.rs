//! A token bucket: the radio bandwidth cap towards one peer.

/// A peer's bandwidth cap: sustained bytes per second and the burst it may send at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bandwidth {
    /// Sustained rate, bytes per second.
    pub bytes_per_s: u64,
    /// Bytes that may go at once after a quiet period.
    pub burst_bytes: u64,
}

/// Tokens in byte-microseconds, so that refills stay exact in integers.
#[derive(Debug, Clone)]
pub(super) struct TokenBucket {
    cap: Bandwidth,
    tokens: i128,
    last_us: u64,
}

const SCALE: i128 = 1_000_000;

impl TokenBucket {
    pub(super) fn new(cap: Bandwidth, now_us: u64) -> Self {
        Self { cap, tokens: i128::from(cap.burst_bytes) * SCALE, last_us: now_us }
    }

    fn refill(&mut self, now_us: u64) {
        let dt = i128::from(now_us.saturating_sub(self.last_us));
        self.last_us = self.last_us.max(now_us);
        let full = i128::from(self.cap.burst_bytes) * SCALE;
        self.tokens = (self.tokens + dt * i128::from(self.cap.bytes_per_s)).min(full);
    }

    /// Spend `len` bytes if the bucket holds them.
    pub(super) fn try_take(&mut self, now_us: u64, len: usize) -> bool {
        self.refill(now_us);
        let need = len as i128 * SCALE;
        if self.tokens >= need {
            self.tokens -= need;
            true
        } else {
            false
        }
    }

    /// Spend `len` bytes even into debt (control frames are never held back).
    pub(super) fn force_take(&mut self, now_us: u64, len: usize) {
        self.refill(now_us);
        self.tokens -= len as i128 * SCALE;
    }

    /// When `len` bytes will be available.
    pub(super) fn ready_at(&self, len: usize) -> u64 {
        let need = len as i128 * SCALE - self.tokens;
        if need <= 0 || self.cap.bytes_per_s == 0 {
            return if need <= 0 { self.last_us } else { u64::MAX };
        }
        let rate = i128::from(self.cap.bytes_per_s);
        let wait = (need + rate - 1) / rate;
        self.last_us.saturating_add(u64::try_from(wait).unwrap_or(u64::MAX))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_burst_then_the_sustained_rate() {
        let mut b = TokenBucket::new(Bandwidth { bytes_per_s: 1_000, burst_bytes: 300 }, 0);
        assert!(b.try_take(0, 200));
        assert!(!b.try_take(0, 200));
        assert_eq!(b.ready_at(200), 100_000);
        assert!(!b.try_take(99_999, 200));
        assert!(b.try_take(100_000, 200));
        b.force_take(100_000, 100);
        assert_eq!(b.ready_at(1), 201_000);
        assert!(b.try_take(10_000_000, 300));
    }
}
