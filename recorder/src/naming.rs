//! File names of a rotating recording: `<prefix>-<UTC of the first message>-<n>.mcap`, so
//! that names sort by age.

/// The file name of the `n`th file of `prefix`, whose first message is at `log_time_ns`
/// (UTC nanoseconds since the Unix epoch).
pub(crate) fn file_name(prefix: &str, log_time_ns: u64, n: u32) -> String {
    let secs = log_time_ns / 1_000_000_000;
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    let (hh, mm, ss) = (rem / 3600, rem % 3600 / 60, rem % 60);
    format!("{prefix}-{y:04}{m:02}{d:02}T{hh:02}{mm:02}{ss:02}Z-{n:04}.mcap")
}

/// The proleptic Gregorian date of `days` since 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_the_utc_time_of_the_first_message() {
        assert_eq!(file_name("ugv", 0, 1), "ugv-19700101T000000Z-0001.mcap");
        // 2025-01-01T00:00:00Z, and a leap day.
        assert_eq!(file_name("ugv", 1_735_689_600_000_000_000, 2), "ugv-20250101T000000Z-0002.mcap");
        assert_eq!(file_name("a", 1_709_210_096_500_000_000, 12), "a-20240229T123456Z-0012.mcap");
    }
}
