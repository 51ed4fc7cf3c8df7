//! The live front of a [`Recorder`]: producers push from the data path without blocking and
//! one thread writes.
//!
//! Two lanes. Core inputs wait in a bounded queue and are never dropped while it has room;
//! one past its bound is lost, which marks the current file not replayable and raises
//! [`Alarm::CoreInputsLost`]. Views wait in a smaller queue and are dropped first (counted)
//! when it is full. The writer takes core inputs before views and closes a chunk that has
//! been open a chunk interval even when nothing arrives. The writer runs at a lower
//! scheduling priority than the vehicle's threads ([`crate::yield_to_the_vehicle`]).

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::channel::{ChannelId, ChannelKind};
use crate::error::RecordError;
use crate::recorder::{Alarm, Recorder, RecorderStats};

/// What [`RecorderQueue::push`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pushed {
    /// Queued for the writer.
    Queued,
    /// A view dropped: its queue was full.
    ViewDropped,
    /// A core input lost: its queue was full (the file is marked not replayable).
    CoreInputLost,
    /// The writer has stopped.
    Closed,
}

struct Item {
    log_time_ns: u64,
    channel: ChannelId,
    data: Vec<u8>,
}

#[derive(Default)]
struct Lanes {
    core: VecDeque<Item>,
    views: VecDeque<Item>,
    core_lost: u64,
    lost_at_ns: u64,
    views_dropped: u64,
    closed: bool,
}

struct Shared {
    lanes: Mutex<Lanes>,
    ready: Condvar,
    kinds: Vec<ChannelKind>,
    core_cap: usize,
    view_cap: usize,
    health: Mutex<(Vec<Alarm>, RecorderStats)>,
}

impl Shared {
    fn lanes(&self) -> MutexGuard<'_, Lanes> {
        self.lanes.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The producers' handle (cheap to clone; every tap of a vehicle shares one).
#[derive(Clone)]
pub struct RecorderQueue {
    shared: Arc<Shared>,
}

impl std::fmt::Debug for RecorderQueue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecorderQueue").finish_non_exhaustive()
    }
}

/// The writer thread; [`RecorderThread::close`] drains the queues and finishes the file.
#[derive(Debug)]
pub struct RecorderThread {
    queue: RecorderQueue,
    handle: JoinHandle<Result<Option<PathBuf>, RecordError>>,
}

impl RecorderQueue {
    /// Start the writer thread over `recorder` (its channels all registered); `clock` gives
    /// the current log time (UTC nanoseconds) for closing idle chunks.
    pub fn spawn(
        recorder: Recorder,
        clock: impl Fn() -> u64 + Send + 'static,
    ) -> Result<(RecorderQueue, RecorderThread), RecordError> {
        let kinds = (0..).map_while(|i| recorder.spec(ChannelId(i)).map(|s| s.kind)).collect();
        let cfg = recorder.config();
        let shared = Arc::new(Shared {
            lanes: Mutex::new(Lanes::default()),
            ready: Condvar::new(),
            kinds,
            core_cap: cfg.core_queue.max(1),
            view_cap: cfg.view_queue.max(1),
            health: Mutex::new((Vec::new(), RecorderStats::default())),
        });
        let queue = RecorderQueue { shared: shared.clone() };
        let handle = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || {
                crate::yield_to_the_vehicle();
                write_loop(recorder, &shared, clock)
            })
            .map_err(|source| RecordError::Io { path: PathBuf::from("<recorder thread>"), source })?;
        Ok((queue.clone(), RecorderThread { queue, handle }))
    }

    /// Queue `data` for `channel` at `log_time_ns`; never blocks on the disk.
    pub fn push(&self, log_time_ns: u64, channel: ChannelId, data: Vec<u8>) -> Pushed {
        let Some(&kind) = self.shared.kinds.get(channel.0) else { return Pushed::Closed };
        let mut lanes = self.shared.lanes();
        if lanes.closed {
            return Pushed::Closed;
        }
        let pushed = match kind {
            ChannelKind::CoreInput if lanes.core.len() >= self.shared.core_cap => {
                if lanes.core_lost == 0 {
                    lanes.lost_at_ns = log_time_ns;
                }
                lanes.core_lost += 1;
                Pushed::CoreInputLost
            }
            ChannelKind::View if lanes.views.len() >= self.shared.view_cap => {
                lanes.views_dropped += 1;
                Pushed::ViewDropped
            }
            ChannelKind::CoreInput => {
                lanes.core.push_back(Item { log_time_ns, channel, data });
                Pushed::Queued
            }
            ChannelKind::View => {
                lanes.views.push_back(Item { log_time_ns, channel, data });
                Pushed::Queued
            }
        };
        drop(lanes);
        self.shared.ready.notify_one();
        pushed
    }

    /// The recorder's alarms and counters as of its last write.
    pub fn health(&self) -> (Vec<Alarm>, RecorderStats) {
        self.shared.health.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }
}

impl RecorderThread {
    /// Stop accepting, write what is queued, finish the file; its path, if one was open.
    pub fn close(self) -> Result<Option<PathBuf>, RecordError> {
        self.queue.shared.lanes().closed = true;
        self.queue.shared.ready.notify_one();
        self.handle.join().unwrap_or(Err(RecordError::Closed))
    }
}

fn write_loop(
    mut recorder: Recorder,
    shared: &Shared,
    clock: impl Fn() -> u64,
) -> Result<Option<PathBuf>, RecordError> {
    let wait = Duration::from_secs_f64((recorder.config().chunk_interval_s / 4.0).clamp(0.01, 0.25));
    loop {
        let (core, views, lost, lost_at, dropped, closed) = {
            let mut lanes = shared.lanes();
            if lanes.core.is_empty() && lanes.views.is_empty() && !lanes.closed {
                lanes = shared.ready.wait_timeout(lanes, wait).unwrap_or_else(|p| p.into_inner()).0;
            }
            let lost = std::mem::take(&mut lanes.core_lost);
            let dropped = std::mem::take(&mut lanes.views_dropped);
            let core = std::mem::take(&mut lanes.core);
            let views = std::mem::take(&mut lanes.views);
            (core, views, lost, lanes.lost_at_ns, dropped, lanes.closed)
        };
        // Errors are kept as the recorder's alarm; the writer goes on with the next message.
        for item in core.into_iter().chain(views) {
            let _ = recorder.write(item.log_time_ns, item.channel, &item.data);
        }
        if lost > 0 {
            let _ = recorder.core_inputs_lost(lost_at, lost);
        }
        recorder.views_dropped(dropped);
        let _ = recorder.tick(clock());
        *shared.health.lock().unwrap_or_else(|p| p.into_inner()) = (recorder.alarms(), recorder.stats().clone());
        let drained = {
            let lanes = shared.lanes();
            lanes.core.is_empty() && lanes.views.is_empty()
        };
        if closed && drained {
            return recorder.finish();
        }
    }
}
