//! LiDAR point clouds: [`CloudHeader`] + one [`glide_messages::shm::CloudPoint`] (16 bytes)
//! per return, one sample per revolution, for any consumer on the host.

use glide_messages::shm::CloudHeader;

use super::channel::{Received, ShmHeader, SlicePublisher, SliceSubscriber};
use super::config::ShmConfig;
use super::error::ShmOpenError;
use super::node::ShmNode;

impl ShmHeader for CloudHeader {
    fn check(&self, len: usize) -> Result<(), glide_messages::shm::HeaderError> {
        self.validate(len)
    }
}

/// Publishes point clouds.
pub type CloudPublisher = SlicePublisher<CloudHeader>;
/// Receives point clouds.
pub type CloudSubscriber = SliceSubscriber<CloudHeader>;
/// One received point cloud, in shared memory.
pub type CloudSample = Received<CloudHeader>;

impl SlicePublisher<CloudHeader> {
    /// The publisher of this vehicle's point-cloud service (`<prefix>/<cloud.name>`).
    pub fn cloud(node: &ShmNode, cfg: &ShmConfig) -> Result<Self, ShmOpenError> {
        Self::create(node, &cfg.service_name(&cfg.cloud), &cfg.cloud)
    }
}

impl SliceSubscriber<CloudHeader> {
    /// A subscriber of this vehicle's point-cloud service.
    pub fn cloud(node: &ShmNode, cfg: &ShmConfig) -> Result<Self, ShmOpenError> {
        Self::create(node, &cfg.service_name(&cfg.cloud), &cfg.cloud)
    }
}
