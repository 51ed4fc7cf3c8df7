//! The planning window on the host's grid service (iceoryx2), for external viewers
//! and any other process that wants the map: `GridHeader` (origin, resolution, size,
//! sequence number, changed-cells box) in front of one byte per cell. The in-process actors
//! keep their own path (the mapper's sink); this is the copy into shared memory that every
//! subscriber on the host then reads without another copy.

use std::sync::Mutex;
use std::time::Duration;

use crate::node::GridUpdate;
use glide_messages::shm::GridHeader;
use glide_runtime::shm::{GridPublisher, ShmConfig, ShmNode};

/// The grid service's publisher, or nothing when shared memory is unavailable (logged once
/// at start: the vehicle drives on without external viewers).
pub struct GridOut {
    publisher: Option<Mutex<GridPublisher>>,
}

impl GridOut {
    /// Open the grid service of `cfg` on a node named after the vehicle.
    pub fn open(vehicle: &str, cfg: &ShmConfig) -> Self {
        let opened = ShmNode::open(&format!("glide-{vehicle}"), Duration::from_millis(cfg.cleanup_timeout_ms))
            .map_err(|e| e.to_string())
            .and_then(|node| GridPublisher::grid(&node, cfg).map_err(|e| e.to_string()));
        match opened {
            Ok(p) => {
                tracing::info!(service = p.service(), "publishing the planning window on the grid service");
                Self { publisher: Some(Mutex::new(p)) }
            }
            Err(e) => {
                tracing::warn!(error = %e, "grid service unavailable: the planning window stays in-process");
                Self { publisher: None }
            }
        }
    }

    /// Publish one window.
    pub fn publish(&self, u: &GridUpdate) {
        let Some(p) = &self.publisher else { return };
        let header = GridHeader {
            origin_x_m: u.geometry.origin.x,
            origin_y_m: u.geometry.origin.y,
            resolution_m: u.geometry.resolution_m,
            width: u.geometry.width,
            height: u.geometry.height,
            seq: u.change.seq,
            changed: u.change.changed,
        };
        if let Err(e) = p.lock().unwrap_or_else(|e| e.into_inner()).publish_copy(header, &u.cells) {
            tracing::debug!(error = %e, "grid window not published");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::grid::GridGeometry;
    use glide_messages::local::MapChange;
    use glide_messages::{CellBox, Point2};
    use glide_runtime::shm::GridSubscriber;

    #[test]
    fn a_window_reaches_a_subscriber_of_the_grid_service() {
        let cfg = ShmConfig { prefix: format!("glide-test/grid-out-{}", std::process::id()), ..ShmConfig::default() };
        let out = GridOut::open("grid-out-test", &cfg);
        let node = ShmNode::open("grid-out-test-sub", Duration::from_millis(500)).unwrap();
        let sub = GridSubscriber::grid(&node, &cfg).unwrap();
        let geometry = GridGeometry { origin: Point2::new(-75.0, -70.0), resolution_m: 0.5, width: 300, height: 300 };
        let mut cells = vec![0u8; geometry.len()];
        cells[geometry.index(10, 20)] = 2;
        let changed = CellBox { x0: 10, y0: 20, x1: 11, y1: 21 };
        let update = GridUpdate {
            geometry,
            cells: cells.clone().into(),
            change: MapChange { seq: 7, changed, new_obstacles: true },
            encloses_area: false,
        };
        out.publish(&update);
        let got = sub.receive_timeout(Duration::from_secs(10)).expect("window received");
        let h = *got.header();
        assert_eq!((h.width, h.height, h.seq, h.changed), (300, 300, 7, changed));
        assert_eq!((h.origin_x_m, h.origin_y_m, h.resolution_m), (-75.0, -70.0, 0.5));
        assert_eq!(got.payload(), &cells[..]);
    }
}
