//! The detector in a live UAV: `glide run --simulate` with `[detection]` enabled runs it in
//! its own process on the frames a camera publishes into shared memory (this test is the
//! camera). A crash inside the detector process (SIGSEGV, the test hook) restarts it and the
//! next frame is processed; a missing model is an alarm while the rest of the vehicle runs.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_runtime::shm::{ImagePublisher, ShmConfig, ShmNode};

mod support;
use support::{actor, root, run_simulated, stop, until, Guard};

const W: u32 = 640;
const H: u32 = 480;
/// Targets of model (a): red, green, blue rectangles (x1, y1, x2, y2).
const TARGETS: [[u32; 4]; 3] = [[20, 30, 80, 110], [300, 200, 400, 260], [560, 400, 640, 480]];

fn frame() -> Vec<u8> {
    let colours = [[235u8, 25, 20], [20, 230, 30], [25, 30, 240]];
    let mut img = vec![24u8; (W * H * 3) as usize];
    for (t, c) in TARGETS.iter().zip(colours) {
        for y in t[1]..t[3] {
            for x in t[0]..t[2] {
                let i = ((y * W + x) * 3) as usize;
                img[i..i + 3].copy_from_slice(&c);
            }
        }
    }
    img
}

/// A camera publishing into the vehicle's camera service at about 20 Hz until dropped.
struct Camera {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Camera {
    fn start(prefix: &str) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let cfg = ShmConfig { prefix: prefix.to_owned(), ..ShmConfig::default() };
        let flag = stop.clone();
        let thread = std::thread::spawn(move || {
            let node = ShmNode::open("glide-test-camera", Duration::from_millis(500)).unwrap();
            let publisher = ImagePublisher::camera(&node, &cfg).unwrap();
            let img = frame();
            let mut id = 0;
            while !flag.load(Ordering::Relaxed) {
                id += 1;
                let header = ImageHeader {
                    frame_id: id,
                    // The host's CLOCK_MONOTONIC, as a camera stamps its frames.
                    capture_time_ns: glide_autopilot::clock::monotonic_us() * 1000,
                    width: W,
                    height: H,
                    stride: W * 3,
                    pixel_format: PixelFormat::Rgb8 as u32,
                };
                publisher.publish_copy(header, &img).unwrap();
                std::thread::sleep(Duration::from_millis(50));
            }
        });
        Self { stop, thread: Some(thread) }
    }
}

impl Drop for Camera {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A uav-search config in `dir` with the detector on `model`.
fn config(dir: &Path, model: &Path, tag: &str) -> (PathBuf, String) {
    let port = support::free_port();
    let prefix = format!("glide/det-{tag}-{}/uav-search", std::process::id());
    let path = dir.join("uav-search.toml");
    let lib = root().join(".tools/onnxruntime/libonnxruntime.so");
    assert!(lib.is_file() && root().join("models/squares-640.onnx").is_file(), "run scripts/setup");
    std::fs::write(
        &path,
        format!(
            "[vehicle]\nname = \"uav-search\"\n\n[supervisor]\nruntime_dir = \"{}\"\n\n[autopilot]\nconnection = \"udpin:127.0.0.1:{port}\"\n\n[shm]\nprefix = \"{prefix}\"\n\n[detection]\nenabled = true\nmodel = \"{}\"\nlibrary = \"{}\"\nwarmup_runs = 1\n",
            dir.display(),
            model.display(),
            lib.display()
        ),
    )
    .unwrap();
    (path, prefix)
}

fn run(config: &Path, log: &Path, crash_file: &Path) -> Guard {
    run_simulated(config, Some(log), &[("GLIDE_DETECTION_TEST_CRASH_FILE", crash_file)])
}

fn processed(s: &serde_json::Value) -> u64 {
    actor(s, "uav-search/detection")["counters"]["processed"].as_u64().unwrap_or(0)
}

#[test]
fn frames_are_detected_in_a_child_process_that_is_restarted_after_a_crash() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, prefix) = config(dir.path(), &root().join("models/squares-640.onnx"), "run");
    let log = dir.path().join("glide.log");
    let crash = dir.path().join("crash-now");
    let glide = run(&cfg, &log, &crash);
    let _camera = Camera::start(&prefix);

    let s = until(&cfg, "frames detected", |s| processed(s) >= 3);
    let panel = &s["panels"]["detection"];
    assert_eq!(panel["state"], "running", "{panel}");
    assert_eq!(panel["provider"], "cpu");
    assert_eq!(panel["last_detections"], TARGETS.len(), "{panel}");
    assert_eq!(panel["sha256"].as_str().unwrap().len(), 64);
    let det = actor(&s, "uav-search/detection");
    assert_eq!(det["kind"], "process");
    // Red is a pedestrian: the search UAV's class map makes it its one victim per frame.
    assert!(det["counters"]["labelled"].as_u64().unwrap() >= 3, "{det}");
    // Each frame's victim went on to geolocation (the simulated UAV stands on the ground, so
    // the height gate or the missing telemetry drops it there).
    let geo = &actor(&s, "uav-search/geolocation")["counters"];
    let seen = ["frames", "dropped", "no_pose"].iter().map(|k| geo[k].as_u64().unwrap()).sum::<u64>();
    assert!(seen >= 1, "{geo}");
    let text = std::fs::read_to_string(&log).unwrap();
    let (warm, ready) = (text.find("detector warm"), text.find("vehicle ready"));
    assert!(warm.is_some() && ready.is_some() && warm < ready, "ready only once warm:\n{text}");

    // ONNX Runtime "crashes" in the child: the supervisor restarts it with a new process.
    let before = processed(&s);
    std::fs::write(&crash, b"").unwrap();
    let s = until(&cfg, "restarted and detecting again", |s| {
        actor(s, "uav-search/detection")["restarts"] == 1 && processed(s) >= before + 3
    });
    let det = actor(&s, "uav-search/detection");
    let cause = det["last_failure"]["cause"].as_str().unwrap();
    assert!(cause.contains("SIGSEGV"), "the failure names the crash: {cause}");
    assert!(!crash.exists(), "the hook fired");
    for other in ["uav-search/heartbeat", "uav-search/autopilot", "uav-search/state", "uav-search/geolocation"] {
        assert_eq!(actor(&s, other)["restarts"], 0, "{other} is untouched by the detector's crash");
    }
    stop(glide);
}

#[test]
fn a_missing_model_is_an_alarm_and_the_vehicle_runs_on() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.onnx");
    let (cfg, _prefix) = config(dir.path(), &missing, "missing");
    let log = dir.path().join("glide.log");
    let glide = run(&cfg, &log, &dir.path().join("unused"));
    let s = until(&cfg, "the alarm", |s| {
        s["alarms"].as_array().unwrap().iter().any(|a| a["key"] == "detection/unavailable")
    });
    let alarm = s["alarms"].as_array().unwrap().iter().find(|a| a["key"] == "detection/unavailable").unwrap();
    assert!(alarm["message"].as_str().unwrap().contains("missing.onnx"), "{alarm}");
    assert_eq!(s["panels"]["detection"]["state"], "unavailable");
    let det = actor(&s, "uav-search/detection");
    assert_eq!((det["state"].as_str(), det["restarts"].as_u64()), (Some("running"), Some(0)), "{det}");
    assert_eq!(actor(&s, "uav-search/autopilot")["state"], "running");
    assert_eq!(s["mode"], "running");
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.contains("detector unavailable") && text.contains("missing.onnx"), "{text}");
    assert!(!text.contains("vehicle ready"), "not ready without a detector:\n{text}");
    stop(glide);
}
