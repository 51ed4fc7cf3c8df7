//! When each VLP-32C firing happens relative to its packet's timestamp.
//!
//! From the VLP-32C user manual (Velodyne 63-9325, "Precision Azimuth Calculation" and
//! "Exact Point Timing"; the same table velodyne_decoder builds for the VLP-32C): the 32
//! lasers fire in 16 pairs, one pair per 2.304 µs firing group (channels 2k and 2k + 1
//! together); the 16 groups take 36.864 µs and a recharge of 18.432 µs follows, so one
//! firing sequence is 55.296 µs. A data block holds one sequence in single-return modes; in
//! dual-return mode a pair of blocks holds one sequence (its two returns). The packet's
//! timestamp is the time of the first firing of its first block.
//!
//! | block (single) | channel | offset |
//! |---|---|---|
//! | `b` | `c` | `55.296 × b + 2.304 × ⌊c / 2⌋` µs |
//!
//! In dual-return mode the sequence index is `⌊b / 2⌋`.

use crate::packet::{ReturnMode, BLOCKS};

/// One firing group (a pair of lasers), microseconds.
pub const FIRING_GROUP_US: f64 = 2.304;

/// Firing groups in one sequence (32 lasers fired two at a time).
pub const FIRING_GROUPS: usize = 16;

/// One firing sequence: 16 groups and the recharge (8 idle group slots), microseconds.
pub const SEQUENCE_US: f64 = 55.296;

/// The firing sequence a block holds.
pub const fn sequence_of(block: usize, mode: ReturnMode) -> usize {
    match mode {
        ReturnMode::Dual => block / 2,
        ReturnMode::Strongest | ReturnMode::Last => block,
    }
}

/// The firing time of `channel` in `block` after the packet's timestamp, microseconds.
pub fn firing_offset_us(block: usize, channel: usize, mode: ReturnMode) -> f64 {
    SEQUENCE_US * sequence_of(block, mode) as f64 + FIRING_GROUP_US * (channel / 2) as f64
}

/// How much of one sequence has passed when `channel` fires (0 ..= 15/24), the fraction by
/// which its azimuth lies between its block's and the next sequence's.
pub fn sequence_fraction(channel: usize) -> f64 {
    FIRING_GROUP_US * (channel / 2) as f64 / SEQUENCE_US
}

/// Firing sequences one packet spans.
pub const fn sequences_per_packet(mode: ReturnMode) -> usize {
    match mode {
        ReturnMode::Dual => BLOCKS / 2,
        ReturnMode::Strongest | ReturnMode::Last => BLOCKS,
    }
}

/// The time one packet spans, microseconds (663.552 µs single return, 331.776 µs dual).
pub fn packet_period_us(mode: ReturnMode) -> f64 {
    SEQUENCE_US * sequences_per_packet(mode) as f64
}

/// Packets the sensor sends per second (about 1507 single return, 3014 dual), whatever the
/// rotation rate: the firing rate is fixed, the rotation rate sets the azimuth step.
pub fn packets_per_second(mode: ReturnMode) -> f64 {
    1e6 / packet_period_us(mode)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_manual_figures() {
        assert!((FIRING_GROUP_US * FIRING_GROUPS as f64 + 18.432 - SEQUENCE_US).abs() < 1e-9);
        assert!((firing_offset_us(11, 31, ReturnMode::Strongest) - (55.296 * 11.0 + 2.304 * 15.0)).abs() < 1e-9);
        assert!((firing_offset_us(3, 1, ReturnMode::Dual) - 55.296).abs() < 1e-9);
        assert!((packets_per_second(ReturnMode::Strongest) - 1507.04).abs() < 0.01);
        assert!((packets_per_second(ReturnMode::Dual) - 3014.08).abs() < 0.01);
    }
}
