//! Zero-copy on-host transport over iceoryx2 shared memory.
//!
//! Camera frames ([`image`]), occupancy-grid windows ([`grid`]) and LiDAR point clouds
//! ([`cloud`]) are `header + bytes`
//! samples: the producer loans memory in the publisher's segment, writes into it and sends;
//! subscribers — in this process, another process, or another language — read the very same
//! bytes. Every data service has an event service of the same name that the publisher
//! signals after each send ([`channel::SAMPLE_PUBLISHED`]), so subscribers sleep until a
//! sample arrives, with a timeout on every wait.
//!
//! * [`ShmConfig`]: service names (`glide/<fleet>/<vehicle>/camera/frames`) and sizes.
//! * [`ShmNode`]: one per process; start-up removes the resources of dead nodes.
//! * [`SlicePublisher`] / [`SliceSubscriber`] / [`AsyncSliceSubscriber`]: the generic ports.
//! * [`mapping`]: where a pointer lives, to check that nothing was copied.
//!
//! A Python peer (PyPI `iceoryx2` 0.10, the same version as the crate) publishes a frame as a
//! `ctypes.c_uint8` slice with a `ctypes.Structure` user header laid out like
//! [`glide_messages::shm::ImageHeader`] whose `type_name()` returns
//! [`glide_messages::shm::ImageHeader::TYPE_NAME`], then calls `notify()` on a notifier of
//! the event service of the same name.

pub mod channel;
pub mod cloud;
pub mod config;
pub mod error;
pub mod grid;
pub mod image;
pub mod mapping;
pub mod node;

pub use channel::{
    AsyncSliceSubscriber, Received, ShmHeader, SliceLoan, SlicePublisher, SliceSubscriber, WrittenSample,
};
pub use cloud::{CloudPublisher, CloudSample, CloudSubscriber};
pub use config::{ShmConfig, SliceServiceConfig};
pub use error::{ShmNodeError, ShmOpenError, ShmReceiveError, ShmSendError};
pub use grid::{GridPublisher, GridSample, GridSubscriber};
pub use image::{ImagePublisher, ImageSample, ImageSubscriber};
pub use node::{list_nodes, DeadNodeCleanup, NodeEntry, ShmNode, ShmService};
