//! The detector process: the model loaded into ONNX Runtime, frames read in place from the
//! camera's shared-memory service, one reply per request.
//!
//! Inference runs on this process's main thread (the child of `glide __isolated-child`),
//! never on an async runtime's worker; a crash inside ONNX Runtime ends only this process.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_runtime::isolation::IsolatedActor;
use glide_runtime::shm::{ImageSubscriber, ShmConfig, ShmNode, ShmReceiveError};

use crate::classes::Label;
use crate::config::DetectionConfig;
use crate::detector::Detector;
use crate::preprocess::FrameRef;
use crate::protocol::{self, FrameDetections, ModelSummary, Reply, Request, StageTimes};

/// The child process's name in the tree (`uav-*/detection`).
pub const CHILD_NAME: &str = "detection";

/// The detector as its child process hosts it.
pub struct DetectorHost {
    cfg: DetectionConfig,
    classes: BTreeMap<String, Label>,
    shm: ShmConfig,
    camera: Option<(ShmNode, ImageSubscriber)>,
    detector: Option<Detector>,
    last_frame: Option<u64>,
    crash_file: Option<std::path::PathBuf>,
}

impl std::fmt::Debug for DetectorHost {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DetectorHost").field("model", &self.cfg.model).field("warm", &self.detector.is_some()).finish()
    }
}

impl DetectorHost {
    /// A host for `cfg` (paths resolved), mapping classes by `classes`, reading the camera
    /// service of `shm`. Nothing is loaded until the first [`Request::Warm`].
    pub fn new(cfg: DetectionConfig, classes: BTreeMap<String, Label>, shm: ShmConfig) -> Self {
        let crash_file = std::env::var_os(protocol::TEST_CRASH_ENV).map(Into::into);
        Self { cfg, classes, shm, camera: None, detector: None, last_frame: None, crash_file }
    }

    fn warm(&mut self) -> Result<Reply, String> {
        let started = Instant::now();
        let mut detector = Detector::load(&self.cfg, &self.classes).map_err(|e| e.to_string())?;
        detector.warm_up(self.cfg.warmup_runs).map_err(|e| format!("warming {}: {e}", self.cfg.model.display()))?;
        let m = detector.model();
        let summary = ModelSummary {
            model: m.path.display().to_string(),
            sha256: m.sha256.clone(),
            input_size: m.input_size,
            classes: m.names.clone(),
            provider: detector.provider(),
            runtime: crate::engine::runtime_version(),
            warmup_ms: started.elapsed().as_secs_f64() * 1e3,
        };
        self.detector = Some(detector);
        Ok(Reply::Warm(summary))
    }

    fn camera(&mut self) -> Result<&ImageSubscriber, String> {
        if self.camera.is_none() {
            let node = ShmNode::open(&format!("glide-detection-{}", std::process::id()), Duration::from_millis(500))
                .map_err(|e| e.to_string())?;
            let sub = ImageSubscriber::camera(&node, &self.shm).map_err(|e| e.to_string())?;
            self.camera = Some((node, sub));
        }
        Ok(&self.camera.as_ref().expect("opened above").1)
    }

    fn next(&mut self, wait: Duration) -> Result<Reply, String> {
        if self.detector.is_none() {
            return Err("detection before the model was loaded".into());
        }
        // The newest frame: release what is queued before it, holding one sample at a time.
        let camera = self.camera()?;
        let (newest, _) = camera.try_receive_newest().map_err(|e| e.to_string())?;
        let sample = match newest {
            Some(s) => s,
            None => match camera.receive_timeout(wait) {
                Ok(s) => s,
                Err(ShmReceiveError::Timeout { .. }) => return Ok(Reply::NoFrame),
                Err(e) => return Err(e.to_string()),
            },
        };
        let h: ImageHeader = *sample.header();
        let format = PixelFormat::from_code(h.pixel_format).ok_or("unknown pixel format")?;
        let frame = FrameRef { width: h.width, height: h.height, stride: h.stride, format, bytes: sample.payload() };
        let detector = self.detector.as_mut().expect("checked above");
        let t0 = Instant::now();
        detector.preprocess(&frame).map_err(|e| format!("frame {}: {e}", h.frame_id))?;
        drop(sample);
        if self.crash_file.as_ref().is_some_and(|f| std::fs::remove_file(f).is_ok()) {
            crash();
        }
        let t1 = Instant::now();
        detector.infer().map_err(|e| e.to_string())?;
        let t2 = Instant::now();
        let mut detections = Vec::new();
        detector.postprocess_labelled(&mut detections).map_err(|e| e.to_string())?;
        let t3 = Instant::now();
        let us = |a: Instant, b: Instant| (b - a).as_micros().min(u128::from(u32::MAX)) as u32;
        let skipped = self.last_frame.map_or(0, |last| h.frame_id.saturating_sub(last + 1));
        self.last_frame = Some(h.frame_id);
        Ok(Reply::Frame(FrameDetections {
            frame_id: h.frame_id,
            capture_time_ns: h.capture_time_ns,
            frame_size: (h.width, h.height),
            model_id: detector.model().hash_id(),
            skipped,
            times: StageTimes { preprocess_us: us(t0, t1), inference_us: us(t1, t2), postprocess_us: us(t2, t3) },
            candidates: detector.candidates() as u32,
            detections,
        }))
    }
}

impl IsolatedActor for DetectorHost {
    fn handle(&mut self, request: &[u8]) -> Result<Vec<u8>, String> {
        let reply = match protocol::decode::<Request>(request)? {
            Request::Warm => self.warm()?,
            Request::Next { wait_ms } => self.next(Duration::from_millis(u64::from(wait_ms)))?,
        };
        Ok(protocol::encode(&reply))
    }
}

/// Die as a segfault in native code would (the test hook, [`protocol::TEST_CRASH_ENV`]).
fn crash() -> ! {
    // SAFETY: restoring a signal's default disposition and raising it are always sound;
    // SIGSEGV's default action ends the process. (The Rust runtime's own SIGSEGV handler,
    // for stack overflows, would otherwise swallow a raised signal.)
    unsafe {
        libc::signal(libc::SIGSEGV, libc::SIG_DFL);
        libc::raise(libc::SIGSEGV);
    }
    std::process::abort()
}
