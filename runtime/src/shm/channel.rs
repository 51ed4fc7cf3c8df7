//! Header-plus-bytes publish/subscribe with an event service that wakes subscribers.
//!
//! Every data service `S` (publish-subscribe, payload `[u8]`, user header `H`) has a
//! companion iceoryx2 *event* service of the same name `S`. A publisher notifies it with
//! [`SAMPLE_PUBLISHED`] after each send, so any subscriber — this module, or a Python or C
//! process holding an iceoryx2 `Listener` on `S` — sleeps in the kernel until a sample is
//! there. Nothing polls.

use std::fmt::Debug;
use std::mem::MaybeUninit;
use std::os::fd::{AsRawFd, RawFd};
use std::time::{Duration, Instant};

use glide_messages::shm::HeaderError;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use tokio::io::unix::AsyncFd;

use super::config::SliceServiceConfig;
use super::error::{ShmOpenError, ShmReceiveError, ShmSendError};
use super::node::{ShmNode, ShmService};

/// The event id a publisher signals after each sample. Listeners wake on any id; foreign
/// publishers may signal their notifier's default (0).
pub const SAMPLE_PUBLISHED: EventId = EventId::new(1);

/// The largest event id the event services accept.
pub const MAX_EVENT_ID: usize = 15;

/// A user header that can describe (and check) the bytes behind it.
pub trait ShmHeader: Debug + Default + Copy + ZeroCopySend + Send + Sync + 'static {
    /// Check that this header describes a payload of `len` bytes.
    fn check(&self, len: usize) -> Result<(), HeaderError>;
}

impl ShmHeader for glide_messages::shm::ImageHeader {
    fn check(&self, len: usize) -> Result<(), HeaderError> {
        self.validate(len).map(|_| ())
    }
}

impl ShmHeader for glide_messages::shm::GridHeader {
    fn check(&self, len: usize) -> Result<(), HeaderError> {
        self.validate(len)
    }
}

struct Services<H: ShmHeader> {
    name: String,
    data: publish_subscribe::PortFactory<ShmService, [u8], H>,
    event: event::PortFactory<ShmService>,
}

fn open_services<H: ShmHeader>(
    node: &ShmNode,
    name: &str,
    cfg: &SliceServiceConfig,
) -> Result<Services<H>, ShmOpenError> {
    let service_name = ServiceName::new(name)
        .map_err(|e| ShmOpenError::BadServiceName { service: name.to_owned(), detail: e.to_string() })?;
    let data = node
        .node()
        .service_builder(&service_name)
        .publish_subscribe::<[u8]>()
        .user_header::<H>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(cfg.subscriber_buffer)
        .subscriber_max_borrowed_samples(cfg.subscriber_max_borrowed)
        .history_size(cfg.history)
        .max_subscribers(cfg.max_subscribers)
        .max_publishers(cfg.max_publishers)
        .max_nodes(cfg.max_nodes)
        .open_or_create()
        .map_err(|e| ShmOpenError::Service { service: name.to_owned(), detail: e.to_string() })?;
    let event = node
        .node()
        .service_builder(&service_name)
        .event()
        .max_notifiers(cfg.max_publishers)
        .max_listeners(cfg.max_subscribers)
        .max_nodes(cfg.max_nodes)
        .event_id_max_value(MAX_EVENT_ID)
        .open_or_create()
        .map_err(|e| ShmOpenError::Event { service: name.to_owned(), detail: e.to_string() })?;
    Ok(Services { name: name.to_owned(), data, event })
}

fn port_error(service: &str) -> impl Fn(&dyn std::fmt::Display) -> ShmOpenError + '_ {
    move |e| ShmOpenError::Port { service: service.to_owned(), detail: e.to_string() }
}

/// Publishes `H` + bytes samples that the producer writes in place, into shared memory.
pub struct SlicePublisher<H: ShmHeader> {
    publisher: Publisher<ShmService, [u8], H>,
    notifier: Notifier<ShmService>,
    max_payload_bytes: usize,
    service: String,
    _node: ShmNode,
}

impl<H: ShmHeader> SlicePublisher<H> {
    /// Open (or create) the service `name` sized by `cfg`, and a publisher on it.
    pub fn create(node: &ShmNode, name: &str, cfg: &SliceServiceConfig) -> Result<Self, ShmOpenError> {
        let s = open_services::<H>(node, name, cfg)?;
        let err = port_error(name);
        let publisher = s
            .data
            .publisher_builder()
            .initial_max_slice_len(cfg.max_payload_bytes)
            .allocation_strategy(AllocationStrategy::Static)
            .max_loaned_samples(cfg.max_loans)
            .create()
            .map_err(|e| err(&e))?;
        let notifier = s.event.notifier_builder().default_event_id(SAMPLE_PUBLISHED).create().map_err(|e| err(&e))?;
        Ok(Self { publisher, notifier, max_payload_bytes: cfg.max_payload_bytes, service: s.name, _node: node.clone() })
    }

    /// Loan `len` bytes of shared memory, headed by `header` (checked against `len`).
    pub fn loan(&self, header: H, len: usize) -> Result<SliceLoan<'_, H>, ShmSendError> {
        if len > self.max_payload_bytes {
            return Err(ShmSendError::TooLarge { len, max: self.max_payload_bytes });
        }
        header.check(len)?;
        let mut sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| ShmSendError::Loan { service: self.service.clone(), detail: e.to_string() })?;
        *sample.user_header_mut() = header;
        Ok(SliceLoan { sample, publisher: self })
    }

    /// Copy `bytes` into a loan and send it: for producers that already hold the bytes.
    pub fn publish_copy(&self, header: H, bytes: &[u8]) -> Result<usize, ShmSendError> {
        self.loan(header, bytes.len())?.write_from_slice(bytes)?.send()
    }

    /// The full service name.
    pub fn service(&self) -> &str {
        &self.service
    }

    fn notify(&self) -> Result<(), ShmSendError> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| ShmSendError::Notify { service: self.service.clone(), detail: e.to_string() })
    }
}

/// A loaned, not yet written sample: the producer writes its bytes straight into shared
/// memory, then sends.
pub struct SliceLoan<'p, H: ShmHeader> {
    sample: SampleMutUninit<ShmService, [MaybeUninit<u8>], H>,
    publisher: &'p SlicePublisher<H>,
}

impl<'p, H: ShmHeader> SliceLoan<'p, H> {
    /// The header that will travel with the bytes.
    pub fn header(&self) -> &H {
        self.sample.user_header()
    }

    /// The loaned bytes, in shared memory, not yet initialised.
    pub fn payload_mut(&mut self) -> &mut [MaybeUninit<u8>] {
        self.sample.payload_mut()
    }

    /// Fill the loan from `bytes` (exactly its length).
    pub fn write_from_slice(self, bytes: &[u8]) -> Result<WrittenSample<'p, H>, ShmSendError> {
        let len = self.sample.payload().len();
        if bytes.len() != len {
            return Err(ShmSendError::WrongLength { written: bytes.len(), len });
        }
        Ok(WrittenSample { sample: self.sample.write_from_slice(bytes), publisher: self.publisher })
    }

    /// Treat the loan as written.
    ///
    /// # Safety
    /// Every byte of [`SliceLoan::payload_mut`] must have been written.
    pub unsafe fn assume_written(self) -> WrittenSample<'p, H> {
        // SAFETY: the caller wrote every byte.
        WrittenSample { sample: unsafe { self.sample.assume_init() }, publisher: self.publisher }
    }
}

/// A written sample, ready to send (and still editable in place).
pub struct WrittenSample<'p, H: ShmHeader> {
    sample: SampleMut<ShmService, [u8], H>,
    publisher: &'p SlicePublisher<H>,
}

impl<H: ShmHeader> WrittenSample<'_, H> {
    /// The bytes, in shared memory.
    pub fn payload_mut(&mut self) -> &mut [u8] {
        self.sample.payload_mut()
    }

    /// Hand the sample to every subscriber (no copy), then signal the event service.
    /// Returns how many subscribers received it.
    pub fn send(self) -> Result<usize, ShmSendError> {
        let publisher = self.publisher;
        let delivered = self
            .sample
            .send()
            .map_err(|e| ShmSendError::Send { service: publisher.service.clone(), detail: e.to_string() })?;
        publisher.notify()?;
        Ok(delivered)
    }
}

/// A received sample: the header and the bytes, read in place in shared memory. Dropping it
/// returns the memory to the publisher.
pub struct Received<H: ShmHeader> {
    sample: Sample<ShmService, [u8], H>,
}

impl<H: ShmHeader> Received<H> {
    /// The header (checked against the payload on receipt).
    pub fn header(&self) -> &H {
        self.sample.user_header()
    }

    /// The bytes, in the publisher's shared-memory segment.
    pub fn payload(&self) -> &[u8] {
        self.sample.payload()
    }
}

impl<H: ShmHeader> Debug for Received<H> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Received").field("header", self.header()).field("len", &self.payload().len()).finish()
    }
}

/// Receives `H` + bytes samples; waits on the event service, never polls.
pub struct SliceSubscriber<H: ShmHeader> {
    subscriber: Subscriber<ShmService, [u8], H>,
    listener: Listener<ShmService>,
    service: String,
    _node: ShmNode,
}

impl<H: ShmHeader> SliceSubscriber<H> {
    /// Open (or create) the service `name` sized by `cfg`, and a subscriber on it.
    pub fn create(node: &ShmNode, name: &str, cfg: &SliceServiceConfig) -> Result<Self, ShmOpenError> {
        let s = open_services::<H>(node, name, cfg)?;
        let err = port_error(name);
        let subscriber =
            s.data.subscriber_builder().buffer_size(cfg.subscriber_buffer).create().map_err(|e| err(&e))?;
        let listener = s.event.listener_builder().create().map_err(|e| err(&e))?;
        Ok(Self { subscriber, listener, service: s.name, _node: node.clone() })
    }

    /// The full service name.
    pub fn service(&self) -> &str {
        &self.service
    }

    /// The oldest queued sample, if any. A sample whose header does not match its payload is
    /// dropped and reported.
    pub fn try_receive(&self) -> Result<Option<Received<H>>, ShmReceiveError> {
        let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| ShmReceiveError::Receive { service: self.service.clone(), detail: e.to_string() })?
        else {
            return Ok(None);
        };
        sample
            .user_header()
            .check(sample.payload().len())
            .map_err(|error| ShmReceiveError::BadHeader { service: self.service.clone(), error })?;
        Ok(Some(Received { sample }))
    }

    /// Whether a sample is queued (so a consumer that wants only the newest can release the
    /// one it holds and take the next without ever holding two).
    pub fn has_samples(&self) -> Result<bool, ShmReceiveError> {
        self.subscriber
            .has_samples()
            .map_err(|e| ShmReceiveError::Receive { service: self.service.clone(), detail: e.to_string() })
    }

    /// The newest queued sample, releasing the older ones unread; `None` when none is
    /// queued. Holds at most one sample at a time, and returns how many it skipped.
    pub fn try_receive_newest(&self) -> Result<(Option<Received<H>>, u64), ShmReceiveError> {
        let mut skipped = 0;
        loop {
            let sample = match self.try_receive() {
                Ok(s) => s,
                Err(e @ ShmReceiveError::BadHeader { .. }) => {
                    tracing::warn!(error = %e, "dropped a sample whose header does not describe it");
                    if self.has_samples()? {
                        continue;
                    }
                    return Ok((None, skipped));
                }
                Err(e) => return Err(e),
            };
            match sample {
                Some(s) if self.has_samples()? => {
                    drop(s);
                    skipped += 1;
                }
                other => return Ok((other, skipped)),
            }
        }
    }

    /// The next sample, sleeping on the event service for at most `timeout` (the thread
    /// blocks: use [`SliceSubscriber::into_async`] inside tokio).
    pub fn receive_timeout(&self, timeout: Duration) -> Result<Received<H>, ShmReceiveError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(sample) = self.try_receive()? {
                return Ok(sample);
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(self.timeout(timeout));
            }
            self.listener
                .timed_wait(|_| {}, left)
                .map_err(|e| ShmReceiveError::Wait { service: self.service.clone(), detail: e.to_string() })?;
        }
    }

    /// Register the event service's descriptor with tokio (call inside a runtime).
    pub fn into_async(self) -> std::io::Result<AsyncSliceSubscriber<H>> {
        use iceoryx2::prelude::FileDescriptorBased;
        // SAFETY: reading the number only; the listener keeps the descriptor open.
        let raw = unsafe { self.listener.file_descriptor().native_handle() };
        // SAFETY: the descriptor stays open, unchanged, as long as the listener, which the
        // returned value owns and drops after the registration (field order).
        let fd = unsafe { AsyncFd::register_with_interest(ListenerFd(raw), tokio::io::Interest::READABLE) }?;
        Ok(AsyncSliceSubscriber { fd, inner: self })
    }

    fn drain_events(&self) -> Result<u64, ShmReceiveError> {
        self.listener
            .try_wait(|_| {})
            .map_err(|e| ShmReceiveError::Wait { service: self.service.clone(), detail: e.to_string() })
    }

    fn timeout(&self, timeout: Duration) -> ShmReceiveError {
        ShmReceiveError::Timeout { service: self.service.clone(), timeout_ms: timeout.as_millis() }
    }
}

struct ListenerFd(RawFd);

impl AsRawFd for ListenerFd {
    fn as_raw_fd(&self) -> RawFd {
        self.0
    }
}

/// A [`SliceSubscriber`] whose waits are tokio futures (the event descriptor is in tokio's
/// reactor; no thread blocks).
pub struct AsyncSliceSubscriber<H: ShmHeader> {
    // Declared first so it is dropped (deregistered) before the listener closes the descriptor.
    fd: AsyncFd<ListenerFd>,
    inner: SliceSubscriber<H>,
}

impl<H: ShmHeader> AsyncSliceSubscriber<H> {
    /// The next sample, waiting at most `timeout`.
    pub async fn receive(&self, timeout: Duration) -> Result<Received<H>, ShmReceiveError> {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            if let Some(sample) = self.inner.try_receive()? {
                return Ok(sample);
            }
            let mut ready = match tokio::time::timeout_at(deadline, self.fd.readable()).await {
                Err(_) => return Err(self.inner.timeout(timeout)),
                Ok(r) => {
                    r.map_err(|e| ShmReceiveError::Wait { service: self.inner.service.clone(), detail: e.to_string() })?
                }
            };
            // Clear readiness only once the socket is empty, or an event could be lost.
            if self.inner.drain_events()? == 0 {
                ready.clear_ready();
            }
        }
    }

    /// The oldest queued sample, if any.
    pub fn try_receive(&self) -> Result<Option<Received<H>>, ShmReceiveError> {
        self.inner.try_receive()
    }

    /// The full service name.
    pub fn service(&self) -> &str {
        self.inner.service()
    }
}

// The runtime moves publishers and subscribers between tokio workers.
const _: () = {
    const fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<SlicePublisher<glide_messages::shm::ImageHeader>>();
    assert_send_sync::<SliceSubscriber<glide_messages::shm::ImageHeader>>();
};
