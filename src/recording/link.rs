//! A UAV's messages to the fleet as log lines: the link its actors send through, recording
//! each message's kind as it is sent (the [`keepalive`]s, once a second each, are left out).
//! The UGV's are recorded at its wiring's link sink and in its cores' steps; what a UAV
//! receives, by the recorder child.

use std::sync::Arc;

use glide_messages::{VehicleId, WireMessage};
use glide_recorder::foxglove::LogLevel;
use glide_runtime::link::{Link, LinkError, LinkReceipt, LinkStats, SharedLink, Subscription};

use super::live::LiveRecording;
use super::ugv::wire_kind;

/// `inner`, with every message sent through it recorded (see the module docs).
pub(crate) struct RecordedLink {
    inner: SharedLink,
    rec: Arc<LiveRecording>,
}

impl RecordedLink {
    /// `inner`, recorded into `rec`.
    pub(crate) fn wrap(inner: SharedLink, rec: Arc<LiveRecording>) -> SharedLink {
        Arc::new(Self { inner, rec })
    }

    fn note(&self, msg: &WireMessage) {
        if !keepalive(msg) {
            self.rec.log(LogLevel::Info, "link", format!("to the fleet: {}", wire_kind(msg)));
        }
    }
}

/// The heartbeat and the vehicle state: every vehicle sends them once a second, and a log
/// line each would bury the rest.
pub(crate) fn keepalive(msg: &WireMessage) -> bool {
    matches!(msg, WireMessage::Heartbeat(_) | WireMessage::VehicleState(_))
}

impl Link for RecordedLink {
    fn vehicle(&self) -> VehicleId {
        self.inner.vehicle()
    }

    fn send(&self, msg: WireMessage) -> Result<(), LinkError> {
        self.note(&msg);
        self.inner.send(msg)
    }

    fn send_with_receipt(&self, msg: WireMessage) -> Result<LinkReceipt, LinkError> {
        self.note(&msg);
        self.inner.send_with_receipt(msg)
    }

    fn subscribe(&self) -> Subscription {
        self.inner.subscribe()
    }

    fn stats(&self) -> LinkStats {
        self.inner.stats()
    }
}
