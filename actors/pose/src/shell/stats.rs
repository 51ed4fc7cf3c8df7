//! A source's counters, shared between its thread and whoever watches it.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::fuse::SourceCounters;
use crate::nmea::BadCounts;
use crate::ros::RosCounts;

/// Counters a source thread updates and any thread reads.
#[derive(Debug, Default)]
pub struct SourceStats {
    sentences: AtomicU64,
    fixes: AtomicU64,
    no_position: AtomicU64,
    bad: [AtomicU64; 9],
    samples: AtomicU64,
    rejected_samples: AtomicU64,
    io_errors: AtomicU64,
    ros: [AtomicU64; 6],
}

/// A reading of [`SourceStats`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StatsSnapshot {
    /// NMEA: the core's counters (sentences, rejected lines by reason, fixes).
    pub nmea: SourceCounters,
    /// Pose service: samples received; ros-odometry: payloads received.
    pub samples: u64,
    /// Pose service and ros-odometry: samples dropped (unknown quality, non-finite values,
    /// undecodable payloads).
    pub rejected_samples: u64,
    /// Read errors the thread carried on after (ros-odometry: payloads dropped because the
    /// source's queue was full).
    pub io_errors: u64,
    /// ros-odometry: payloads dropped by reason (`payloads` and `fixes` are in `samples`
    /// and `nmea.fixes`).
    pub ros: RosCounts,
}

impl SourceStats {
    /// Publish the NMEA core's counters.
    pub fn store_nmea(&self, c: &SourceCounters) {
        self.sentences.store(c.sentences, Ordering::Relaxed);
        self.fixes.store(c.fixes, Ordering::Relaxed);
        self.no_position.store(c.no_position, Ordering::Relaxed);
        let b = &c.bad;
        let values = [
            b.empty,
            b.too_long,
            b.not_ascii,
            b.no_start,
            b.no_checksum,
            b.checksum_mismatch,
            b.bad_address,
            b.malformed,
            b.no_solution,
        ];
        for (slot, v) in self.bad.iter().zip(values) {
            slot.store(v, Ordering::Relaxed);
        }
    }

    /// Count one pose-service sample, and whether it was used.
    pub fn count_sample(&self, used: bool) {
        self.samples.fetch_add(1, Ordering::Relaxed);
        if used {
            self.fixes.fetch_add(1, Ordering::Relaxed);
        } else {
            self.rejected_samples.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Publish the ros-odometry core's drop counters.
    pub fn store_ros(&self, c: &RosCounts) {
        let values =
            [c.truncated, c.bad_encapsulation, c.bad_string, c.bad_stamp, c.not_finite, c.degenerate_quaternion];
        for (slot, v) in self.ros.iter().zip(values) {
            slot.store(v, Ordering::Relaxed);
        }
    }

    /// Count a read error.
    pub fn count_io_error(&self) {
        self.io_errors.fetch_add(1, Ordering::Relaxed);
    }

    /// The counters now.
    pub fn snapshot(&self) -> StatsSnapshot {
        let l = |a: &AtomicU64| a.load(Ordering::Relaxed);
        let b = &self.bad;
        StatsSnapshot {
            nmea: SourceCounters {
                sentences: l(&self.sentences),
                fixes: l(&self.fixes),
                no_position: l(&self.no_position),
                bad: BadCounts {
                    empty: l(&b[0]),
                    too_long: l(&b[1]),
                    not_ascii: l(&b[2]),
                    no_start: l(&b[3]),
                    no_checksum: l(&b[4]),
                    checksum_mismatch: l(&b[5]),
                    bad_address: l(&b[6]),
                    malformed: l(&b[7]),
                    no_solution: l(&b[8]),
                },
            },
            samples: l(&self.samples),
            rejected_samples: l(&self.rejected_samples),
            io_errors: l(&self.io_errors),
            ros: RosCounts {
                payloads: l(&self.samples),
                fixes: l(&self.fixes),
                truncated: l(&self.ros[0]),
                bad_encapsulation: l(&self.ros[1]),
                bad_string: l(&self.ros[2]),
                bad_stamp: l(&self.ros[3]),
                not_finite: l(&self.ros[4]),
                degenerate_quaternion: l(&self.ros[5]),
            },
        }
    }
}
