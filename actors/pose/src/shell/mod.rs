//! The sources' I/O (feature `shell`): each source is a thread that reads its input, runs
//! the core, and hands every [`PoseFix`] to a callback, with counters readable at any time
//! from [`SourceStats`].
//!
//! * [`udp::spawn_nmea_udp`]: NMEA datagrams on a UDP socket.
//! * [`serial::spawn_nmea_serial`]: NMEA on a serial device (the `serialport` crate,
//!   without libudev).
//! * [`shm::spawn_shm_pose`]: [`crate::PoseSample`]s on the iceoryx2 pose service.
//! * [`ros::spawn_ros_odometry`]: `nav_msgs/msg/Odometry` payloads from a channel that a
//!   Zenoh subscriber (the link crate's) fills.
//!
//! Fixes carry the vehicle clock (`glide_runtime::clock::monotonic_us`): the NMEA sources
//! stamp each line on receipt; the pose service's samples, stamped by their publisher in
//! CLOCK_MONOTONIC, keep their age. Dropping a [`SourceHandle`] stops its thread (within
//! one read timeout).

mod nmea_stream;
pub mod ros;
pub mod serial;
pub mod shm;
pub mod stats;
pub mod udp;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

pub use stats::{SourceStats, StatsSnapshot};

use crate::fix::PoseFix;

/// How long a source's blocking read waits before it looks at its stop flag.
pub const POLL_STOP: Duration = Duration::from_millis(100);

/// The callback a source hands its fixes to (called on the source's thread).
pub type OnFix = Box<dyn Fn(PoseFix) + Send + 'static>;

/// Why a source could not start.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The UDP socket could not be bound.
    #[error("binding the NMEA UDP socket {addr}: {source}")]
    Bind {
        /// The configured address.
        addr: String,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The serial device could not be opened.
    #[error("opening the NMEA serial device {device} at {baud} baud: {detail}")]
    Serial {
        /// The configured tty.
        device: String,
        /// The configured rate.
        baud: u32,
        /// The system's reason.
        detail: String,
    },
    /// The iceoryx2 node or the pose service could not be opened.
    #[error("opening the pose service {service}: {detail}")]
    Shm {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        detail: String,
    },
    /// The thread could not be started.
    #[error("starting the pose source thread: {0}")]
    Thread(std::io::Error),
}

/// A running source: its counters, and its thread, stopped on drop.
#[derive(Debug)]
pub struct SourceHandle {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    stats: Arc<SourceStats>,
    local_addr: Option<std::net::SocketAddr>,
}

impl SourceHandle {
    fn spawn(
        name: &str,
        stats: Arc<SourceStats>,
        local_addr: Option<std::net::SocketAddr>,
        body: impl FnOnce(Arc<AtomicBool>) + Send + 'static,
    ) -> Result<Self, SourceError> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread =
            std::thread::Builder::new().name(name.into()).spawn(move || body(flag)).map_err(SourceError::Thread)?;
        Ok(Self { stop, thread: Some(thread), stats, local_addr })
    }

    /// The source's counters.
    pub fn stats(&self) -> &Arc<SourceStats> {
        &self.stats
    }

    /// The UDP source's bound address (with the port the system chose for port 0).
    pub fn local_addr(&self) -> Option<std::net::SocketAddr> {
        self.local_addr
    }

    /// Whether the thread has ended (an I/O error it could not recover from).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Stop the thread and wait for it.
    pub fn stop(mut self) {
        self.halt();
    }

    fn halt(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for SourceHandle {
    fn drop(&mut self) {
        self.halt();
    }
}
