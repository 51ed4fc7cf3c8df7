//! A V4L2 camera as a [`FrameSource`]: the device opened and its format negotiated through
//! linuxvideo, frames streamed from memory-mapped driver buffers ([`stream`]) and converted
//! once into the destination, stamped with the driver's capture time.
//!
//! Single-planar capture devices (`V4L2_CAP_VIDEO_CAPTURE` with streaming I/O: UVC webcams,
//! most USB cameras), in YUYV, NV12 or MJPEG.

mod stream;

use std::time::Duration;

use linuxvideo::format::{PixFormat, PixelFormat};
use linuxvideo::{BufType, CapabilityFlags, Device, Fract};

use crate::clock::monotonic_ns;
use crate::convert::{Converter, RawFrame};
use crate::negotiate::{check_negotiated, check_offered, fps_of_interval, CaptureLayout, DriverFormat};
use crate::source::{FrameInfo, FrameSource, Next, SourceError};
use crate::V4l2Config;

use stream::{Stream, FLAG_ERROR};

/// Driver buffers asked for: one being converted, the others filling.
const BUFFERS: u32 = 4;

/// A streaming V4L2 camera.
pub struct V4l2Source {
    stream: Stream,
    layout: CaptureLayout,
    converter: Converter,
    described: String,
    last_sequence: Option<u32>,
    /// Frames lost since the last announced one (driver drops, corrupted buffers).
    lost: u64,
    /// Whether the driver's non-monotonic timestamps were already reported.
    warned_clock: bool,
}

impl std::fmt::Debug for V4l2Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("V4l2Source").field("described", &self.described).field("layout", &self.layout).finish()
    }
}

impl V4l2Source {
    /// Open `cfg.device`, check it offers and takes the asked format, set its frame rate
    /// and start streaming. A frame larger than `max_frame_bytes` as RGB8 is refused here.
    pub fn open(cfg: &V4l2Config, max_frame_bytes: usize) -> Result<Self, SourceError> {
        let name = cfg.device.display().to_string();
        let unavailable =
            |what: &str, e: &dyn std::fmt::Display| SourceError::Unavailable(format!("{name}: {what}: {e}"));
        let rgb_bytes = u64::from(cfg.width) * u64::from(cfg.height) * 3;
        if rgb_bytes > max_frame_bytes as u64 {
            return Err(SourceError::Unavailable(format!(
                "{name}: a {}×{} frame takes {rgb_bytes} bytes as RGB8, more than the camera service's \
                 max_payload_bytes ({max_frame_bytes})",
                cfg.width, cfg.height
            )));
        }
        let device = Device::open(&cfg.device).map_err(|e| unavailable("cannot open", &e))?;
        let caps = device.capabilities().map_err(|e| unavailable("VIDIOC_QUERYCAP", &e))?;
        let flags = caps.device_capabilities();
        if !flags.contains(CapabilityFlags::VIDEO_CAPTURE | CapabilityFlags::STREAMING) {
            return Err(SourceError::Unavailable(format!(
                "{name} ({}) is not a streaming single-planar capture device (capabilities {flags:?}); \
                 a camera often has a second node for metadata",
                caps.card()
            )));
        }
        let offered: Vec<u32> = device
            .formats(BufType::VIDEO_CAPTURE)
            .filter_map(Result::ok)
            .map(|d| u32::from_le_bytes(d.pixel_format().as_fourcc()))
            .collect();
        check_offered(cfg.fourcc, &offered).map_err(|e| unavailable("format", &e))?;
        let card = caps.card().to_owned();
        let asked = PixFormat::new(cfg.width, cfg.height, PixelFormat::from_fourcc(cfg.fourcc.chars()));
        let capture = device.video_capture(asked).map_err(|e| unavailable("VIDIOC_S_FMT", &e))?;
        let f = capture.format();
        let got = DriverFormat {
            width: f.width(),
            height: f.height(),
            code: u32::from_le_bytes(f.pixel_format().as_fourcc()),
            bytes_per_line: f.bytes_per_line(),
            size_image: f.size_image(),
        };
        let layout = check_negotiated(cfg, got).map_err(|e| unavailable("format", &e))?;
        let fps = match capture.set_frame_interval(Fract::new(1, cfg.fps.max(1))) {
            Ok(actual) => fps_of_interval(actual.numerator(), actual.denominator()),
            Err(e) => {
                tracing::warn!(device = %name, error = %e, "the camera keeps its own frame rate");
                None
            }
        };
        if let Some(fps) = fps.filter(|fps| (fps - f64::from(cfg.fps)).abs() > 0.01 * f64::from(cfg.fps)) {
            tracing::warn!(device = %name, asked = cfg.fps, fps, "the camera runs at another frame rate");
        }
        let stream = Stream::start(capture, BUFFERS).map_err(|e| unavailable("streaming", &e))?;
        let rate = fps.map_or_else(|| "its own rate".to_owned(), |f| format!("{f} fps"));
        let described = format!("v4l2 {name} ({card}) {}×{} {} at {rate}", layout.width, layout.height, layout.fourcc);
        Ok(Self {
            stream,
            layout,
            converter: Converter::new(),
            described,
            last_sequence: None,
            lost: 0,
            warned_clock: false,
        })
    }
}

impl FrameSource for V4l2Source {
    fn describe(&self) -> String {
        self.described.clone()
    }

    fn next_frame(&mut self, wait: Duration) -> Result<Next, SourceError> {
        let lost_device = |e: std::io::Error| SourceError::Unavailable(format!("{}: capture: {e}", self.described));
        let Some(filled) = self.stream.dequeue(wait).map_err(lost_device)? else {
            return Ok(Next::Idle);
        };
        if let Some(last) = self.last_sequence {
            self.lost += u64::from(filled.sequence.saturating_sub(last).saturating_sub(1));
        }
        self.last_sequence = Some(filled.sequence);
        if filled.flags & FLAG_ERROR != 0 {
            self.lost += 1;
            self.stream.requeue().map_err(lost_device)?;
            return Ok(Next::Idle);
        }
        let capture_time_ns = filled.timestamp_ns.unwrap_or_else(|| {
            if !self.warned_clock {
                tracing::warn!(source = %self.described, "the driver's timestamps are not CLOCK_MONOTONIC: frames are stamped when dequeued");
                self.warned_clock = true;
            }
            monotonic_ns()
        });
        Ok(Next::Frame(FrameInfo {
            width: self.layout.width,
            height: self.layout.height,
            capture_time_ns,
            skipped: std::mem::take(&mut self.lost),
        }))
    }

    fn write_frame(&mut self, dst: &mut [u8], stride: usize) -> Result<(), SourceError> {
        let l = self.layout;
        let converted = match self.stream.data() {
            Some(data) => self
                .converter
                .convert(l.fourcc, RawFrame { data, width: l.width, height: l.height, stride: l.stride }, dst, stride)
                .map_err(|e| SourceError::Frame(e.to_string())),
            None => Err(SourceError::Frame("no frame dequeued".into())),
        };
        self.stream.requeue().map_err(|e| SourceError::Unavailable(format!("{}: capture: {e}", self.described)))?;
        converted
    }
}
