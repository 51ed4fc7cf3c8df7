//! What an endpoint has done, for the operator view.

use crate::reject::RejectCounts;

/// Counters of one endpoint since it started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Data frames sent for the first time.
    pub frames_sent: u64,
    /// Data frames sent again.
    pub frames_resent: u64,
    /// Control frames sent.
    pub control_sent: u64,
    /// Bytes of every frame sent.
    pub bytes_sent: u64,
    /// Frames received, valid or not.
    pub frames_received: u64,
    /// Messages delivered to this vehicle.
    pub delivered: u64,
    /// Outbox entries the peers acknowledged.
    pub acknowledged: u64,
    /// Expiring entries dropped by this sender once older than their lifetime.
    pub expired_unsent: u64,
    /// Received frames refused, by reason.
    pub rejected: RejectCounts,
    /// This vehicle's messages the peers reported they refused, by reason.
    pub rejected_by_peers: RejectCounts,
}
