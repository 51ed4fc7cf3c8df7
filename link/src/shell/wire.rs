//! The Zenoh side of a vehicle's link: the session, one publisher per peer (each peer's
//! frames key) and the subscriber of this vehicle's own key, opened and closed together.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use glide_messages::VehicleId;
use tokio::sync::mpsc;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::Session;

use super::error::ShellError;
use super::keyexpr::frames_for;
use super::session::{self, SessionSetup};

/// Where the wire is and what it feeds.
#[derive(Debug, Clone)]
pub(super) struct WireSetup {
    pub(super) session: SessionSetup,
    pub(super) fleet: String,
    pub(super) me: String,
    pub(super) peers: Vec<(VehicleId, String)>,
    pub(super) frames: mpsc::Sender<Vec<u8>>,
    pub(super) dropped: Arc<AtomicU64>,
}

/// An open session with its publishers and subscriber.
pub(super) struct Wire {
    pub(super) session: Session,
    pub(super) publishers: BTreeMap<VehicleId, Publisher<'static>>,
    _subscriber: Subscriber<()>,
}

impl Wire {
    /// Open the session and declare everything on it.
    pub(super) async fn open(setup: &WireSetup) -> Result<Wire, ShellError> {
        let session = session::open(&setup.session).await?;
        let zerr = |e: zenoh::Error| ShellError::Session(e.to_string());
        let mut publishers = BTreeMap::new();
        for (id, name) in &setup.peers {
            // Congestion control `Drop`: a frame that does not fit the transport's queue
            // is dropped, never blocking; the endpoint resends it.
            let publisher = session
                .declare_publisher(frames_for(&setup.fleet, name))
                .congestion_control(CongestionControl::Drop)
                .await
                .map_err(zerr)?;
            publishers.insert(*id, publisher);
        }
        let (frames, dropped) = (setup.frames.clone(), setup.dropped.clone());
        let subscriber = session
            .declare_subscriber(frames_for(&setup.fleet, &setup.me))
            .callback(move |sample| {
                if frames.try_send(sample.payload().to_bytes().into_owned()).is_err() {
                    dropped.fetch_add(1, Ordering::Relaxed);
                }
            })
            .await
            .map_err(zerr)?;
        Ok(Wire { session, publishers, _subscriber: subscriber })
    }

    /// Close the session.
    pub(super) async fn close(self) {
        let _ = self.session.close().await;
    }
}
