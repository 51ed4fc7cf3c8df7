//! `glide sim --mcap FILE`: the lock-step mission's flight recording.
//!
//! Core inputs (postcard, replayed by `glide replay`): the flow's setup once, then every
//! delivery each node handled with its outputs, one channel per node, every output the
//! sources injected, and every keyframe interval (10 s of simulated time by default) the
//! state of every node, between two deliveries. Views (Foxglove JSON): the UGV's pose,
//! transform and GNSS fix, the plan, the planning window at 1 Hz, the victims, and logs
//! ([`crate::recording::ugv`]). Log times are simulated time from
//! [`SIM_EPOCH_UTC_NS`] (2025-01-01T00:00:00Z).

use std::path::Path;
use std::sync::{Arc, Mutex};

use glide_recorder::metadata::CLOCK;
use glide_recorder::{FileMetadata, RecordError, Recorder, RecorderConfig};
use glide_roles::ugv::{Delivery, UgvFlow, UgvNode, UgvOutput};
use glide_sim::record::{FlowSetup, FlowTap, Keyframe};

use crate::recording::ugv::{self, UgvRecording};
use crate::recording::views::Datum;
use crate::recording::writer::{LogClock, Writer, SIM_EPOCH_UTC_NS};

/// The flight recording of one lock-step mission (cheap to clone: the tap and the caller
/// share it).
#[derive(Clone)]
pub(crate) struct McapTap {
    rec: Arc<Mutex<UgvRecording<Recorder>>>,
    /// The keyframe interval, microseconds of simulated time (`None`: no keyframes).
    keyframe_every_us: Option<u64>,
}

impl McapTap {
    /// A recording at `path` of a mission built from `setup`, whose vehicle file reads
    /// `config_text`, around `datum`, with a keyframe every `keyframe_every_us` of simulated
    /// time (`None`: none).
    pub(crate) fn create(
        path: &Path,
        setup: &FlowSetup,
        config_text: &str,
        datum: Datum,
        keyframe_every_us: Option<u64>,
    ) -> Result<Self, RecordError> {
        let metadata = FileMetadata::new()
            .vehicle("ugv", "ugv", config_text)
            .datum(datum.0, datum.1, datum.2)
            .record(CLOCK, [("clock", "simulated".to_owned()), ("epoch_utc_ns", SIM_EPOCH_UTC_NS.to_string())]);
        let cfg = RecorderConfig { sync_chunks: false, ..RecorderConfig::default() };
        let mut rec = Recorder::single_file(path, cfg, metadata)?;
        let channels = ugv::register(&mut rec, datum);
        let mut recording = UgvRecording::new(Writer::new(rec, LogClock::simulated()), channels);
        recording.setup(0, setup);
        if let Some(e) = recording.w.take_error() {
            return Err(RecordError::Io { path: path.to_owned(), source: std::io::Error::other(e) });
        }
        Ok(Self { rec: Arc::new(Mutex::new(recording)), keyframe_every_us })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, UgvRecording<Recorder>> {
        self.rec.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Finish the file; the first error the recording met, if any.
    pub(crate) fn finish(&self) -> Result<(), String> {
        let mut r = self.lock();
        if let Some(e) = r.w.take_error() {
            return Err(e);
        }
        r.w.out.finish().map(|_| ()).map_err(|e| e.to_string())
    }

    /// Messages and message bytes written so far.
    pub(crate) fn written(&self) -> (u64, u64) {
        let r = self.lock();
        (r.w.out.stats().messages, r.w.out.stats().message_bytes)
    }
}

impl FlowTap for McapTap {
    fn step(&mut self, now_us: u64, node: UgvNode, input: &Delivery, outputs: &[UgvOutput]) {
        self.lock().step(now_us, node, input, outputs);
    }

    fn source(&mut self, now_us: u64, out: &UgvOutput) {
        self.lock().source(now_us, out);
    }

    fn keyframe_every_us(&self) -> Option<u64> {
        self.keyframe_every_us
    }

    fn keyframe(&mut self, now_us: u64, flow: &UgvFlow) {
        let keyframe = Keyframe { t_us: now_us, flow: flow.snapshot() };
        self.lock().keyframe(&keyframe);
    }
}
