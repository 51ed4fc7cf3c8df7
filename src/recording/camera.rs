//! A UAV's camera view: the recorder's own subscriber on the vehicle's camera service (one of
//! its `shm.camera.max_subscribers`, beside the detector's), taking the newest frame at
//! `[recorder] camera_hz` and recording it downsampled to `camera_width_px` as a JPEG on its
//! own thread, at a lower scheduling priority, never on the detection path. The detections
//! are drawn over it ([`LiveRecording::detections`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use glide_runtime::shm::{ImageSubscriber, ShmConfig, ShmNode};

use super::live::LiveRecording;

/// How long the thread waits before trying the camera service again.
const RETRY: Duration = Duration::from_secs(1);

/// The camera view's thread; stops (and is joined) when dropped.
pub(crate) struct CameraView {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl CameraView {
    /// Record `shm`'s camera service into `rec` at `hz`, as iceoryx2 node `node_name`.
    pub(crate) fn start(rec: Arc<LiveRecording>, shm: ShmConfig, node_name: String, hz: f64) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let period = Duration::from_secs_f64(1.0 / hz.max(1e-3));
        let thread = std::thread::Builder::new()
            .name("recorder-camera".into())
            .spawn(move || run(&rec, &shm, &node_name, period, &flag))?;
        Ok(Self { stop, thread: Some(thread) })
    }

    /// Whether the thread has ended (it ends only when stopped, or by a panic).
    pub(crate) fn ended(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }
}

impl Drop for CameraView {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn run(rec: &LiveRecording, shm: &ShmConfig, node_name: &str, period: Duration, stop: &AtomicBool) {
    glide_recorder::yield_to_the_vehicle();
    let mut camera: Option<(ShmNode, ImageSubscriber)> = None;
    let mut told = false;
    while !stop.load(Ordering::Relaxed) {
        if camera.is_none() {
            let opened = ShmNode::open(node_name, Duration::from_millis(500))
                .map_err(|e| e.to_string())
                .and_then(|node| ImageSubscriber::camera(&node, shm).map(|s| (node, s)).map_err(|e| e.to_string()));
            match opened {
                Ok(c) => camera = Some(c),
                Err(e) => {
                    if !told {
                        tracing::warn!(error = %e, "the recorder cannot open the camera service yet; trying every second");
                        told = true;
                    }
                    std::thread::sleep(RETRY);
                    continue;
                }
            }
        }
        let Some((_, sub)) = &camera else { continue };
        match sub.try_receive_newest() {
            Ok((Some(frame), _)) => rec.camera(frame.header(), frame.payload()),
            Ok((None, _)) => {}
            Err(e) => {
                tracing::warn!(error = %e, "the recorder's camera subscriber failed; reopening it");
                camera = None;
            }
        }
        std::thread::sleep(period);
    }
}
