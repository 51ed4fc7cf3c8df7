//! A real V4L2 camera (`/dev/video0`, or the device `GLIDE_V4L2_DEVICE` names, in the format
//! `GLIDE_V4L2_FOURCC` names: yuyv, the default, nv12 or mjpeg): opened at 640×480, it
//! streams frames stamped by the driver in this host's CLOCK_MONOTONIC, converted to RGB8.
//!
//! `cargo test -p glide-camera --features v4l2 --test v4l2_device -- --ignored`

#![cfg(feature = "v4l2")]

use std::path::PathBuf;
use std::time::{Duration, Instant};

use glide_camera::clock::monotonic_ns;
use glide_camera::source::{FrameSource, Next, V4l2Source};
use glide_camera::{Fourcc, V4l2Config};

/// Liveness bound (a camera's first frame can take a second or two), not a speed claim.
const DEADLINE: Duration = Duration::from_secs(20);

#[test]
#[ignore = "needs /dev/video0"]
fn a_real_camera_streams_frames_stamped_at_exposure() {
    let device = std::env::var_os("GLIDE_V4L2_DEVICE").map(PathBuf::from).unwrap_or_else(|| "/dev/video0".into());
    let fourcc = match std::env::var("GLIDE_V4L2_FOURCC").as_deref() {
        Ok("nv12") => Fourcc::Nv12,
        Ok("mjpeg") => Fourcc::Mjpeg,
        _ => Fourcc::Yuyv,
    };
    let cfg = V4l2Config { device, width: 640, height: 480, fourcc, fps: 30 };
    let mut source = V4l2Source::open(&cfg, 1920 * 1080 * 3).unwrap_or_else(|e| panic!("{e}"));
    println!("{}", source.describe());
    let mut rgb = vec![0u8; 640 * 480 * 3];
    let mut stamps = Vec::new();
    let end = Instant::now() + DEADLINE;
    while stamps.len() < 10 {
        assert!(Instant::now() < end, "{} frames within {DEADLINE:?}", stamps.len());
        let Next::Frame(info) = source.next_frame(Duration::from_millis(500)).unwrap() else { continue };
        let now = monotonic_ns();
        assert_eq!((info.width, info.height), (640, 480));
        assert!(info.capture_time_ns <= now, "stamped in the future: {info:?} at {now}");
        assert!(now - info.capture_time_ns < 1_000_000_000, "stamped more than 1 s ago: {info:?} at {now}");
        source.write_frame(&mut rgb, 640 * 3).unwrap();
        stamps.push(info.capture_time_ns);
    }
    assert!(stamps.windows(2).all(|w| w[0] < w[1]), "{stamps:?}");
}
