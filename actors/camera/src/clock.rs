//! The host's CLOCK_MONOTONIC, the time base of every frame's `capture_time_ns` (the one
//! V4L2 stamps buffers in, and the autopilot bridge brings PX4's telemetry to).

/// Nanoseconds of CLOCK_MONOTONIC.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    if rc != 0 {
        return 0;
    }
    timespec_ns(ts.tv_sec, ts.tv_nsec)
}

/// Nanoseconds of a (seconds, nanoseconds) time; negative parts count as 0.
pub fn timespec_ns(sec: libc::time_t, nsec: libc::c_long) -> u64 {
    (sec.max(0) as u64).saturating_mul(1_000_000_000).saturating_add(nsec.max(0) as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn never_goes_back_and_matches_std_instant() {
        let a = monotonic_ns();
        let t = std::time::Instant::now();
        std::thread::sleep(std::time::Duration::from_millis(20));
        let b = monotonic_ns();
        assert!(b >= a + 20_000_000, "{a} -> {b}");
        assert!(b - a < t.elapsed().as_nanos() as u64 + 5_000_000, "the same clock as Instant");
        assert_eq!(timespec_ns(2, 5), 2_000_000_005);
        assert_eq!(timespec_ns(-1, 5), 5);
    }
}
