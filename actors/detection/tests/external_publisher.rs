//! The external-publisher path (docs/camera-service.md): the example publisher
//! `scripts/examples/publish_camera.py`, a Python process using iceoryx2's bindings as a
//! vendor SDK would, feeds the camera service; the frames arrive with sane headers stamped in
//! this host's CLOCK_MONOTONIC, and the detector finds exactly the rectangles the script was
//! told to draw.
//!
//! Needs the `iceoryx2` Python package (0.10, scripts/requirements.txt) and numpy: run
//! scripts/setup, or point `GLIDE_PYTHON` at an interpreter that has them.

#![cfg(feature = "shell")]

mod common;

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use glide_detection::{victim_classes, Detector, FrameRef};
use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_runtime::shm::{ImageSubscriber, ShmConfig, ShmNode, ShmReceiveError};

use common::{config, root, Target, BACKGROUND, COLOURS};

/// Liveness bound (Python start-up on a loaded machine), not a speed claim.
const DEADLINE: Duration = Duration::from_secs(60);

/// The same host clock on both sides: a frame's capture time is at most this old on receipt.
const CLOCK_SLACK: Duration = Duration::from_secs(5);

/// Frames to check the headers of.
const FRAMES: usize = 5;

const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;

/// What the script is told to draw: every class, one target at the frame's right edge.
const TARGETS: [Target; 4] = [
    Target { class: 0, bbox: [40, 50, 140, 130] },
    Target { class: 1, bbox: [250, 180, 330, 290] },
    Target { class: 2, bbox: [420, 330, 540, 420] },
    Target { class: 0, bbox: [600, 20, 640, 80] },
];

/// The project's Python: `GLIDE_PYTHON`, else `.venv/bin/python`, able to import what the
/// example needs.
fn python() -> PathBuf {
    let python = std::env::var_os("GLIDE_PYTHON")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"));
    let probe = Command::new(&python).args(["-c", "import iceoryx2, numpy"]).output();
    match probe {
        Ok(out) if out.status.success() => python,
        _ => panic!(
            "{} cannot import iceoryx2 and numpy: run scripts/setup (or set GLIDE_PYTHON to a Python with \
             iceoryx2==0.10.0 and numpy)",
            python.display()
        ),
    }
}

/// Nanoseconds of this host's CLOCK_MONOTONIC.
fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_MONOTONIC)");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// The publisher process; stopped (SIGTERM, then SIGKILL) when dropped, panic or not.
struct Publisher(Child);

impl Publisher {
    /// Panic if the script has already exited: it failed before (or while) publishing.
    fn assert_running(&mut self) {
        if let Some(status) = self.0.try_wait().expect("polling the publisher") {
            panic!("the example publisher exited early ({status}); its stderr is above");
        }
    }

    /// Ask the script to stop as Ctrl-C would (iceoryx2 handles SIGTERM like SIGINT) and
    /// wait for it; `None` if it had to be killed.
    fn stop(&mut self) -> Option<std::process::ExitStatus> {
        if let Some(status) = self.0.try_wait().ok().flatten() {
            return Some(status);
        }
        let pid = libc::pid_t::try_from(self.0.id()).expect("a pid");
        // SAFETY: signalling our own child, which has not been reaped yet.
        unsafe { libc::kill(pid, libc::SIGTERM) };
        let until = Instant::now() + Duration::from_secs(10);
        while Instant::now() < until {
            if let Some(status) = self.0.try_wait().ok().flatten() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
        None
    }
}

impl Drop for Publisher {
    fn drop(&mut self) {
        self.stop();
    }
}

/// A config whose services live under a prefix no other test (or run) uses.
fn unique_shm(test: &str) -> ShmConfig {
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_nanos();
    ShmConfig { prefix: format!("glide/test-{test}-{}-{nanos}/uav-search", std::process::id()), ..ShmConfig::default() }
}

fn rects_arg(targets: &[Target]) -> String {
    let rects: Vec<String> = targets
        .iter()
        .map(|t| format!("{},{},{},{},{}", t.bbox[0], t.bbox[1], t.bbox[2], t.bbox[3], t.class))
        .collect();
    rects.join(";")
}

#[test]
fn example_publisher_feeds_the_detector() {
    let python = python();
    let shm = unique_shm("extpub");
    let service = shm.service_name(&shm.camera);
    let node = ShmNode::open(&format!("glide-test-extpub-{}", std::process::id()), Duration::from_millis(500))
        .expect("an iceoryx2 node");
    // The subscriber exists (and has created the sized services) before the first frame.
    let camera = ImageSubscriber::camera(&node, &shm).expect("the camera service");
    let mut detector = Detector::load(&config("squares-640.onnx"), &victim_classes()).expect("model (a)");

    let script = root().join("scripts/examples/publish_camera.py");
    let child = Command::new(&python)
        .arg(&script)
        .args(["--service", &service, "--width", &WIDTH.to_string(), "--height", &HEIGHT.to_string()])
        // Enough frames to outlast the test by far; the guard stops the script.
        .args(["--rate", "20", "--count", "100000", "--rects", &rects_arg(&TARGETS)])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {} {}: {e}", python.display(), script.display()));
    let mut publisher = Publisher(child);

    let deadline = Instant::now() + DEADLINE;
    let mut last: Option<ImageHeader> = None;
    for n in 0..FRAMES {
        let frame = loop {
            publisher.assert_running();
            let left = deadline.saturating_duration_since(Instant::now());
            assert!(!left.is_zero(), "only {n} frames from the example publisher within {DEADLINE:?}");
            match camera.receive_timeout(left.min(Duration::from_secs(1))) {
                Ok(frame) => break frame,
                Err(ShmReceiveError::Timeout { .. }) => continue,
                Err(e) => panic!("receiving frame {n}: {e}"),
            }
        };
        let now = monotonic_ns();
        let h = *frame.header();
        assert_eq!((h.width, h.height, h.stride), (WIDTH, HEIGHT, WIDTH * 3), "{h:?}");
        assert_eq!(PixelFormat::from_code(h.pixel_format), Some(PixelFormat::Rgb8), "{h:?}");
        assert_eq!(frame.payload().len(), (WIDTH * HEIGHT * 3) as usize);
        assert!(h.frame_id >= 1, "frame ids count from 1: {h:?}");
        assert!(h.capture_time_ns <= now, "captured after it was received: {} > {now}", h.capture_time_ns);
        let age = Duration::from_nanos(now - h.capture_time_ns);
        assert!(age <= CLOCK_SLACK, "captured {age:?} before receipt: not this host's CLOCK_MONOTONIC? {h:?}");
        if let Some(prev) = last {
            assert!(h.frame_id > prev.frame_id, "frame ids must increase: {} then {}", prev.frame_id, h.frame_id);
            assert!(
                h.capture_time_ns > prev.capture_time_ns,
                "capture times must increase: {} then {}",
                prev.capture_time_ns,
                h.capture_time_ns
            );
        }
        last = Some(h);

        if n + 1 < FRAMES {
            continue;
        }
        // The last frame, read in place in shared memory as the detector process does.
        let pixels = frame.payload();
        let at = |x: u32, y: u32| {
            let i = (y * h.stride + x * 3) as usize;
            [pixels[i], pixels[i + 1], pixels[i + 2]]
        };
        assert_eq!(at(0, HEIGHT - 1), [BACKGROUND; 3], "background");
        for t in &TARGETS {
            let (cx, cy) = ((t.bbox[0] + t.bbox[2]) / 2, (t.bbox[1] + t.bbox[3]) / 2);
            assert_eq!(at(cx, cy), COLOURS[t.class as usize], "colour of {t:?} (RGB order)");
        }
        let image =
            FrameRef { width: h.width, height: h.height, stride: h.stride, format: PixelFormat::Rgb8, bytes: pixels };
        let found = detector.detect(&image).expect("detecting").to_vec();
        assert_eq!(found.len(), TARGETS.len(), "{} boxes for {} targets: {found:?}", found.len(), TARGETS.len());
        for t in &TARGETS {
            let hit = found
                .iter()
                .find(|d| d.class == t.class && d.bbox.iter().zip(t.bbox).all(|(a, b)| (a - b as f32).abs() <= 2.0));
            assert!(hit.is_some(), "target {t:?} not found within 2 px in {found:?}");
        }
    }

    // The script stops cleanly on SIGTERM, as on Ctrl-C.
    let status = publisher.stop().expect("the example publisher ignored SIGTERM for 10 s");
    assert!(status.success(), "the example publisher exited with {status} on SIGTERM");
}

#[test]
fn a_publisher_started_first_creates_a_service_glide_opens() {
    let python = python();
    let shm = unique_shm("extpub-first");
    let service = shm.service_name(&shm.camera);
    let script = root().join("scripts/examples/publish_camera.py");
    let child = Command::new(&python)
        .arg(&script)
        .args(["--service", &service, "--width", "320", "--height", "240", "--rate", "20", "--count", "100000"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {} {}: {e}", python.display(), script.display()));
    let mut publisher = Publisher(child);
    // The script says so once its publisher exists (it created both services).
    let mut stderr = BufReader::new(publisher.0.stderr.take().expect("piped"));
    let mut line = String::new();
    while !line.starts_with("publishing") {
        line.clear();
        let n = stderr.read_line(&mut line).expect("reading the publisher's stderr");
        assert!(n > 0, "the example publisher exited before publishing");
        eprint!("{line}");
    }

    // GLIDE's subscriber opens the service with its own `[shm.camera]` settings.
    let node = ShmNode::open(&format!("glide-test-extpub-first-{}", std::process::id()), Duration::from_millis(500))
        .expect("an iceoryx2 node");
    let camera = ImageSubscriber::camera(&node, &shm).expect("GLIDE opens the service the script created");
    let deadline = Instant::now() + DEADLINE;
    let frame = loop {
        publisher.assert_running();
        let left = deadline.saturating_duration_since(Instant::now());
        assert!(!left.is_zero(), "no frame from the example publisher within {DEADLINE:?}");
        match camera.receive_timeout(left.min(Duration::from_secs(1))) {
            Ok(frame) => break frame,
            Err(ShmReceiveError::Timeout { .. }) => continue,
            Err(e) => panic!("receiving: {e}"),
        }
    };
    let h = *frame.header();
    assert_eq!((h.width, h.height, h.stride, h.pixel_format), (320, 240, 960, 1), "{h:?}");
    drop(frame);
    let status = publisher.stop().expect("the example publisher ignored SIGTERM for 10 s");
    assert!(status.success(), "the example publisher exited with {status} on SIGTERM");
}
