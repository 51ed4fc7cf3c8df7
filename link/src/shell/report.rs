//! The operator view of the link (`glide status`, panel `link`): peers seen and since when,
//! outbox depth and oldest unacknowledged age per (peer, stream), delivered / resent /
//! rejected counts by reason, bytes per second per peer.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// One peer as the link sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeerReport {
    /// Its vehicle id.
    pub id: u16,
    /// Heard from (an authenticated frame) within the silence limit.
    pub connected: bool,
    /// Since when it has been heard continuously, microseconds since the Unix epoch.
    pub since_unix_us: Option<u64>,
    /// For how long it has been heard continuously, seconds.
    pub connected_for_s: Option<f64>,
    /// Seconds since it was last heard.
    pub last_heard_s: Option<f64>,
    /// Bytes per second put on the wire to it (frames of this link), over the last report.
    pub tx_bytes_per_s: f64,
    /// Bytes per second received claiming to come from it, over the last report.
    pub rx_bytes_per_s: f64,
    /// Bytes put on the wire to it since start.
    pub tx_bytes: u64,
    /// Bytes received claiming to come from it since start.
    pub rx_bytes: u64,
}

/// One (peer, stream) of the outbox.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutboxReport {
    /// Entries not yet acknowledged.
    pub depth: u64,
    /// Seconds the oldest of them has waited.
    pub oldest_unacked_s: f64,
}

/// The whole operator view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkReport {
    /// `zenoh`.
    pub transport: String,
    /// This boot's epoch.
    pub epoch: u32,
    /// Every peer, by name.
    pub peers: BTreeMap<String, PeerReport>,
    /// The outbox by `<peer>/<stream>`, non-empty ones only.
    pub outbox: BTreeMap<String, OutboxReport>,
    /// Bytes the outbox holds, against `quota_bytes`.
    pub outbox_bytes: u64,
    /// The outbox's quota.
    pub quota_bytes: u64,
    /// Commits the store made since start (each durable, each a group of writes).
    pub store_commits: u64,
    /// Writes those commits carried.
    pub store_writes: u64,
    /// Never-drop messages kept to replay to a restarted subscriber.
    pub replay_messages: u64,
    /// Messages handed to the link by this vehicle's actors.
    pub queued: u64,
    /// Data frames sent for the first time.
    pub sent: u64,
    /// Data frames sent again.
    pub resent: u64,
    /// Control frames sent (acknowledgements, keepalives, clock samples).
    pub control_sent: u64,
    /// Frames received, valid or not.
    pub frames_received: u64,
    /// Entries the peers acknowledged.
    pub acknowledged: u64,
    /// Messages delivered to this vehicle.
    pub delivered: u64,
    /// Scout tasks dropped unsent once older than their lifetime.
    pub expired_unsent: u64,
    /// Sends refused because the quota was full.
    pub refused_quota_full: u64,
    /// Frames dropped before the endpoint saw them (its input queue was full).
    pub dropped_at_input: u64,
    /// Received frames refused, by reason.
    pub rejected: BTreeMap<String, u64>,
    /// This vehicle's messages the peers reported refusing, by reason.
    pub rejected_by_peers: BTreeMap<String, u64>,
}
