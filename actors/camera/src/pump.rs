//! The camera's thread: opens the source and the camera service's publisher, then moves
//! frames from one to the other until told to stop — each converted once, straight into a
//! shared-memory loan, stamped with its capture time and the next frame id.

use std::mem::MaybeUninit;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_runtime::shm::{ImagePublisher, ShmConfig, ShmNode};

use crate::actor::CameraCounters;
use crate::source::{self, FrameInfo, FrameSource, Next, SourceError};
use crate::CameraSourceConfig;

/// How long one wait for a frame may block before the thread looks at its stop flag.
const WAIT: Duration = Duration::from_millis(100);

/// What the thread tells its owner.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum PumpEvent {
    /// The source and the service are open; frames flow.
    Opened {
        /// The source, described.
        source: String,
        /// The camera service's name.
        service: String,
    },
    /// The source or the service cannot be opened, or the source was lost: nothing flows.
    Unavailable(String),
    /// The source has no more frames.
    Finished,
    /// The thread panicked (a bug): its owner fails, so the supervisor restarts it.
    Panicked(String),
}

/// Everything the thread needs.
pub(crate) struct PumpArgs {
    pub(crate) source: CameraSourceConfig,
    pub(crate) shm: ShmConfig,
    pub(crate) node_name: String,
    pub(crate) counters: CameraCounters,
}

/// A running camera thread; stopped (and joined) when dropped.
pub(crate) struct Pump {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Pump {
    /// Start the thread; `report` is called from it with each [`PumpEvent`].
    pub(crate) fn start(args: PumpArgs, report: impl Fn(PumpEvent) + Send + 'static) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::Builder::new().name("glide-camera".into()).spawn(move || {
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| run(&args, &flag, &report)));
            match outcome {
                Ok(Some(event)) => report(event),
                Ok(None) => {}
                Err(panic) => {
                    let why = panic
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| panic.downcast_ref::<String>().cloned())
                        .unwrap_or_else(|| "a panic".into());
                    report(PumpEvent::Panicked(why));
                }
            }
        })?;
        Ok(Self { stop, thread: Some(thread) })
    }

    /// Stop the thread and wait for it without blocking a tokio worker.
    pub(crate) async fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.thread().unpark();
            let _ = tokio::task::spawn_blocking(move || t.join()).await;
        }
    }
}

impl Drop for Pump {
    fn drop(&mut self) {
        // The async stop is the normal path; this one is for an owner that failed. The
        // thread looks at its flag at least every `WAIT`, so the join is short.
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.thread().unpark();
            let _ = t.join();
        }
    }
}

/// The thread's body; returns its last event (`None` when it was told to stop).
fn run(args: &PumpArgs, stop: &AtomicBool, report: &dyn Fn(PumpEvent)) -> Option<PumpEvent> {
    let mut source = match source::open(&args.source, args.shm.camera.max_payload_bytes) {
        Ok(s) => s,
        Err(e) => return Some(PumpEvent::Unavailable(e.to_string())),
    };
    let cleanup = Duration::from_millis(args.shm.cleanup_timeout_ms);
    let publisher = match ShmNode::open(&args.node_name, cleanup)
        .map_err(|e| e.to_string())
        .and_then(|node| ImagePublisher::camera(&node, &args.shm).map_err(|e| e.to_string()))
    {
        Ok(p) => p,
        Err(e) => return Some(PumpEvent::Unavailable(format!("camera service: {e}"))),
    };
    report(PumpEvent::Opened { source: source.describe(), service: publisher.service().to_owned() });
    let c = &args.counters;
    let mut last_error: Option<String> = None;
    while !stop.load(Ordering::Relaxed) {
        let result = match source.next_frame(WAIT) {
            Ok(Next::Idle) => continue,
            Ok(Next::End) => return Some(PumpEvent::Finished),
            Ok(Next::Frame(info)) => {
                c.skipped.fetch_add(info.skipped, Ordering::Relaxed);
                let frame_id = c.frames.load(Ordering::Relaxed) + 1;
                match publish(&publisher, source.as_mut(), info, frame_id) {
                    Ok(()) => {
                        c.frames.store(frame_id, Ordering::Relaxed);
                        Ok(())
                    }
                    Err(SourceError::Unavailable(why)) => return Some(PumpEvent::Unavailable(why)),
                    Err(SourceError::Frame(why)) => Err(why),
                }
            }
            Err(SourceError::Unavailable(why)) => return Some(PumpEvent::Unavailable(why)),
            Err(SourceError::Frame(why)) => Err(why),
        };
        if let Err(why) = result {
            c.errors.fetch_add(1, Ordering::Relaxed);
            // Said once while it repeats (a broken file in a looping replay).
            if last_error.as_deref() != Some(why.as_str()) {
                tracing::warn!(error = %why, "camera frame not published");
                last_error = Some(why);
            }
        }
    }
    None
}

/// Loan the frame's bytes, have the source write them, stamp and send. A frame that cannot
/// be loaned, written or sent is a [`SourceError::Frame`]; the source may report itself lost.
fn publish(
    publisher: &ImagePublisher,
    source: &mut dyn FrameSource,
    info: FrameInfo,
    frame_id: u64,
) -> Result<(), SourceError> {
    let header = header(info, frame_id).map_err(SourceError::Frame)?;
    let stride = header.stride as usize;
    let frame_error = |e: glide_runtime::shm::ShmSendError| SourceError::Frame(e.to_string());
    let mut loan = publisher.loan(header, header.payload_len()).map_err(frame_error)?;
    // The loan is uninitialised memory; Rust hands it out as bytes only once written, so
    // it is zeroed first (one pass of memset, a fraction of the conversion's time).
    loan.payload_mut().fill(MaybeUninit::new(0));
    // SAFETY: every byte of the payload was written just above.
    let mut written = unsafe { loan.assume_written() };
    source.write_frame(written.payload_mut(), stride)?;
    written.send().map(|_| ()).map_err(frame_error)
}

/// The header of an RGB8 frame with packed rows.
fn header(info: FrameInfo, frame_id: u64) -> Result<ImageHeader, String> {
    let stride = info
        .width
        .checked_mul(PixelFormat::Rgb8.bytes_per_pixel())
        .ok_or_else(|| format!("a frame {} pixels wide is too wide", info.width))?;
    Ok(ImageHeader {
        frame_id,
        capture_time_ns: info.capture_time_ns,
        width: info.width,
        height: info.height,
        stride,
        pixel_format: PixelFormat::Rgb8 as u32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_describe_packed_rgb8() {
        let info = FrameInfo { width: 640, height: 480, capture_time_ns: 42, skipped: 0 };
        let h = header(info, 7).unwrap();
        assert_eq!((h.frame_id, h.capture_time_ns, h.stride, h.payload_len()), (7, 42, 1920, 921_600));
        assert_eq!(h.validate(921_600), Ok(PixelFormat::Rgb8));
        assert!(header(FrameInfo { width: u32::MAX, ..info }, 1).is_err());
    }
}
