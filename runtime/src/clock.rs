//! The vehicle's monotonic clock: the one time base every actor shell hands its core.
//!
//! Cores never read a clock; shells stamp each input with [`monotonic_us`], microseconds
//! since the process's first reading. It follows tokio's clock, so a test under tokio's
//! paused clock drives every shell's time, and it never jumps when NTP or GNSS time sync
//! steps the wall clock (unlike `SystemTime`, which only stamps messages for other vehicles).

use std::sync::OnceLock;

use tokio::time::Instant;

static EPOCH: OnceLock<Instant> = OnceLock::new();

/// Microseconds since the process's first reading of this clock (the first reading is 0).
pub fn monotonic_us() -> u64 {
    let epoch = *EPOCH.get_or_init(Instant::now);
    u64::try_from(Instant::now().saturating_duration_since(epoch).as_micros()).unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(start_paused = true)]
    async fn follows_tokios_clock_and_never_goes_back() {
        let a = monotonic_us();
        tokio::time::sleep(std::time::Duration::from_millis(250)).await;
        let b = monotonic_us();
        assert!(b >= a + 250_000, "{a} -> {b}");
        assert!(monotonic_us() >= b);
    }
}
