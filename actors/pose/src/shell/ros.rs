//! The ros-odometry source's thread: `nav_msgs/msg/Odometry` payloads from a channel
//! through [`RosOdometryCore`], fixes to the callback.
//!
//! The Zenoh subscriber lives in the link crate (this crate has no Zenoh): its callback
//! hands each sample's bytes to the [`PayloadSender`] of [`payload_channel`], which never
//! blocks (a full queue drops the payload and counts it as an I/O error). The thread ends
//! when the sender side is gone, so a subscriber that died shows as a finished source.
//!
//! Dropped payloads are counted by reason ([`StatsSnapshot::ros`](super::StatsSnapshot))
//! and logged: the first at once, then at most one line per [`REJECT_LOG_PERIOD_US`] with
//! the count since the last line and the latest reason.

use std::sync::atomic::Ordering;
use std::sync::mpsc::{self, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;

use glide_runtime::clock::monotonic_us;

use super::{SourceError, SourceHandle, SourceStats, POLL_STOP};
use crate::config::PoseSourceConfig;
use crate::fix::PoseFix;
use crate::ros::RosOdometryCore;

/// Payloads waiting for the source's thread (a 50 Hz stream is a few ms of work behind).
pub const PAYLOAD_QUEUE: usize = 64;
/// Dropped payloads are logged at most this often, µs.
pub const REJECT_LOG_PERIOD_US: u64 = 10_000_000;

/// Where a subscriber's callback puts payloads; cheap to clone, never blocks.
#[derive(Debug, Clone)]
pub struct PayloadSender {
    tx: SyncSender<Vec<u8>>,
    stats: Arc<SourceStats>,
}

impl PayloadSender {
    /// Queue one payload; a full queue drops it (counted).
    pub fn send(&self, payload: &[u8]) {
        if let Err(TrySendError::Full(_)) = self.tx.try_send(payload.to_vec()) {
            self.stats.count_io_error();
        }
    }
}

/// The receiving side, for [`spawn_ros_odometry`].
#[derive(Debug)]
pub struct PayloadReceiver {
    rx: mpsc::Receiver<Vec<u8>>,
    stats: Arc<SourceStats>,
}

/// A payload queue of [`PAYLOAD_QUEUE`] and the counters it and the source share.
pub fn payload_channel() -> (PayloadSender, PayloadReceiver) {
    let (tx, rx) = mpsc::sync_channel(PAYLOAD_QUEUE);
    let stats = Arc::new(SourceStats::default());
    (PayloadSender { tx, stats: stats.clone() }, PayloadReceiver { rx, stats })
}

/// The host's UNIX clock, µs (ROS time's base).
pub fn unix_now_us() -> i64 {
    match std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
        Ok(d) => i64::try_from(d.as_micros()).unwrap_or(i64::MAX),
        Err(e) => -i64::try_from(e.duration().as_micros()).unwrap_or(i64::MAX),
    }
}

/// Start the source on `payloads`, placing the stack's frame by `cfg.frame_offset`.
/// `keep` (the Zenoh subscriber and its session) lives as long as the thread.
pub fn spawn_ros_odometry(
    cfg: &PoseSourceConfig,
    payloads: PayloadReceiver,
    keep: impl Send + 'static,
    on_fix: impl Fn(PoseFix) + Send + 'static,
) -> Result<SourceHandle, SourceError> {
    let mut core = RosOdometryCore::new(cfg.frame_offset);
    let PayloadReceiver { rx, stats } = payloads;
    let thread_stats = stats.clone();
    SourceHandle::spawn("pose-ros-odometry", stats, None, move |stop| {
        let _keep = keep;
        let mut log = RejectLog::default();
        while !stop.load(Ordering::Relaxed) {
            let payload = match rx.recv_timeout(POLL_STOP) {
                Ok(p) => p,
                Err(RecvTimeoutError::Timeout) => continue,
                Err(RecvTimeoutError::Disconnected) => break,
            };
            let now = monotonic_us();
            match core.on_payload(&payload, unix_now_us(), now) {
                Ok(fix) => {
                    thread_stats.count_sample(true);
                    on_fix(fix);
                }
                Err(why) => {
                    thread_stats.count_sample(false);
                    thread_stats.store_ros(&core.counts());
                    if let Some(since) = log.due(now) {
                        tracing::warn!(
                            dropped = since,
                            total = core.counts().rejected(),
                            reason = %why,
                            "pose: ros-odometry payload(s) dropped"
                        );
                    }
                }
            }
        }
    })
}

/// The rate limit of the dropped-payload log.
#[derive(Debug, Default)]
struct RejectLog {
    last_us: Option<u64>,
    unreported: u64,
}

impl RejectLog {
    /// One more drop at `now_us`: how many to report now, if a line is due.
    fn due(&mut self, now_us: u64) -> Option<u64> {
        self.unreported += 1;
        let due = self.last_us.is_none_or(|t| now_us.saturating_sub(t) >= REJECT_LOG_PERIOD_US);
        due.then(|| {
            self.last_us = Some(now_us);
            std::mem::take(&mut self.unreported)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::{encode_odometry, ByteOrder, Odometry};

    #[test]
    fn drops_are_logged_first_then_once_a_period() {
        let mut log = RejectLog::default();
        assert_eq!(log.due(0), Some(1));
        assert_eq!(log.due(1), None);
        assert_eq!(log.due(REJECT_LOG_PERIOD_US - 1), None);
        assert_eq!(log.due(REJECT_LOG_PERIOD_US), Some(3));
    }

    #[test]
    fn payloads_become_fixes_and_bad_ones_are_counted() {
        let (tx, rx) = payload_channel();
        let (fixes, got) = mpsc::channel();
        let source = spawn_ros_odometry(&PoseSourceConfig::default(), rx, (), move |f| {
            let _ = fixes.send(f);
        })
        .unwrap();
        let m = Odometry { position: [1.0, 2.0, 3.0], orientation: [0.0, 0.0, 0.0, 1.0], ..Odometry::default() };
        tx.send(&[0, 1, 0, 0, 1]);
        tx.send(&encode_odometry(&m, ByteOrder::Little));
        let f = got.recv_timeout(std::time::Duration::from_secs(30)).unwrap();
        assert_eq!((f.pose.x, f.pose.y, f.z_m), (1.0, 2.0, 3.0));
        drop(tx);
        // The sender gone, the thread ends.
        let end = std::time::Instant::now() + std::time::Duration::from_secs(30);
        while !source.is_finished() && std::time::Instant::now() < end {
            std::thread::sleep(POLL_STOP);
        }
        assert!(source.is_finished());
        let s = source.stats().snapshot();
        assert_eq!((s.samples, s.rejected_samples, s.nmea.fixes, s.ros.truncated), (2, 1, 1, 1));
    }
}
