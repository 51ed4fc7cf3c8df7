//! The iceoryx2 pose service: [`PoseSample`]s from an external localiser.
//!
//! Publish-subscribe service `<shm.prefix>/<service>` with payload [`PoseSample`] (type name
//! [`PoseSample::TYPE_NAME`], no user header) and an event service of the same name that
//! publishers notify after each send; the subscriber sleeps on it. The service's limits are
//! [`SERVICE_LIMITS`]; a publisher that creates the service first must use the same
//! (`scripts/examples/publish_pose.py` does).

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use glide_runtime::clock::monotonic_us;
use glide_runtime::shm::channel::MAX_EVENT_ID;
use glide_runtime::shm::ShmNode;
use iceoryx2::prelude::*;

use super::{SourceError, SourceHandle, SourceStats, POLL_STOP};
use crate::fix::PoseFix;
use crate::sample::PoseSample;

// SAFETY: `PoseSample` is `repr(C)` of plain integers and floats (no pointers, no heap); its
// layout is pinned by the `the_layout_is_the_documented_one` test, and its type name is the
// fixed constant a foreign publisher registers.
unsafe impl ZeroCopySend for PoseSample {
    unsafe fn type_name() -> &'static str {
        Self::TYPE_NAME
    }
}

/// The pose service's limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServiceLimits {
    /// Samples a subscriber queues (the newest overwrite the oldest).
    pub subscriber_buffer: usize,
    /// Samples a late subscriber gets on connection.
    pub history: usize,
    /// Subscribers.
    pub max_subscribers: usize,
    /// Publishers (a localiser, and a spare for a fallback one).
    pub max_publishers: usize,
    /// Processes.
    pub max_nodes: usize,
}

/// What the service is created with.
pub const SERVICE_LIMITS: ServiceLimits =
    ServiceLimits { subscriber_buffer: 8, history: 1, max_subscribers: 4, max_publishers: 2, max_nodes: 8 };

/// CLOCK_MONOTONIC, µs: the pose service's time base.
pub fn clock_monotonic_us() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    (ts.tv_sec.max(0) as u64) * 1_000_000 + (ts.tv_nsec.max(0) as u64) / 1000
}

/// Subscribe to `service` (the full name, `<shm.prefix>/pose/samples`) and start the
/// source. Each sample's age (CLOCK_MONOTONIC now minus its `time_us`) is kept: its fix is
/// stamped that long before now on the vehicle clock.
pub fn spawn_shm_pose(
    node: &ShmNode,
    service: &str,
    on_fix: impl Fn(PoseFix) + Send + 'static,
) -> Result<SourceHandle, SourceError> {
    let err = |detail: String| SourceError::Shm { service: service.to_owned(), detail };
    let name = ServiceName::new(service).map_err(|e| err(e.to_string()))?;
    let l = SERVICE_LIMITS;
    let data = node
        .node()
        .service_builder(&name)
        .publish_subscribe::<PoseSample>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(l.subscriber_buffer)
        .history_size(l.history)
        .max_subscribers(l.max_subscribers)
        .max_publishers(l.max_publishers)
        .max_nodes(l.max_nodes)
        .open_or_create()
        .map_err(|e| err(e.to_string()))?;
    let event = node
        .node()
        .service_builder(&name)
        .event()
        .max_notifiers(l.max_publishers)
        .max_listeners(l.max_subscribers)
        .max_nodes(l.max_nodes)
        .event_id_max_value(MAX_EVENT_ID)
        .open_or_create()
        .map_err(|e| err(e.to_string()))?;
    let subscriber =
        data.subscriber_builder().buffer_size(l.subscriber_buffer).create().map_err(|e| err(e.to_string()))?;
    let listener = event.listener_builder().create().map_err(|e| err(e.to_string()))?;
    let stats = Arc::new(SourceStats::default());
    let thread_stats = stats.clone();
    let node = node.clone();
    // iceoryx2's ports are not `Send` across all variants; the thread owns everything it
    // uses from here on, moved in as one value.
    let ports = Ports { subscriber, listener, _node: node };
    SourceHandle::spawn("pose-shm", stats, None, move |stop| {
        let ports = ports;
        while !stop.load(Ordering::Relaxed) {
            loop {
                match ports.subscriber.receive() {
                    Ok(Some(sample)) => {
                        let s: PoseSample = *sample.payload();
                        drop(sample);
                        match s.to_fix() {
                            Ok(mut fix) => {
                                let age = clock_monotonic_us().saturating_sub(s.time_us);
                                fix.time_us = monotonic_us().saturating_sub(age);
                                fix.heading_time_us = Some(fix.time_us);
                                thread_stats.count_sample(true);
                                on_fix(fix);
                            }
                            Err(_) => thread_stats.count_sample(false),
                        }
                    }
                    Ok(None) => break,
                    Err(_) => {
                        thread_stats.count_io_error();
                        break;
                    }
                }
            }
            if ports.listener.timed_wait(|_| {}, POLL_STOP).is_err() {
                thread_stats.count_io_error();
                std::thread::sleep(Duration::from_millis(10));
            }
        }
    })
}

struct Ports {
    subscriber: iceoryx2::port::subscriber::Subscriber<glide_runtime::shm::ShmService, PoseSample, ()>,
    listener: iceoryx2::port::listener::Listener<glide_runtime::shm::ShmService>,
    _node: ShmNode,
}
